rule simulate:
    input:
        mesh="results/meshes/{object}",
        grasps="results/grasps/{object}.parquet",
    output:
        "results/robustness/{object}.parquet",
    log:
        "logs/simulate/{object}.log",
    benchmark:
        "results/benchmarks/simulate/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("gripper", "simulation"),
        seed=object_field("seed"),
        wildcards=job_wildcards,
    shell:
        "topgrasp simulate --config {params.config:q} --rule simulate"
        " --wildcards {params.wildcards:q} --object-meta {input.mesh:q}/meta.json"
        " --object {wildcards.object:q} --seed {params.seed} --urdf {input.mesh:q}/object.urdf"
        " --grasps {input.grasps:q} --out {output:q} > {log:q} 2>&1"
