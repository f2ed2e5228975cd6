rule grasps:
    input:
        mesh="results/meshes/{object}",
    output:
        out="results/grasps/{object}.parquet",
    log:
        "logs/grasps/{object}.log",
    benchmark:
        "results/benchmarks/grasps/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("grasps"),
        seed=object_field("seed"),
        wildcards=job_wildcards,
        files=stage_files,
    shell:
        "topgrasp grasps --config {params.config:q} --rule grasps"
        " --wildcards {params.wildcards:q} {params.files} --seed {params.seed} > {log:q} 2>&1"
