rule train:
    input:
        train_templates="results/dataset/{group}_train.npy",
        train_index="results/dataset/{group}_train.parquet",
        test_templates="results/dataset/{group}_test.npy",
        test_index="results/dataset/{group}_test.parquet",
    output:
        model="results/models/{method}/{group}_standoff{standoff}_seed{seed}.model",
        metrics="results/metrics/{method}/{group}_standoff{standoff}_seed{seed}.json",
        history="results/metrics/{method}/{group}_standoff{standoff}_seed{seed}.npz",
        scores="results/scores/{method}/{group}_standoff{standoff}_seed{seed}.parquet",
    log:
        "logs/train/{method}_{group}_standoff{standoff}_seed{seed}.log",
    benchmark:
        "results/benchmarks/train/{method}_{group}_standoff{standoff}_seed{seed}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    threads: config["training"]["threads"]
    resources:
        mem_mb=4000,
        runtime=60,
    params:
        config=lambda w: method_config(w.method),
        wildcards=job_wildcards,
        files=stage_files,
    shell:
        "topgrasp train --config {params.config:q} --rule train"
        " --wildcards {params.wildcards:q} {params.files} --method {wildcards.method}"
        " --group {wildcards.group} --standoff {wildcards.standoff} --seed {wildcards.seed}"
        " --threads {threads} > {log:q} 2>&1"
