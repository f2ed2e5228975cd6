"""What several test files share: running the real `snakemake` on a config, and meshes
made on the spot (good ones and the faulty kinds preprocessing must reject)."""

import json
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np
import pandas as pd
import trimesh
import yaml

from topgrasp import cli, dataset
from topgrasp.geometry import hand_rotation, matrix_to_quaternion
from topgrasp.grasps import pose_columns

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]
DATA_FILES = ["results/catalog.csv", "results/grasps/*.parquet", "results/robustness/*.parquet"]


def snakemake(workdir, *args, configfile=ROOT / "config" / "smoke.yaml", check=True):
    # --configfile takes several files: it goes last, or it would swallow the target.
    command = [*SNAKEMAKE, "--directory", str(workdir), *args, "--configfile", str(configfile)]
    # Generous: a loaded machine runs the smoke DAG (48 training jobs) several times slower.
    result = subprocess.run(command, capture_output=True, text=True, timeout=2400)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


def write_config(path, **overrides):
    config = yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())
    config.update(overrides)
    path.write_text(yaml.safe_dump(config))
    return path


def write_box(path, extents, **kwargs):
    mesh = trimesh.creation.box(extents=extents, **kwargs)
    mesh.export(path)
    return path


def flat_mesh(path):
    trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0], [0.1, 0.1, 0]],
                    [[0, 1, 2], [1, 3, 2]]).export(path)


def nan_mesh(path):
    path.write_text("v 0 0 0\nv nan 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\nf 1 2 4\nf 2 3 4\n")


def soup_mesh(path):
    """200 loose triangles in a 6 cm cube: non-manifold, no two share an edge."""
    corners = np.random.default_rng(0).uniform(0.0, 0.06, (600, 3))
    trimesh.Trimesh(corners, np.arange(600).reshape(-1, 3), process=False).export(path)


def random_bytes(path):
    path.write_bytes(np.random.default_rng(0).bytes(4000))


# Physics objects and grasps (test_simulate, test_execute): a 4 x 12 x 12 cm box, URDFs.
BOX = (0.04, 0.12, 0.12)

URDF = """<?xml version="1.0"?>
<robot name="{name}"><link name="object">
  <contact><lateral_friction value="{friction}"/></contact>
  <inertial><origin xyz="0 0 0"/><mass value="{mass}"/>
    <inertia ixx="{i[0]:.6g}" ixy="0" ixz="0" iyy="{i[1]:.6g}" iyz="0" izz="{i[2]:.6g}"/>
  </inertial>
  <collision><geometry>{geometry}</geometry></collision>
</link></robot>
"""


def write_urdf(path, geometry, mass, inertia, friction=0.8):
    path.write_text(URDF.format(name=path.stem, geometry=geometry, mass=mass, i=inertia,
                                friction=friction))
    return path


def box_inertia(mass, extents):
    x, y, z = np.square(extents)
    return mass / 12 * np.array([y + z, x + z, x + y])


def grasp_table(contacts, normals, rolls, standoffs) -> pd.DataFrame:
    """Grasps-file rows (docs/data.md) for contact points, outward normals, rolls, stand-offs."""
    contacts, normals = np.atleast_2d(contacts).astype(float), np.atleast_2d(normals)
    n = len(contacts)
    rolls, standoffs = np.broadcast_to(rolls, n), np.broadcast_to(standoffs, n)
    pos = contacts + standoffs[:, None] * normals
    quat = matrix_to_quaternion(hand_rotation(-normals, rolls))
    columns = {"grasp_id": np.arange(n), "point_id": np.arange(n), "roll_id": np.zeros(n, int),
               "standoff_id": (standoffs > 0).astype(int)}
    for prefix, values in [("contact", contacts), ("normal", normals)]:
        columns.update({f"{prefix}_{a}": values[:, i] for i, a in enumerate("xyz")})
    columns.update(pose_columns(pos, quat))
    return pd.DataFrame({**columns, "roll": rolls, "standoff": standoffs})


def top_face_grasps(roll, standoffs=(0.0, 0.02)) -> pd.DataFrame:
    """Contact at the middle of the box's top 4 x 12 cm face (y = +0.06), approach -y.
    Roll 0 puts the closing axis along world x (the 4 cm side), roll pi/2 along z (12 cm)."""
    k = len(standoffs)
    return grasp_table(np.tile([0.0, 0.06, 0.0], (k, 1)), np.tile([0.0, 1.0, 0.0], (k, 1)),
                       roll, np.array(standoffs))


