import os
from pathlib import Path

import numpy as np
import pytest
from helpers import snakemake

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
    runs = []
    for name in ("first", "second"):
        workdir = tmp_path_factory.mktemp(name)
        snakemake(workdir, "-j2", "all")
        runs.append(workdir)
    return runs
