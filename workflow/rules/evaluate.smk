rule evaluate:
    input:
        TRAINING_SCORES,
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
        config=stage_config("evaluation"),
    shell:
        "topgrasp evaluate --config {params.config:q} --rule evaluate --scores {input:q}"
        " --sets {output.sets:q}"
        " --summary {output.summary:q} --differences {output.differences:q} > {log:q} 2>&1"