def write_object(results, name, rng):
    """A hand-made object's files as the data stages write them: mesh folder, 2 contact
    points × 1 roll × 2 stand-offs, their trials, and one template per point in each of 2
    views."""
    mesh = results / "meshes" / name
    mesh.mkdir(parents=True)
    for file in ("mesh.obj", "collision.obj", "object.urdf", "meta.json"):
        (mesh / file).write_text(f"{name} {file}\n")
    grasps = pd.DataFrame({
        "grasp_id": range(4), "point_id": [0, 0, 1, 1], "roll_id": 0, "standoff_id": [0, 1] * 2,
        **{f"contact_{a}": rng.uniform(-0.02, 0.02, 4) for a in "xyz"},
        "normal_x": 0.0, "normal_y": 0.0, "normal_z": 1.0, "roll": 0.5,
        "standoff": [0.0, 0.02] * 2, **{f"pos_{a}": rng.uniform(size=4) for a in "xyz"},
        "quat_x": 0.0, "quat_y": 0.0, "quat_z": 0.0, "quat_w": 1.0})
    success = rng.integers(0, 3, 4)
    robustness = pd.DataFrame({"grasp_id": range(4), "trials": 2, "valid": 2, "collision": 0,
                               "no_contact": 0, "slipped": 2 - success, "success": success,
                               "invalid": 0, "p": success / 2})
    index = pd.DataFrame({"object": name, "view": [0, 0, 1, 1], "point_id": [0, 1] * 2,
                          "roll_id": 0, "grasp_id_0": [0, 2] * 2, "grasp_id_1": [1, 3] * 2,
                          "angle": 0.3, "surface_points": 40, "row": 10, "col": 20})
    for folder in ("grasps", "robustness", "templates"):
        (results / folder).mkdir(exist_ok=True)
    grasps.to_parquet(results / "grasps" / f"{name}.parquet")
    robustness.to_parquet(results / "robustness" / f"{name}.parquet")
    index.to_parquet(results / "templates" / f"{name}.parquet")
    np.savez(results / "templates" / f"{name}.npz",
             templates=rng.uniform(size=(4, 3, 8, 8)).astype(np.float16))


def object_files(results, pattern, objects):
    return [str(results / pattern.format(object=name)) for name in objects]


def part_files(results, suffix, folds):
    """The sets' files (`suffix` npy or parquet) of every (group, part), in the rule's order."""
    return [str(results / "dataset" / f"{group}_{part}.{suffix}")
            for group, part in dataset.parts(folds)]


def hand_made_results(results, split: dict, config, folds=1, seed=0):
    """A tiny results/ made by hand up to the sets, which topgrasp dataset makes from it:
    the objects of `split` (name -> its part: train / test, or fold0 ... with `folds`), all
    in the small group, each as write_object makes it."""
    rng = np.random.default_rng(seed)
    for name in split:
        write_object(results, name, rng)
    sources = [("bottles", "named")[i % 2] for i in range(len(split))]
    pd.DataFrame({"object": list(split), "source": sources, "group": "small",
                  "status": "ok", "reason": ""}).to_csv(results / "catalog.csv", index=False)
    (results / "dataset").mkdir()
    pd.DataFrame({"object": list(split), "group": "small", "split": list(split.values())}
                 ).to_csv(results / "dataset" / "split.csv", index=False)
    stage = json.dumps({"seed": 0, "labels": config["labels"], "sets": config["sets"],
                        "split": {**config["split"], "folds": folds}})
    cli.main(["dataset", "--config", stage, "binarize", "--objects", *split, "--robustness",
              *object_files(results, "robustness/{object}.parquet", split),
              "--out", str(results / "dataset" / "labels.parquet")])
    cli.main(["dataset", "--config", stage, "sets", "--objects", *split,
              "--labels", str(results / "dataset" / "labels.parquet"),
              "--split", str(results / "dataset" / "split.csv"),
              "--index", *object_files(results, "templates/{object}.parquet", split),
              "--templates", *object_files(results, "templates/{object}.npz", split),
              "--arrays", *part_files(results, "npy", folds),
              "--indexes", *part_files(results, "parquet", folds),
              "--stats", str(results / "dataset" / "stats.csv")])
    return results


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until_up(url: str, process: subprocess.Popen, log: Path, seconds: float = 180) -> None:
    """Until `url` answers, failing with the server's log if it exits or takes `seconds`."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            urllib.request.urlopen(url, timeout=2)
            return
        except OSError:
            assert process.poll() is None, f"the server exited:\n{log.read_text()[-3000:]}"
            assert time.monotonic() < deadline, f"the server did not start in {seconds} s"
            time.sleep(0.5)
