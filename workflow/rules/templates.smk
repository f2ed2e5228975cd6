rule templates:
    input:
        mesh="results/meshes/{object}",
        views="results/views/{object}.npz",
        grasps="results/grasps/{object}.parquet",
    output:
        out="results/templates/{object}.npz",
        index="results/templates/{object}.parquet",
        figure=report(
            "results/figures/templates_{object}.png",
            caption="../report/templates.rst",
            category="Templates",
            labels={"object": "{object}"},
        ),
    log:
        "logs/templates/{object}.log",
    benchmark:
        "results/benchmarks/templates/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("templates"),
        wildcards=job_wildcards,
        files=stage_files,
    shell:
        "topgrasp templates --config {params.config:q} --rule templates"
        " --wildcards {params.wildcards:q} {params.files} --object {wildcards.object:q}"
        " > {log:q} 2>&1"
