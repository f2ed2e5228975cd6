rule simulate:
    input:
        mesh="results/meshes/{object}",
        grasps="results/grasps/{object}.parquet",
        hand=HAND_FILES,
    output:
        out="results/robustness/{object}.parquet",
    log:
        "logs/simulate/{object}.log",
    benchmark:
        "results/benchmarks/simulate/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("gripper", "simulation"),
        seed=object_field("seed"),
        # Only the trained stand-offs' grasps are tried (the labels of one do not depend on
        # whether the other is simulated: topgrasp.simulate).
        standoffs=sorted(config["training"]["standoffs"]),
        wildcards=job_wildcards,
        files=stage_files,
    shell:
        "topgrasp simulate --config {params.config:q} --rule simulate"
        " --wildcards {params.wildcards:q} {params.files}"
        " --object {wildcards.object:q} --seed {params.seed} --standoffs {params.standoffs}"
        " > {log:q} 2>&1"
