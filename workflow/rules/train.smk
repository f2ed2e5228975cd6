rule train:
    input:
        train_templates=fold_files("train", ".npy"),
        train_index=fold_files("train", ".parquet"),
        test_templates=fold_files("test", ".npy"),
        test_index=fold_files("test", ".parquet"),
        views=reader_files("cloud", "results/views/{object}.npz"),
        grasps=reader_files("cloud", "results/grasps/{object}.parquet"),
        robustness=reader_files("trials", "results/robustness/{object}.parquet"),
    output:
        model=f"results/models/{TRAINING_JOBS}.model",
        metrics=f"results/metrics/{TRAINING_JOBS}.json",
        history=f"results/metrics/{TRAINING_JOBS}.npz",
        scores=f"results/scores/{TRAINING_JOBS}.parquet",
    log:
        f"logs/train/{{method}}_{JOB_KEY}.log",
    benchmark:
        f"results/benchmarks/train/{{method}}_{JOB_KEY}.tsv"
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
        " --group {wildcards.group} --standoff {wildcards.standoff}"
        " --fold {wildcards.fold} --seed {wildcards.seed}"
        " --threads {threads} > {log:q} 2>&1"
