rule preprocess:
    input:
        path=source_mesh,
    output:
        out=directory("results/meshes/{object}"),
    log:
        "logs/preprocess/{object}.log",
    benchmark:
        "results/benchmarks/preprocess/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("size_range", "mesh"),
        source=object_field("source"),
        group=object_field("group"),
        target_extent=object_field("target_extent"),
        seed=object_field("seed"),
        wildcards=job_wildcards,
        files=stage_files,
    shell:
        "topgrasp preprocess --config {params.config:q} --rule preprocess"
        " --wildcards {params.wildcards:q} {params.files} --object {wildcards.object:q}"
        " --source {params.source:q} --group={params.group:q}"
        " --target-extent {params.target_extent} --seed {params.seed} > {log:q} 2>&1"


rule catalog:
    input:
        meshes=expand("results/meshes/{object}", object=OBJECTS.index),
    output:
        out="results/catalog.csv",
    log:
        "logs/catalog.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        files=stage_files,
    shell:
        "topgrasp catalog --rule catalog {params.files} > {log:q} 2>&1"
