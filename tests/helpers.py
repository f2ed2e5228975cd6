"""What several test files share: running the real `snakemake` on a config, and meshes
made on the spot (good ones and the faulty kinds preprocessing must reject)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import trimesh
import yaml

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
