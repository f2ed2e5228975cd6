import os
from pathlib import Path

import numpy as np
import pytest
from helpers import snakemake_side_by_side

from topgrasp.config import load_config


@pytest.fixture
def config():
    """The default config, validated against the schema, as every stage receives it."""
    return load_config()


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture(scope="session")
def smoke_runs(tmp_path_factory):
    """The smoke pipeline, run twice from scratch in two directories (shared by test files).

    While developing, TOPGRASP_SMOKE_RUNS=DIR1:DIR2 reuses two finished runs instead."""
    if os.environ.get("TOPGRASP_SMOKE_RUNS"):
        return [Path(d) for d in os.environ["TOPGRASP_SMOKE_RUNS"].split(":")]
    runs = [tmp_path_factory.mktemp(name) for name in ("first", "second")]
    # Side by side, a job at a time each: the machine's two cores as with one run after the
    # other at -j2, but neither run's serial stretches (the catalog, sets, evaluate, report)
    # leave a core idle.
    snakemake_side_by_side(runs, "-j1", "all")
    return runs
