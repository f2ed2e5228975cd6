rule templates:
    input:
        mesh="results/meshes/{object}",
        views="results/views/{object}.npz",
        grasps="results/grasps/{object}.parquet",
    output:
        templates="results/templates/{object}.npz",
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
    shell:
        "topgrasp templates --config {params.config:q} --rule templates"
        " --wildcards {params.wildcards:q} --object-meta {input.mesh:q}/meta.json"
        " --object {wildcards.object:q} --views {input.views:q} --grasps {input.grasps:q}"
        " --out {output.templates:q} --index {output.index:q} --figure {output.figure:q}"
        " > {log:q} 2>&1"
