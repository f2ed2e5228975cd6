rule train:
    input:
        expand(
            "results/dataset/{{group}}_{split}.{ext}",
            split=["train", "test"],
            ext=["npy", "parquet"],
        ),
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
        data=lambda w, input: os.path.dirname(input[0]),
    shell:
        "topgrasp train --config {params.config:q} --method {wildcards.method}"
        " --group {wildcards.group} --standoff {wildcards.standoff} --seed {wildcards.seed}"
        " --data {params.data:q} --model {output.model:q} --metrics {output.metrics:q}"
        " --scores {output.scores:q}"
        " --threads {threads} > {log:q} 2>&1"
