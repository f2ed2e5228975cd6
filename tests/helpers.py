"""What several test files share: running the real `snakemake` on a config, and meshes
made on the spot (good ones and the faulty kinds preprocessing must reject)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import trimesh
import yaml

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
