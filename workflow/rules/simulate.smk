rule simulate:
    input:
        mesh="results/meshes/{object}",
        grasps="results/grasps/{object}.parquet",
    output:
        "results/labels/{object}.parquet",
    log:
        "logs/simulate/{object}.log",
    benchmark:
        "results/benchmarks/simulate/{object}.tsv"
    conda:
        "../envs/topgrasp.yaml"
    params:
        config=stage_config("gripper", "simulation"),
        seed=object_field("seed"),
    shell:
        "topgrasp simulate --config {params.config:q} --seed {params.seed}"
        " --urdf {input.mesh:q}/object.urdf --grasps {input.grasps:q}"
        " --out {output:q} > {log:q} 2>&1"
