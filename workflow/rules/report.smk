rule report:
    input:
        metrics=TRAINING_METRICS,
        histories=[m.replace(".json", ".npz") for m in TRAINING_METRICS],
        stats="results/dataset/stats.csv",
    output:
        expand("results/table5{suffix}.{ext}", suffix=["", "_standoff1"], ext=["csv", "md", "png"]),
        fig6="results/fig6.png",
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
