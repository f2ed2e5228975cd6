"""A user's own folder of meshes (`--config mesh_dir=PATH`), bad ones among them: the whole
pipeline runs on the good meshes, each bad one is rejected or repaired with a reason, and the
good meshes' outputs are the same bytes as in a run without the bad ones."""

import re
from collections import Counter

import numpy as np
import pandas as pd
import pytest
import trimesh
import yaml
from helpers import ROOT, flat_mesh, nan_mesh, random_bytes, snakemake, soup_mesh, write_config

from topgrasp import io, planner

GOOD = {
    "box.obj": lambda p: trimesh.creation.box(extents=[0.05, 0.03, 0.04]).export(p),
    "can.stl": lambda p: trimesh.creation.cylinder(radius=0.03, height=0.12).export(p),
    "ring.ply": lambda p: trimesh.creation.torus(major_radius=0.08,
                                                 minor_radius=0.015).export(p),
}
REJECTED = {
    "empty.obj": lambda p: p.write_bytes(b""),
    "noise.obj": random_bytes,
    "nan.obj": nan_mesh,
    "sheet.stl": flat_mesh,
    "soup.obj": soup_mesh,
}
REPAIRED = {
    "dense.ply": lambda p: trimesh.creation.icosphere(subdivisions=8, radius=0.05).export(p),
    "millimetres.stl": lambda p: trimesh.creation.box(extents=[50.0, 30.0, 40.0]).export(p),
}
GOOD_OUTPUTS = ["views/{}.npz", "grasps/{}.parquet", "robustness/{}.parquet", "templates/{}.npz",
                "templates/{}.parquet"]


def run_on(tmp_path_factory, meshes: dict, *targets):
    # A folder name no shell should see unquoted: were it pasted into a command, the
    # substitution would create PWNED.
    folder = tmp_path_factory.mktemp("meshes") / "my meshes; $(touch PWNED)"
    folder.mkdir()
    for name, make in meshes.items():
        make(folder / name)
    workdir = tmp_path_factory.mktemp("run")
    # The smoke config, training one method (Table 5's other cells are n/a) at both
    # stand-offs: this file tests the meshes and the second stand-off's outputs; the smoke
    # runs test every method.
    training = yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())["training"]
    config = write_config(workdir / "config.yaml", training={
        **training, "methods": ["ranking"], "standoffs": [0, 1]}, mlflow={"log_models": True})
    snakemake(workdir, "-j2", *targets, "--config", f"mesh_dir={folder}", configfile=config)
    assert not list(workdir.rglob("PWNED")) and not list(folder.parent.rglob("PWNED"))
    return workdir / "results"


@pytest.fixture(scope="module")
def user_run(tmp_path_factory):
    return run_on(tmp_path_factory, GOOD | REJECTED | REPAIRED, "all")


@pytest.mark.slow
def test_good_meshes_go_through_every_stage(user_run):
    catalog = io.read_csv(user_run / "catalog.csv").set_index("object")
    ok = catalog.loc[["box", "can", "ring"]]
    assert (ok["status"] == "ok").all()
    assert ok.loc["box", "group"] == "small" and ok.loc["can", "group"] == "medium"
    assert ok.loc["ring", "group"] == "large"
    assert (ok["source"] == "mesh_dir").all() and (ok["scale"] == 1.0).all()
    for name in ok.index:
        labels = pd.read_parquet(user_run / "robustness" / f"{name}.parquet")
        assert len(labels) > 0 and labels["trials"].gt(0).all()
        assert len(pd.read_parquet(user_run / "templates" / f"{name}.parquet")) > 0
    assert (user_run / "table5.md").exists()


