rule preprocess:
    input:
        source_mesh,
    output:
        directory("results/meshes/{object}"),
    log:
        "logs/preprocess/{object}.log",
    benchmark:
        "results/benchmarks/preprocess/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("size_range", "mesh"),
        source=object_field("source"),
        path=object_field("path"),
        group=object_field("group"),
        target_extent=object_field("target_extent"),
        seed=object_field("seed"),
        wildcards=job_wildcards,
    shell:
        "topgrasp preprocess --config {params.config:q} --rule preprocess"
        " --wildcards {params.wildcards:q} --object {wildcards.object:q}"
        " --source {params.source:q} --path={params.path:q} --group={params.group:q}"
        " --target-extent {params.target_extent} --seed {params.seed} --out {output:q}"
        " > {log:q} 2>&1"


rule catalog:
    input:
        expand("results/meshes/{object}", object=OBJECTS.index),
    output:
        "results/catalog.csv",
    log:
        "logs/catalog.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        meta=expand("results/meshes/{object}/meta.json", object=OBJECTS.index),
    shell:
        "topgrasp catalog --rule catalog --meta {params.meta:q} --out {output:q} > {log:q} 2>&1"
