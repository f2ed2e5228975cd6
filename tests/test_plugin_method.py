"""A method added from outside the project: a module in a folder of its own, declared by the
entry point a package would declare (`[project.entry-points."topgrasp.methods"]`, here as
the dist-info folder that `pip install` leaves), flows through the real DAG, MLflow included,
to the tables and to `topgrasp predict`, with no file of the project edited; its own config
block (`Method.settings`) joins the schema."""

import dataclasses
import json
import os
import shutil
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from helpers import snakemake, write_config
from snakemake.exceptions import WorkflowError

from topgrasp import methods, tuning
from topgrasp.config import load_config, schema

BRIGHTEST = '''
"""`brightest`: a template's score is the mean of one of its channels, no training at all.
Its own config block, `training.brightest`, says which channel."""
import json

import numpy as np

from topgrasp.methods import Method, ModelKind


class Brightest:
    def __init__(self, channel):
        self.channel = channel

    def score(self, x):
        return np.asarray(x, dtype=np.float32)[:, self.channel].mean(axis=(1, 2))


def fit(data, training, seed, device, log=None):
    return Brightest(training["brightest"]["channel"]), {}


def log(model, example):
    import mlflow

    mlflow.log_dict({"rule": "mean of a template channel", "channel": model.channel},
                    "brightest.json")


KIND = ModelKind("brightest", save=lambda model: json.dumps({"channel": model.channel}).encode(),
                 load=lambda payload, info: Brightest(**json.loads(payload)),
                 score=lambda model, x, device: model.score(x), log=log)
SETTINGS = {"description": "The brightest-channel rule.",
            "properties": {"channel": {"type": "integer", "enum": [0, 1, 2], "default": 0,
                                       "description": "The template channel whose mean is "
                                                      "the score (0: surface)."}}}
METHOD = Method(name="brightest", label="Brightest", config=(), fit=fit, kind=KIND,
                settings=SETTINGS)
'''


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plugin")
    (folder / "brightest_method.py").write_text(BRIGHTEST)
    info = folder / "brightest_method-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: brightest-method\n"
                                   "Version: 0.1\n")
    (info / "entry_points.txt").write_text("[topgrasp.methods]\nbrightest = brightest_method\n")
    return folder


@pytest.fixture
def installed(plugin, monkeypatch):
    """The plug-in installed in this process (on sys.path, the registry read again): its
    Method."""
    monkeypatch.syspath_prepend(str(plugin))
    methods.registry.cache_clear()
    yield methods.get("brightest")
    monkeypatch.undo()
    methods.registry.cache_clear()
    sys.modules.pop("brightest_method", None)


def test_a_plugin_methods_own_config_block_is_validated_and_reaches_its_fit(installed):
    assert installed.config == ("brightest",)  # its block is one of the blocks it reads
    assert "brightest" in schema()["properties"]["training"]["properties"]
    assert load_config()["training"]["brightest"] == {"channel": 0}  # the default
    training = load_config({"training": {"brightest": {"channel": 2}}})["training"]
    # common.smk's method_config: the method's blocks of the training block, its own among
    # them; so do model files (train.model_info) and tuning grids.
    assert {key: training[key] for key in installed.config} == {"brightest": {"channel": 2}}
    assert len(tuning.candidates(installed, {"brightest": {"channel": [0, 1]}})) == 2
    model, _ = installed.fit(None, training, 0, "cpu")
    x = np.random.default_rng(0).random((4, 3, 5, 5))
    np.testing.assert_allclose(installed.kind.score(model, x, "cpu"), x[:, 2].mean(axis=(1, 2)))
    for wrong, key in (({"channel": "red"}, "channel"), ({"colour": 1}, "colour")):
        with pytest.raises(WorkflowError, match=key):
            load_config({"training": {"brightest": wrong}})


def test_a_method_whose_block_would_replace_a_config_key_is_refused(monkeypatch):
    clash = dataclasses.replace(methods.get("forest"), name="classifier",
                                settings={"description": "?", "properties": {}})
    monkeypatch.setattr(methods, "registry", lambda: {"classifier": clash})
    with pytest.raises(methods.MethodError, match=r"method 'classifier'.*training\.classifier"):
        schema()


@pytest.mark.slow
def test_a_plugin_method_goes_through_the_dag_to_the_tables(smoke_runs, plugin, tmp_path,
                                                            monkeypatch):
    # The smoke run's data, copied with Snakemake's records: only training, evaluation and
    # the report run again.
    workdir = tmp_path / "run"
    shutil.copytree(smoke_runs[0], workdir, symlinks=True)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(plugin),
                                                      os.environ.get("PYTHONPATH", "")]))
    config = write_config(tmp_path / "config.yaml",
                          training={**_smoke_training(), "methods": ["ranking", "brightest"],
                                    "standoffs": [0], "brightest": {"channel": 1}})
    result = snakemake(workdir, "-j2", "all", configfile=config)
    assert "rule preprocess" not in result.stdout  # the data were kept
    results = workdir / "results"
    table = (results / "methods_table.md").read_text()
    assert "**Brightest**" in table and "**OURS**" in table
    summary = pd.read_csv(results / "evaluation" / "summary.csv")
    assert {"brightest", "ranking"} <= set(summary["method"])
    model = next(p for p in (results / "models" / "brightest").glob("*.model")
                 if p.stat().st_size > 0)
    cloud, eye = _test_cloud(results, tmp_path)
    out = subprocess.run([sys.executable, "-m", "topgrasp.cli", "predict", "--model",
                          str(model), "--cloud", str(cloud), "--viewpoint", *map(str, eye)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["method"] == "brightest"


def _smoke_training():
    import yaml
    from helpers import ROOT

    return yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())["training"]


def _test_cloud(results, tmp_path):
    """A test object's first view as a PLY cloud, and the camera position it was seen from."""
    import numpy as np
    import open3d as o3d

    split = pd.read_csv(results / "dataset" / "split.csv")
    name = split.loc[split["split"] == "test", "object"].iloc[0]
    with np.load(results / "views" / f"{name}.npz") as views:
        points = views["points"][views["view_offsets"][0]:views["view_offsets"][1]]
        eye = views["camera_poses"][0][:3, 3]
    path = tmp_path / "cloud.ply"
    o3d.io.write_point_cloud(str(path), o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(points.astype(np.float64))))
    return path, eye