@pytest.mark.slow
def test_each_trained_model_is_logged_in_its_training_run(user_run):
    from mlflow.entities import LoggedModelStatus
    from mlflow.tracking import MlflowClient

    client = MlflowClient(f"sqlite:///{user_run / 'mlflow.db'}")
    experiment = client.get_experiment_by_name("topgrasp").experiment_id
    runs = {r.info.run_name: r.info.run_id
            for r in client.search_runs([experiment], max_results=5000)}
    logged = Counter(m.source_run_id for m in client.search_logged_models([experiment])
                     if m.status == LoggedModelStatus.READY)
    # A job without training data writes an empty model file and logs no model.
    trained = [p for p in (user_run / "models").glob("*/*.model") if p.stat().st_size > 0]
    assert len(trained) >= 2
    summary = pd.read_csv(user_run / "evaluation" / "summary.csv")
    for path in trained:
        group, standoff, seed = re.fullmatch(r"(\w+)_standoff(\d)_fold0_seed(\d+)",
                                          path.stem).groups()
        run = runs[f"train/{path.parent.name}/{group}/{standoff}/0/{seed}"]
        assert logged[run] == 2, path.name  # the framework model and the planner
        # The planner, registered under its (method, group, stand-off) with its Table 5 cell.
        name = planner.registered_name(path.parent.name, group, int(standoff))
        [version] = [v for v in client.search_model_versions(f"name = '{name}'")
                     if v.run_id == run]
        cell = summary[(summary["metric"] == "top1") & (summary["method"] == "ranking")
                       & (summary["group"] == group) & (summary["standoff"] == int(standoff))]
        assert version.tags["top1"] == f"{cell['value'].iloc[0]:.3f}"
        assert {"fold", "seed", "invocation"} <= set(version.tags)
        assert {"top1_low", "top1_high"} <= set(version.tags) or \
            version.tags["top1_interval"] == "too few objects for an interval"
    assert sum(logged.values()) == 2 * len(trained)


@pytest.mark.slow
def test_the_second_standoff_is_trained_executed_and_reported(user_run):
    for name in ("table5_standoff1.csv", "table5_standoff1.md", "table5_standoff1.png"):
        assert (user_run / name).stat().st_size > 0, name
    assert "stand-off 1" in (user_run / "table5_standoff1.md").read_text()
    summary = pd.read_csv(user_run / "evaluation" / "summary.csv")
    assert set(summary.loc[summary["method"] == "ranking", "standoff"]) == {0, 1}
    executed = pd.read_csv(user_run / "execution.csv")
    assert set(executed["standoff"]) == {0, 1}
    assert "stand-off 1" in (user_run / "execution_table.md").read_text()
    assert list((user_run / "models" / "ranking").glob("*_standoff1_fold0_seed0.model"))


@pytest.mark.slow
def test_bad_meshes_are_rejected_with_reasons_and_empty_outputs(user_run):
    catalog = io.read_csv(user_run / "catalog.csv").set_index("object")
    names = [name.split(".")[0] for name in REJECTED]
    assert (catalog.loc[names, "status"] == "rejected").all()
    reasons = catalog.loc[names, "reason"]
    assert "missing or empty" in reasons["empty"]
    assert "noise.obj" in reasons["noise"]
    assert "non-finite" in reasons["nan"]
    assert "flat" in reasons["sheet"]
    assert "triangle soup" in reasons["soup"]
    for name in names:
        assert len(pd.read_parquet(user_run / "robustness" / f"{name}.parquet")) == 0
        assert len(np.load(user_run / "views" / f"{name}.npz")["depth"]) == 0


@pytest.mark.slow
def test_fixable_meshes_are_repaired_and_say_how(user_run):
    catalog = io.read_csv(user_run / "catalog.csv").set_index("object")
    dense, millimetres = catalog.loc["dense"], catalog.loc["millimetres"]
    assert dense["status"] == "ok" and dense["faces_in"] == 1_310_720
    assert dense["faces"] == 100_000 and "decimated from 1310720" in dense["repairs"]
    assert millimetres["status"] == "ok" and millimetres["max_extent"] == pytest.approx(0.05)
    assert millimetres["group"] == "small" and "read as millimetres" in millimetres["repairs"]
    for name in ("dense", "millimetres"):
        assert len(pd.read_parquet(user_run / "robustness" / f"{name}.parquet")) > 0


@pytest.mark.slow
def test_bad_meshes_change_nothing_for_the_good_ones(user_run, tmp_path_factory):
    # One good mesh alone is enough: ring is the 8th of the folder's 10 files, so an object's
    # data depending on its place among the others would show.
    alone_meshes = {"ring.ply": GOOD["ring.ply"]}
    names = [name.split(".")[0] for name in alone_meshes]
    targets = [path.format(name) for name in names for path in GOOD_OUTPUTS]
    alone = run_on(tmp_path_factory, alone_meshes, *(f"results/{target}" for target in targets))
    for target in [*targets, *(f"meshes/{name}/mesh.obj" for name in names)]:
        assert (alone / target).read_bytes() == (user_run / target).read_bytes(), target
