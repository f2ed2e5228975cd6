"""A user's own folder of meshes (`--config mesh_dir=PATH`), bad ones among them: the whole
pipeline runs on the good meshes, and each bad one is rejected with a reason."""

import numpy as np
import pandas as pd
import pytest
import trimesh
from test_workflow import snakemake

BAD = {
    "empty.obj": lambda p: p.write_bytes(b""),
    "noise.obj": lambda p: p.write_bytes(np.random.default_rng(0).bytes(3000)),
    "sheet.stl": lambda p: trimesh.Trimesh([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]],
                                           [[0, 1, 2]]).export(p),
}


@pytest.fixture(scope="module")
def user_run(tmp_path_factory):
    meshes = tmp_path_factory.mktemp("meshes")
    trimesh.creation.box(extents=[0.05, 0.03, 0.04]).export(meshes / "box.obj")
    trimesh.creation.cylinder(radius=0.03, height=0.12).export(meshes / "can.stl")
    trimesh.creation.torus(major_radius=0.08, minor_radius=0.015).export(meshes / "ring.ply")
    for name, make in BAD.items():
        make(meshes / name)
    workdir = tmp_path_factory.mktemp("run")
    snakemake(workdir, "-j2", "all", "--config", f"mesh_dir={meshes}")
    return workdir / "results"


@pytest.mark.slow
def test_good_meshes_go_through_every_stage(user_run):
    catalog = pd.read_csv(user_run / "catalog.csv").set_index("object")
    ok = catalog[catalog["status"] == "ok"]
    assert sorted(ok.index) == ["box", "can", "ring"]
    assert ok.loc["box", "group"] == "small" and ok.loc["can", "group"] == "medium"
    assert ok.loc["ring", "group"] == "large"
    assert (ok["source"] == "mesh_dir").all() and (ok["scale"] == 1.0).all()
    for name in ok.index:
        labels = pd.read_parquet(user_run / "labels" / f"{name}.parquet")
        assert len(labels) > 0 and labels["trials"].gt(0).all()
        assert len(pd.read_parquet(user_run / "templates" / f"{name}.parquet")) > 0
    assert (user_run / "table5.md").exists()


@pytest.mark.slow
def test_bad_meshes_are_rejected_with_reasons_and_empty_outputs(user_run):
    catalog = pd.read_csv(user_run / "catalog.csv").set_index("object")
    reasons = catalog.loc[["empty", "noise", "sheet"], "reason"]
    assert (catalog.loc[reasons.index, "status"] == "rejected").all()
    assert "missing or empty" in reasons["empty"]
    assert "noise.obj" in reasons["noise"]
    assert "flat" in reasons["sheet"]
    for name in reasons.index:
        assert len(pd.read_parquet(user_run / "labels" / f"{name}.parquet")) == 0
        assert len(np.load(user_run / "views" / f"{name}.npz")["depth"]) == 0
