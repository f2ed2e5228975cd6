rule report:
    input:
        summary="results/evaluation/summary.csv",
        differences="results/evaluation/differences.csv",
        stats="results/dataset/stats.csv",
        histories=FIG6_HISTORIES,
        executions=EXECUTIONS,
        closed_loop=CLOSED_LOOPS,
    output:
        tables_csv=[f"{table}.csv" for table in TABLE5],
        tables_md=[f"{table}.md" for table in TABLE5],
        tables_png=[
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
        methods=report(
            "results/methods_table.csv", caption="../report/methods_table.rst", category="Metrics"
        ),
        methods_md="results/methods_table.md",
        protocols=report(
            "results/protocols.csv", caption="../report/protocols.rst", category="Table 5"
        ),
        protocols_md="results/protocols.md",
        fig6=report("results/fig6.png", caption="../report/fig6.rst", category="Fig. 6"),
        execution="results/execution.csv",
        execution_table=report(
            "results/execution_table.csv",
            caption="../report/execution_table.rst",
            category="Execution",
        ),
        execution_md="results/execution_table.md",
        closed_loop="results/closed_loop.csv",
        closed_loop_table=report(
            "results/closed_loop_table.csv",
            caption="../report/closed_loop_table.rst",
            category="Execution",
        ),
        closed_loop_md="results/closed_loop_table.md",
        execution_intervals=report(
            "results/execution_intervals.png",
            caption="../report/execution_intervals.rst",
            category="Execution",
        ),
    log:
        "logs/report.log",
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("evaluation"),
        standoffs=config["training"]["standoffs"],
    shell:
        "topgrasp report --config {params.config:q} --rule report --summary {input.summary:q}"
        " --differences {input.differences:q} --stats {input.stats:q}"
        " --fig6-histories {input.histories:q} --standoffs {params.standoffs}"
        " --table5-csv {output.tables_csv:q} --table5-md {output.tables_md:q}"
        " --table5-png {output.tables_png:q} --intervals {output.intervals:q}"
        " --metrics-csv {output.metrics:q} --metrics-md {output.metrics_md:q}"
        " --methods-csv {output.methods:q} --methods-md {output.methods_md:q}"
        " --protocols-csv {output.protocols:q} --protocols-md {output.protocols_md:q}"
        " --fig6 {output.fig6:q} --executions {input.executions:q}"
        " --execution-csv {output.execution:q}"
        " --execution-table-csv {output.execution_table:q}"
        " --execution-table-md {output.execution_md:q}"
        " --execution-intervals {output.execution_intervals:q}"
        " --closed-loop {input.closed_loop:q} --closed-loop-csv {output.closed_loop:q}"
        " --closed-loop-table-csv {output.closed_loop_table:q}"
        " --closed-loop-table-md {output.closed_loop_md:q} > {log:q} 2>&1"
