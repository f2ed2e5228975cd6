rule report:
    input:
        metrics=TRAINING_METRICS,
        histories=[m.replace(".json", ".npz") for m in TRAINING_METRICS],
        stats="results/dataset/stats.csv",
    output:
        expand("results/table5{suffix}.{ext}", suffix=["", "_standoff1"], ext=["csv", "md"]),
        table5=report("results/table5.png", caption="../report/table5.rst", category="Table 5"),
        table5_standoff1=report(
            "results/table5_standoff1.png",
            caption="../report/table5_standoff1.rst",
            category="Table 5",
        ),
        fig6=report("results/fig6.png", caption="../report/fig6.rst", category="Fig. 6"),
    params:
        config=stage_config(),
        out_dir=lambda w, output: os.path.dirname(output.fig6),
    conda:
        "../envs/topgrasp.yaml"
    log:
        "logs/report.log",
    shell:
        "topgrasp report --config {params.config:q} --metrics {input.metrics:q}"
        " --stats {input.stats:q} --out-dir {params.out_dir:q} > {log:q} 2>&1"
