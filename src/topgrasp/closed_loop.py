"""The closed loop: the system a user deploys, end to end, for one (group, stand-off, seed).

For each test object of the group, `closed_loop.views` viewpoints are drawn uniformly on the
training views' sphere from SeedSequence([object seed, 3]), so never the training viewpoints
(a Fibonacci sphere), and rendered with the sensor model (topgrasp.render). Only a view's
segmented cloud and its camera pose go on, into `topgrasp predict`'s own code: the
candidates (contact points on the cloud, normals estimated from the cloud, templates as in
training) and, for each trained model of the job, its top-scoring grasp. That hand pose is
executed `execution.trials` times as the execute stage does, the perturbations drawn from
SeedSequence([object seed, 4, view]): every model meets the same trials at the same view,
so a grasp that several models return is tried once and its outcomes shared.
The reference `random` executes a uniformly random candidate of the same cloud
(SeedSequence([object seed, 5, view])); topgrasp.streams lists every stream.

A view whose cloud gives no candidate counts as a failed pick (no trial, success 0)."""

from pathlib import Path

import numpy as np
import pandas as pd

from topgrasp import io, model_archive
from topgrasp.dataset import fold_parts
from topgrasp.execute import perturbed_trials, success_metrics
from topgrasp.geometry import POSE_COLUMNS
from topgrasp.grasps import Grasp
from topgrasp.phases import Phases
from topgrasp.predict import candidates, choose
from topgrasp.render import load_mesh, make_scene, mesh_normals, render_views
from topgrasp.simulate import OUTCOMES, GraspSimulator, Outcome
from topgrasp.stage import HAND_FILES, Input, Output, Stage
from topgrasp.streams import RANDOM_STREAM, TRIAL_STREAM, VIEWPOINT_STREAM
from topgrasp.tracking import Logged

COLUMNS = ["method", "group", "standoff", "fold", "seed", "set", "object", "view",
           "hypotheses", "score", "tau", "predicted", *POSE_COLUMNS, "trials", *OUTCOMES,
           "success_rate"]


STAGE = Stage({
    "split": Input("results/dataset/split.csv"),
    "models": Input("the job's model files", many=True),
    "meshes": Input("the mesh folders (results/meshes/{object}) of the group's objects",
                    many=True, optional=True),
    "hand": HAND_FILES,
    "out": Output("closed-loop parquet"),
})


def add_arguments(parser) -> None:
    parser.add_argument("--group", required=True)
    parser.add_argument("--standoff", type=int, choices=(0, 1), required=True)
    parser.add_argument("--fold", type=int, default=0, help="the fold of split.folds")
    parser.add_argument("--seed", type=int, required=True, help="the training seed")
    parser.add_argument("--seeds", type=int, nargs="*", default=[], help="their own seeds")


def unseen_viewpoints(count: int, radius: float, rng: np.random.Generator) -> np.ndarray:
    """`count` camera positions drawn uniformly on the sphere of `radius` (V,3)."""
    directions = rng.standard_normal((count, 3))
    return radius * directions / np.linalg.norm(directions, axis=1, keepdims=True)


def unseen_views(mesh, config: dict, seed: int) -> dict:
    """The object's views from `closed_loop.views` random viewpoints, with the sensor noise;
    viewpoints and noise both from SeedSequence([object seed, VIEWPOINT_STREAM])."""
    rng = np.random.default_rng([seed, VIEWPOINT_STREAM])
    viewpoints = unseen_viewpoints(config["closed_loop"]["views"], config["views"]["radius"],
                                   rng)
    return render_views(mesh, config, rng, viewpoints)


def picks_of_view(models: list, found, seed: int, view: int, phases: Phases) -> list[dict]:
    """Each model's choice among a view's candidates, and the random reference's; each
    model's scoring timed as the phase `score METHOD`."""
    rows = []
    for model, info in models:
        with phases.timed(f"score {info['method']}"):
            rows.append({"method": info["method"], **summary(choose(model, info, found))})
    rng = np.random.default_rng([seed, RANDOM_STREAM, view])
    standoff = models[0][1]["standoff"]
    grasp = found.pose(int(rng.integers(len(found.index))), standoff)
    rows.append({"method": "random", "hypotheses": len(found.index), "score": np.nan,
                 "tau": np.nan, "predicted": np.nan, **printed_pose_columns(grasp)})
    return rows


def summary(result: dict) -> dict:
    return {"hypotheses": result["hypotheses"], "score": result["score"],
            "tau": result["tau"], "predicted": float(result["predicted_success"]),
            **printed_pose_columns(result["grasp"])}


