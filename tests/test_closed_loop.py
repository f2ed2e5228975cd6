"""The closed loop: unseen viewpoints, and on the smoke run, that each executed grasp is the
one `topgrasp predict` returns for the same cloud and camera."""

import json
import subprocess
import sys

import numpy as np
import open3d as o3d
import pandas as pd
import pytest
from helpers import ROOT

from topgrasp.closed_loop import unseen_viewpoints, unseen_views
from topgrasp.config import load_config_file
from topgrasp.geometry import fibonacci_sphere
from topgrasp.grasps import Grasp
from topgrasp.sources import object_seed


def test_unseen_viewpoints_lie_on_the_sphere_and_are_not_the_training_ones():
    drawn = unseen_viewpoints(500, 0.6, np.random.default_rng([7, 3]))
    np.testing.assert_allclose(np.linalg.norm(drawn, axis=1), 0.6)
    again = unseen_viewpoints(500, 0.6, np.random.default_rng([7, 3]))
    np.testing.assert_array_equal(drawn, again)
    assert np.abs(drawn.mean(axis=0)).max() < 0.05  # uniform: no side preferred
    training = fibonacci_sphere(16, 0.6)
    nearest = np.linalg.norm(drawn[:8, None] - training[None], axis=2).min(axis=1)
    assert nearest.min() > 1e-3


@pytest.mark.slow
def test_each_closed_loop_grasp_is_what_topgrasp_predict_returns(smoke_runs, tmp_path):
    results = smoke_runs[0] / "results"
    rows = pd.read_csv(results / "closed_loop.csv")
    config = load_config_file(ROOT / "config" / "smoke.yaml")
    views_per_object = config["closed_loop"]["views"]
    test = pd.read_csv(results / "dataset" / "split.csv").query("split == 'test'")
    assert set(rows["object"]) <= set(test["object"])
    counts = rows.groupby(["group", "standoff", "seed", "method"])["view"].count()
    assert (counts % views_per_object == 0).all()
    assert {"random", "ranking", "cnn", "forest"} <= set(rows["method"])
    checked = 0
    for row in rows[rows["method"].isin(["ranking", "forest"])
                    & (rows["hypotheses"] > 0)].head(2).itertuples():
        views = unseen_views(results / "meshes" / row.object / "mesh.obj", config,
                             object_seed(config["seed"], row.object))
        view = row.view
        start, end = views["view_offsets"][view:view + 2]
        cloud = tmp_path / f"{row.object}_{view}.ply"
        o3d.io.write_point_cloud(str(cloud), o3d.geometry.PointCloud(
            o3d.utility.Vector3dVector(views["points"][start:end].astype(np.float64))))
        eye = views["camera_poses"][view][:3, 3]
        model = results / "models" / row.method / \
            f"{row.group}_standoff{row.standoff}_fold{row.fold}_seed{row.seed}.model"
        out = subprocess.run(
            [sys.executable, "-m", "topgrasp.cli", "predict", "--model", str(model),
             "--cloud", str(cloud), "--viewpoint", *map(str, eye), "--target", "0", "0", "0"],
            capture_output=True, text=True, check=True).stdout
        predicted = json.loads(out[out.index("{"):])
        np.testing.assert_allclose(predicted["grasp"]["position"],
                                   Grasp.from_row(row._asdict()).position, atol=1e-9)
        assert predicted["score"] == pytest.approx(row.score, rel=1e-6)
        checked += 1
    assert checked == 2
