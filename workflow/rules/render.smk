rule render:
    input:
        mesh="results/meshes/{object}",
    output:
        out="results/views/{object}.npz",
    log:
        "logs/render/{object}.log",
    benchmark:
        "results/benchmarks/render/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("views", "camera", "noise"),
        seed=object_field("seed"),
        wildcards=job_wildcards,
        files=stage_files,
    shell:
        "topgrasp render --config {params.config:q} --rule render"
        " --wildcards {params.wildcards:q} {params.files} --seed {params.seed} > {log:q} 2>&1"
