"""Objects from elsewhere (config `transfer`, topgrasp.transfer): their objects are listed
apart from the run's own, go through the data stages on their own, are never trained on, and
are scored, executed and run through the closed loop by the run's final models."""

import shutil
from collections import Counter

import numpy as np
import pandas as pd
import pytest
import trimesh
from helpers import snakemake, write_config

from topgrasp import io
from topgrasp.comparisons import TOO_FEW
from topgrasp.config import load_config
from topgrasp.sources import ConfigError, list_objects, transfer_objects
from topgrasp.transfer import gap_rows, transfer_table

MESHES = {
    "box.obj": lambda p: trimesh.creation.box(extents=[0.05, 0.03, 0.04]).export(p),
    "can.stl": lambda p: trimesh.creation.cylinder(radius=0.03, height=0.12).export(p),
    "ring.ply": lambda p: trimesh.creation.torus(major_radius=0.08,
                                                 minor_radius=0.015).export(p),
    "empty.obj": lambda p: p.write_bytes(b""),  # rejected, the others go on
}


def mesh_folder(folder):
    folder.mkdir(parents=True, exist_ok=True)
    for name, make in MESHES.items():
        make(folder / name)
    return folder


def test_transfer_objects_are_listed_apart_under_their_sets_name(tmp_path):
    folder = mesh_folder(tmp_path / "elsewhere")
    config = load_config({"transfer": {"mesh_dir": str(folder), "name": "shop"}})
    own = list_objects(config)
    table = transfer_objects(config, own)
    assert list(table["object"]) == ["shop_box", "shop_can", "shop_empty", "shop_ring"]
    assert (table["source"] == "transfer").all() and (table["group"] == "").all()
    assert not set(table["object"]) & set(own["object"])
    assert transfer_objects(load_config({}), own).empty  # no transfer set: no objects
    clash = own.assign(object=["shop_box", *own["object"][1:]])
    with pytest.raises(ConfigError, match=r"transfer.name.*\['shop_box'\]"):
        transfer_objects(config, clash)
    with pytest.raises(ConfigError, match="transfer.mesh_dir: .* is not a folder"):
        transfer_objects(load_config({"transfer": {"mesh_dir": str(tmp_path / "none")}}))
    (tmp_path / "bare").mkdir()
    with pytest.raises(ConfigError, match="no OBJ/STL/PLY/OFF mesh"):
        transfer_objects(load_config({"transfer": {"mesh_dir": str(tmp_path / "bare")}}))


def per_set(objects, value_of, method="cnn"):
    return pd.DataFrame([{"group": "small", "standoff": 0, "method": method, "seed": 0,
                          "fold": 0, "object": o, "set": f"{o}/{v}", "top1": value_of(k)}
                         for k, o in enumerate(objects) for v in range(2)])


def test_the_gap_resamples_the_two_sets_of_objects_independently(config):
    own = per_set([f"a{k}" for k in range(8)], lambda k: 1.0)
    other = per_set([f"b{k}" for k in range(6)], lambda k: float(k % 2))
    settings = {**config["evaluation"], "bootstrap": 500}
    (row,) = gap_rows(own, other, "top-1", settings, 0)
    assert (row["in"], row["transfer"], row["gap"]) == (1.0, 0.5, 0.5)
    assert row["in_low"] == row["in_high"] == 1.0  # every own object scores 1
    assert 0 < row["gap_low"] < 0.5 < row["gap_high"] <= 1.0  # the transfer set's spread
    few = gap_rows(own, other[other["object"].isin(["b0", "b1"])], "top-1", settings, 0)
    assert np.isnan(few[0]["gap_low"]) and few[0]["transfer_objects"] == 2
    table = transfer_table(pd.DataFrame(few), 0, "top-1")
    assert table.loc["CNN", "Small"] == f"1.00 · 0.50 · gap +0.50 ({TOO_FEW})"
    assert table.loc["CNN", "Large"] == "n/a"


def jobs(out: str) -> Counter:
    table = out[out.index("Job stats:"):].split("\n\n")[0].splitlines()[3:]
    counts = Counter({line.split()[0]: int(line.split()[1]) for line in table})
    del counts["total"]
    return counts


@pytest.mark.slow
def test_a_transfer_set_runs_its_own_data_never_trains_and_is_scored(smoke_runs, tmp_path):
    workdir = tmp_path / "run"
    shutil.copytree(smoke_runs[0], workdir, symlinks=True)
    folder = mesh_folder(tmp_path / "elsewhere")
    config = write_config(tmp_path / "config.yaml",
                          transfer={"mesh_dir": str(folder), "name": "shop"})
    planned = jobs(snakemake(workdir, "-n", "all", configfile=config).stdout)
    # Its four objects' data stages and its own jobs; nothing of the run's own objects is
    # simulated or trained again (the report's page names the changed config).
    per_object = {"preprocess", "render", "grasps", "simulate", "templates"}
    assert {rule: planned[rule] for rule in per_object} == dict.fromkeys(per_object, 4)
    assert set(planned) - per_object == {
        "transfer_catalog", "transfer_binarize", "transfer_dataset", "transfer_scores",
        "transfer_execute", "transfer_closed_loop", "transfer_report", "report", "all"}
    snakemake(workdir, "-j2", "all", configfile=config)
    results = workdir / "results"
    catalog = io.read_csv(results / "transfer" / "catalog.csv").set_index("object")
    assert catalog.loc["shop_empty", "status"] == "rejected"
    assert (catalog.drop("shop_empty")["status"] == "ok").all()
    names = set(catalog.index)
    # No training input, training job or τ ever saw them.
    for path in (results / "dataset").glob("*.parquet"):
        assert not names & set(pd.read_parquet(path).get("object", [])), path
    for path in (results / "scores").glob("*/*.parquet"):
        assert not names & set(pd.read_parquet(path)["object"]), path
    scored = pd.concat([pd.read_parquet(p) for p in (results / "transfer" / "scores")
                        .glob("*/*.parquet")])
    assert set(scored.loc[scored["split"] == "test", "object"]) == names - {"shop_empty"}
    assert not names & set(scored.loc[scored["split"] == "train", "object"])
    table = pd.read_csv(results / "transfer" / "table.csv")
    assert set(table["metric"]) == {"top-1", "executed success", "closed-loop success"}
    assert set(table["group"]) <= {"small", "medium", "large", "all"} and len(table) > 0
    assert "all" in set(table["group"])  # the groups together
    executed = pd.concat([pd.read_parquet(p) for p in (results / "transfer" / "execution")
                          .glob("*/*.parquet")])
    assert set(executed["object"]) <= names and executed["trials"].gt(0).all()
    assert (results / "transfer" / "table.md").read_text().startswith("**top-1")
