import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import snakemake

from topgrasp.config import load_config

# Tests that share a run (a fixture that runs the DAG) go to one pytest-xdist worker, which
# makes the run once: fixture -> group. Every other test goes to whichever worker is free, so
# unit tests use the second core while a run's serial phases leave it idle.
SHARED_RUNS = {"smoke_runs": "smoke", "user_run": "user-meshes", "panda_run": "panda"}


def pytest_collection_modifyitems(items):
    for item in items:
        groups = {SHARED_RUNS[name] for name in item.fixturenames if name in SHARED_RUNS}
        if len(groups) > 1:
            raise pytest.UsageError(f"{item.nodeid} uses the runs of two groups: {groups}")
        if groups:
            item.add_marker(pytest.mark.xdist_group(groups.pop()))


@pytest.fixture
def config():
    """The default config, validated against the schema, as every stage receives it."""
    return load_config()


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture(scope="session")
def smoke_runs(tmp_path_factory):
    """The smoke pipeline (config/smoke.yaml) from scratch, and a second run for the
    reproducibility test that shares the first's data: a copy of the first (with Snakemake's
    records) in which every method's training of one group (RETRAINED_GROUP), and everything
    after it, runs again. That the data themselves come out byte-identical from scratch is
    what test_interrupt.py's run checks against the first.

    While developing, TOPGRASP_SMOKE_RUNS=DIR1:DIR2 reuses two finished runs instead."""
    if os.environ.get("TOPGRASP_SMOKE_RUNS"):
        return [Path(d) for d in os.environ["TOPGRASP_SMOKE_RUNS"].split(":")]
    first = tmp_path_factory.mktemp("first")
    snakemake(first, "-j2", "all")
    second = tmp_path_factory.mktemp("second") / "run"
    shutil.copytree(first, second, symlinks=True)
    retrained = [str(p.relative_to(first)) for p in
                 sorted(first.glob(f"results/scores/*/{RETRAINED_GROUP}_*.parquet"))]
    snakemake(second, "-j2", "all", "--forcerun", *retrained)
    return [first, second]


# The smoke group the reproducibility run trains again: positives in both of its splits.
RETRAINED_GROUP = "small"
