rule report:
    input:
        summary="results/evaluation/summary.csv",
        differences="results/evaluation/differences.csv",
        stats="results/dataset/stats.csv",
        histories=FIG6_HISTORIES,
    output:
        expand("{table}.{ext}", table=TABLE5, ext=["csv", "md"]),
        tables=[
            report(
                f"{table}.png",
                caption=f"../report/{os.path.basename(table)}.rst",
                category="Table 5",
            )
            for table in TABLE5
        ],
        intervals=report(
            "results/table5_intervals.png",
            caption="../report/table5_intervals.rst",
            category="Table 5",
        ),
        metrics=report(
            "results/metrics_table.csv", caption="../report/metrics_table.rst", category="Metrics"
        ),
        metrics_md="results/metrics_table.md",
        fig6=report("results/fig6.png", caption="../report/fig6.rst", category="Fig. 6"),
    log:
        "logs/report.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("evaluation"),
        out_dir=lambda w, output: os.path.dirname(output.fig6),
        standoffs=config["training"]["standoffs"],
    shell:
        "topgrasp report --config {params.config:q} --summary {input.summary:q}"
        " --differences {input.differences:q} --stats {input.stats:q}"
        " --fig6-histories {input.histories:q} --standoffs {params.standoffs}"
        " --out-dir {params.out_dir:q} > {log:q} 2>&1"
