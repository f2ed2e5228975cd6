rule binarize:
    input:
        robustness=expand("results/robustness/{object}.parquet", object=OBJECTS.index),
    output:
        out="results/dataset/labels.parquet",
    log:
        "logs/dataset/binarize.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("labels"),
        files=stage_files,
        objects=list(OBJECTS.index),
    shell:
        "topgrasp dataset --config {params.config:q} --rule binarize binarize"
        " {params.files} --objects {params.objects:q} > {log:q} 2>&1"


rule split:
    input:
        catalog="results/catalog.csv",
        labels="results/dataset/labels.parquet",
    output:
        out="results/dataset/split.csv",
    log:
        "logs/dataset/split.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("split"),
        files=stage_files,
    shell:
        "topgrasp dataset --config {params.config:q} --rule split split {params.files}"
        " > {log:q} 2>&1"


rule sets:
    input:
        index=expand("results/templates/{object}.parquet", object=OBJECTS.index),
        templates=expand("results/templates/{object}.npz", object=OBJECTS.index),
        labels="results/dataset/labels.parquet",
        split="results/dataset/split.csv",
    output:
        arrays=DATASET_ARRAYS,
        indexes=DATASET_INDEXES,
        stats=report("results/dataset/stats.csv", caption="../report/stats.rst", category="Dataset"),
    log:
        "logs/dataset/sets.log",
    benchmark:
        "results/benchmarks/sets/sets.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("sets", "split"),
        files=stage_files,
        objects=list(OBJECTS.index),
    shell:
        "topgrasp dataset --config {params.config:q} --rule sets sets {params.files}"
        " --objects {params.objects:q} > {log:q} 2>&1"
