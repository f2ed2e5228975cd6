rule grasps:
    input:
        "results/meshes/{object}",
    output:
        "results/grasps/{object}.parquet",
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
    shell:
        "topgrasp grasps --config {params.config:q} --rule grasps"
        " --wildcards {params.wildcards:q} --object-meta {input:q}/meta.json"
        " --seed {params.seed} --mesh {input:q}/mesh.obj --out {output:q} > {log:q} 2>&1"
