rule binarize:
    input:
        expand("results/robustness/{object}.parquet", object=OBJECTS.index),
    output:
        "results/dataset/labels.parquet",
    log:
        "logs/dataset/binarize.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("labels"),
        objects=list(OBJECTS.index),
    shell:
        "topgrasp dataset --config {params.config:q} --rule binarize binarize"
        " --objects {params.objects:q} --robustness {input:q} --out {output:q} > {log:q} 2>&1"


rule split:
    input:
        catalog="results/catalog.csv",
        labels="results/dataset/labels.parquet",
    output:
        "results/dataset/split.csv",
    log:
        "logs/dataset/split.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("split"),
    shell:
        "topgrasp dataset --config {params.config:q} --rule split split"
        " --catalog {input.catalog:q}"
        " --labels {input.labels:q} --out {output:q} > {log:q} 2>&1"


rule sets:
    input:
        index=expand("results/templates/{object}.parquet", object=OBJECTS.index),
        templates=expand("results/templates/{object}.npz", object=OBJECTS.index),
        labels="results/dataset/labels.parquet",
        split="results/dataset/split.csv",
    output:
        arrays=DATASET_ARRAYS,
        index=DATASET_INDEXES,
        stats=report("results/dataset/stats.csv", caption="../report/stats.rst", category="Dataset"),
    log:
        "logs/dataset/sets.log",
    benchmark:
        "results/benchmarks/sets/sets.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("sets"),
        objects=list(OBJECTS.index),
    shell:
        "topgrasp dataset --config {params.config:q} --rule sets sets"
        " --objects {params.objects:q} --index {input.index:q} --templates {input.templates:q}"
        " --labels {input.labels:q} --split {input.split:q} --arrays {output.arrays:q}"
        " --indexes {output.index:q} --stats {output.stats:q} > {log:q} 2>&1"
