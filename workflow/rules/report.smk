rule report:
    input:
        summary="results/evaluation/summary.csv",
        differences="results/evaluation/differences.csv",
        stats="results/dataset/stats.csv",
        fig6_histories=FIG6_HISTORIES,
        executions=EXECUTIONS,
        closed_loop=CLOSED_LOOPS,
        sets="results/evaluation/sets.parquet",
    output:
        table5_csv=[f"{table}.csv" for table in TABLE5],
        table5_md=[f"{table}.md" for table in TABLE5],
        table5_png=[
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
        metrics_csv=report(
            "results/metrics_table.csv", caption="../report/metrics_table.rst", category="Metrics"
        ),
        metrics_md="results/metrics_table.md",
        methods_csv=report(
            "results/methods_table.csv", caption="../report/methods_table.rst", category="Metrics"
        ),
        methods_md="results/methods_table.md",
        protocols_csv=report(
            "results/protocols.csv", caption="../report/protocols.rst", category="Table 5"
        ),
        protocols_md="results/protocols.md",
        fig6=report("results/fig6.png", caption="../report/fig6.rst", category="Fig. 6"),
        execution_csv="results/execution.csv",
        execution_table_csv=report(
            "results/execution_table.csv",
            caption="../report/execution_table.rst",
            category="Execution",
        ),
        execution_table_md="results/execution_table.md",
        execution_intervals=report(
            "results/execution_intervals.png",
            caption="../report/execution_intervals.rst",
            category="Execution",
        ),
        closed_loop_csv="results/closed_loop.csv",
        closed_loop_table_csv=report(
            "results/closed_loop_table.csv",
            caption="../report/closed_loop_table.rst",
            category="Execution",
        ),
        closed_loop_table_md="results/closed_loop_table.md",
        peers_csv=report("results/peers.csv", caption="../report/peers.rst", category="Execution"),
        peers_md="results/peers.md",
        summary_md="results/summary.md",
    log:
        "logs/report.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("evaluation"),
        files=stage_files,
        standoffs=config["training"]["standoffs"],
        # The whole config's, as the MLflow parent run's tag: the summary says what made it.
        config_hash=config_hash(config),
    shell:
        "topgrasp report --config {params.config:q} --rule report {params.files}"
        " --standoffs {params.standoffs} --config-hash {params.config_hash} > {log:q} 2>&1"
