rule render:
    input:
        "results/meshes/{object}",
    output:
        "results/views/{object}.npz",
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
    shell:
        "topgrasp render --config {params.config:q} --rule render"
        " --wildcards {params.wildcards:q} --object-meta {input:q}/meta.json"
        " --seed {params.seed} --mesh {input:q}/mesh.obj --out {output:q} > {log:q} 2>&1"