def printed_pose_columns(printed: dict) -> dict:
    """The POSE_COLUMNS of a grasp as predict prints it."""
    return Grasp(printed["position"], printed["quaternion_xyzw"]).to_columns()


def no_candidate(models: list) -> list[dict]:
    """The picks of a view without any candidate: every method and the reference fail."""
    return [{"method": name, "hypotheses": 0, "predicted": 0.0}
            for name in [info["method"] for _, info in models] + ["random"]]


def object_loop(name: str, mesh, seed: int, models: list, config: dict,
                mesh_frames: bool = False, phases: Phases | None = None) -> list[dict]:
    """Every view's picks of one object, each executed; rows of COLUMNS (without the job's
    keys). mesh_frames: the candidates' normals are the mesh's at the cloud's points
    (render.mesh_normals), not estimated from the cloud: what deployment would do with
    training's frames (benchmarks/bench_frames.py). `phases`: the seconds of rendering
    (views), the candidates, each model's scoring and the trials are added to it."""
    phases = Phases() if phases is None else phases
    with phases.timed("views"):
        views = unseen_views(f"{mesh}/mesh.obj", config, seed)
    trials, settings = config["execution"]["trials"], models[0][1]["settings"]
    scene = make_scene(load_mesh(f"{mesh}/mesh.obj")) if mesh_frames else None
    rows = []
    with GraspSimulator(f"{mesh}/object.urdf", config) as sim:
        for v, pose in enumerate(views["camera_poses"]):
            # As `topgrasp predict` reads a cloud file: float64 points.
            points = views["points"][views["view_offsets"][v]:views["view_offsets"][v + 1]]
            points = points.astype(np.float64)
            normals = mesh_normals(scene, points, pose[:3, 3]) if mesh_frames else None
            try:
                with phases.timed("candidates"):
                    found = candidates(settings, points, pose, normals=normals)
                picks = picks_of_view(models, found, seed, v, phases)
            except ValueError:  # no candidate in this cloud
                picks = no_candidate(models)
            tried = {}  # pose -> counts: models that return the same grasp share its trials
            for pick in picks:
                counts = dict.fromkeys(OUTCOMES, 0)
                if pick["hypotheses"]:
                    pose = tuple(pick[key] for key in POSE_COLUMNS)
                    if pose not in tried:
                        with phases.timed("trials"):
                            tried[pose] = view_trials(sim, pick, seed, v, trials, config)
                    counts = tried[pose]
                done = sum(counts.values())
                rows.append({**pick, "set": f"{name}/{v}", "object": name, "view": v,
                             "trials": done, **counts,
                             "success_rate": counts[Outcome.SUCCESS] / done if done else 0.0})
    return rows


def view_trials(sim: GraspSimulator, pick: dict, seed: int, view: int, trials: int,
                config: dict) -> dict:
    """{outcome: count} of `trials` attempts at a pick's pose, perturbed from
    SeedSequence([object seed, TRIAL_STREAM, view]): every pose at a view meets the same
    perturbations, so one pose is tried once per view whichever models return it."""
    counts = dict.fromkeys(OUTCOMES, 0)
    rng = np.random.default_rng([seed, TRIAL_STREAM, view])
    for outcome in perturbed_trials(sim, Grasp.from_row(pick), rng, trials, config):
        counts[outcome] += 1
    return counts


def run(args) -> Logged:
    split = pd.read_csv(args.split)
    _, test_part = fold_parts(args.fold, args.config["split"]["folds"])
    test = set(split.loc[(split["split"] == test_part) & (split["group"] == args.group),
                         "object"])
    models = []
    for path in args.models:
        try:
            models.append(model_archive.load(path))
        except model_archive.ModelFileError as error:  # e.g. a group without training data
            print(f"skipped: {error}")
    rows, phases = [], Phases()
    if models:
        for mesh, seed in zip(args.meshes, args.seeds, strict=True):
            if Path(mesh).name in test:
                rows += object_loop(Path(mesh).name, mesh, seed, models, args.config,
                                    phases=phases)
    print(phases.line())  # where the job's time went: benchmarks/scale_model.py reads it
    keys = {"group": args.group, "standoff": args.standoff, "fold": args.fold,
            "seed": args.seed}
    # The counts stay integers when a job has no row (a group without models or test objects).
    counts = dict.fromkeys(["view", "hypotheses", "trials", *OUTCOMES], "int64")
    table = pd.DataFrame(rows).assign(**keys).reindex(columns=COLUMNS).astype(counts)
    io.write_parquet(args.out, table)
    return Logged(metrics={"views": table["set"].nunique(), **success_metrics(table, args)})
