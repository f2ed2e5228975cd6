"""Benchmark: what the frame mismatch between training and deployment costs a deployed robot.

Training frames each template by its grasp's approach, the mesh's normal at the contact point
(the labelled grasp's own); deployment (`topgrasp predict`, the closed loop) can only
estimate the normal from the cloud. This runs a finished run's closed loop twice, on the same
unseen views, the same contact points, the same models and the same perturbed trials:

- cloud: the normals estimated from the cloud, as deployed (the closed_loop stage itself);
- mesh: the mesh's normals at those points (render.mesh_normals), training's kind of frame,
  an oracle no robot has.

Per method and group it prints both success rates and their paired difference (mesh − cloud)
with its bootstrap interval over test objects (evaluate's settings), and how far the
estimated normals are from the mesh's at the views' points (angle: median, 90th percentile).
If mesh is not better than cloud, estimating the normals costs the deployed system nothing.

    python benchmarks/bench_frames.py --results RUN/results [--configfile config/config.yaml]
        [--methods forest cnn ranking] [--seed 0] [--jobs 2]
"""

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from topgrasp import model_archive
from topgrasp.closed_loop import object_loop, unseen_views
from topgrasp.config import load_config_file
from topgrasp.evaluate import summarize_metrics
from topgrasp.intervals import percentile_interval
from topgrasp.render import estimate_normals, load_mesh, make_scene, mesh_normals
from topgrasp.sources import list_objects

ROOT = Path(__file__).resolve().parents[1]
MODES = ("cloud", "mesh")


def one_object(task):
    """Closed-loop rows of one test object, with one kind of normals."""
    results, config, group, name, seed, methods, train_seed, mode = task
    models = [model_archive.load(
        f"{results}/models/{m}/{group}_standoff0_fold0_seed{train_seed}.model") for m in methods]
    rows = object_loop(name, f"{results}/meshes/{name}", seed, models, config,
                       mesh_frames=mode == "mesh")
    return [{**row, "method": f"{row['method']}/{mode}", "group": group, "standoff": 0,
             "seed": train_seed} for row in rows]


def normal_angles(results, config, name, seed) -> np.ndarray:
    """Degrees between the estimated and the mesh normal at every point of the unseen views."""
    mesh = f"{results}/meshes/{name}/mesh.obj"
    views, settings = unseen_views(mesh, config, seed), config["views"]
    scene = make_scene(load_mesh(mesh))
    angles = []
    for v, pose in enumerate(views["camera_poses"]):
        points = views["points"][views["view_offsets"][v]:views["view_offsets"][v + 1]]
        points = points.astype(np.float64)
        eye = pose[:3, 3]
        cloud = estimate_normals(points, eye, settings["normal_radius"],
                                 settings["normal_max_nn"])
        cosine = np.einsum("ij,ij->i", cloud, mesh_normals(scene, points, eye))
        angles.append(np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0))))
    return np.concatenate(angles) if angles else np.zeros(0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", required=True, help="a finished run's results folder")
    parser.add_argument("--configfile", default=str(ROOT / "config" / "config.yaml"))
    parser.add_argument("--methods", nargs="+", default=["forest", "cnn", "ranking"])
    parser.add_argument("--seed", type=int, default=0, help="the training seed")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    config = load_config_file(args.configfile)
    seeds = list_objects(config).set_index("object")["seed"]
    split = pd.read_csv(f"{args.results}/dataset/split.csv")
    test = split[split["split"] == "test"]
    tasks = [(args.results, config, row.group, row.object, int(seeds[row.object]),
              args.methods, args.seed, mode)
             for row in test.itertuples() for mode in MODES]
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = [row for part in pool.map(one_object, tasks) for row in part]
    table = pd.DataFrame(rows)

    evaluation = config["evaluation"]
    _, samples_of = summarize_metrics(table, ["success_rate"], evaluation, config["seed"])
    lines = []
    for (group, _), samples in sorted(samples_of.items()):
        for method in [*args.methods, "random"]:
            cloud = samples[f"{method}/cloud", "success_rate"]
            mesh = samples[f"{method}/mesh", "success_rate"]
            low, high = percentile_interval(mesh[1] - cloud[1], evaluation["confidence"])
            lines.append({"group": group, "method": method, "cloud": cloud[0],
                          "mesh": mesh[0], "mesh - cloud": mesh[0] - cloud[0],
                          "low": low, "high": high})
    print(f"{args.results}: {table['set'].nunique()} unseen views of {len(test)} test objects, "
          f"{len(table)} picks, {int(table['trials'].sum())} trials (training seed {args.seed}, "
          f"stand-off 0); interval: {evaluation['confidence']:.0%} bootstrap over objects")
    print(pd.DataFrame(lines).to_string(index=False, float_format="{:.3f}".format))
    for group, names in test.groupby("group")["object"]:
        angles = np.concatenate([normal_angles(args.results, config, name, int(seeds[name]))
                                 for name in names])
        print(f"{group}: estimated vs mesh normal at {len(angles)} cloud points: median "
              f"{np.median(angles):.1f} deg, 90th percentile {np.percentile(angles, 90):.1f} "
              f"deg")


if __name__ == "__main__":
    main()
