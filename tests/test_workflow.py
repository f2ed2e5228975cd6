"""The Snakemake workflow itself: config validation at start-up, the whole DAG, a smoke run of
config/smoke.yaml and its reproducibility. Runs real `snakemake` in temporary directories."""

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SNAKEMAKE = [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile")]


def snakemake(workdir, *args, configfile=ROOT / "config" / "smoke.yaml", check=True):
    command = [*SNAKEMAKE, "--directory", str(workdir), "--configfile", str(configfile), *args]
    result = subprocess.run(command, capture_output=True, text=True, timeout=900)
    if check and result.returncode != 0:
        raise AssertionError(f"snakemake failed:\n{result.stdout[-3000:]}\n{result.stderr[-3000:]}")
    return result


def write_config(path, **overrides):
    config = yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())
    config.update(overrides)
    path.write_text(yaml.safe_dump(config))
    return path


@pytest.mark.parametrize(
    ("overrides", "named"),
    [
        ({"viewz": {"count": 3}}, "viewz"),
        ({"views": {"cuont": 3}}, "cuont"),
        ({"views": {"count": "three"}}, "'three' is not of type 'integer'"),
        ({"grasps": {"rolls": 0}}, "rolls"),
        ({"sources": {"random_urdfs": 0, "named": [], "bottles": 0}}, "yields no objects"),
        ({"mesh_dir": "/no/such/folder"}, "mesh_dir"),
    ],
)
def test_bad_config_fails_before_any_job_naming_the_key(tmp_path, overrides, named):
    config = write_config(tmp_path / "bad.yaml", **overrides)
    result = snakemake(tmp_path, "-n", configfile=config, check=False)
    assert result.returncode != 0
    assert named in result.stdout + result.stderr
    assert not (tmp_path / "results").exists()


def test_dry_run_shows_the_whole_dag(tmp_path):
    out = snakemake(tmp_path, "-n").stdout
    objects = 1 + 2 + 1  # smoke.yaml: random_urdfs 1, named [duck, mug], bottles 1
    for rule in ("preprocess", "render", "grasps", "simulate"):
        assert any(line.split() == [rule, str(objects)] for line in out.splitlines()), rule


DATA_FILES = ["results/catalog.csv", "results/grasps/*.parquet", "results/labels/*.parquet"]


@pytest.fixture(scope="module")
def smoke_runs(tmp_path_factory):
    """The smoke pipeline, run twice from scratch in two directories."""
    runs = []
    for name in ("first", "second"):
        workdir = tmp_path_factory.mktemp(name)
        snakemake(workdir, "-j2", "all")
        runs.append(workdir)
    return runs


@pytest.mark.slow
def test_smoke_run_produces_every_stage_output(smoke_runs):
    workdir = smoke_runs[0]
    catalog = pd.read_csv(workdir / "results" / "catalog.csv")
    assert (catalog["status"] == "ok").all(), catalog[["object", "reason"]]
    for name in catalog["object"]:
        for path in (f"views/{name}.npz", f"grasps/{name}.parquet", f"labels/{name}.parquet"):
            assert (workdir / "results" / path).stat().st_size > 0, path
        labels = pd.read_parquet(workdir / "results" / f"labels/{name}.parquet")
        grasps = pd.read_parquet(workdir / "results" / f"grasps/{name}.parquet")
        assert labels["grasp_id"].tolist() == grasps["grasp_id"].tolist()
    for rule in ("preprocess", "render", "simulate"):
        assert len(list((workdir / "results" / "benchmarks" / rule).glob("*.tsv"))) == len(catalog)
    assert len(list((workdir / "logs").rglob("*.log"))) == 4 * len(catalog) + 1


@pytest.mark.slow
def test_same_config_and_seed_give_byte_identical_data(smoke_runs):
    first, second = smoke_runs
    files = sorted(p.relative_to(first) for pattern in DATA_FILES for p in first.glob(pattern))
    assert len(files) == 1 + 2 * 4
    for relative in files:
        assert (first / relative).read_bytes() == (second / relative).read_bytes(), relative
