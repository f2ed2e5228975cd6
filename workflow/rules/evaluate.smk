rule evaluate:
    input:
        scores=TRAINING_SCORES,
    output:
        sets="results/evaluation/sets.parquet",
        summary=report(
            "results/evaluation/summary.csv", caption="../report/summary.rst", category="Metrics"
        ),
        differences="results/evaluation/differences.csv",
    log:
        "logs/evaluate.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("evaluation", "split"),
        files=stage_files,
    shell:
        "topgrasp evaluate --config {params.config:q} --rule evaluate {params.files}"
        " > {log:q} 2>&1"
