import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import ROOT, snakemake, write_config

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
    """The smoke pipeline, run twice from scratch in two directories (shared by test files):
    the first as config/smoke.yaml is, the second training stand-off 0 alone, which is all
    the reproducibility test needs of it (the same data, and the same rows of every table
    for the stand-off both trained) at about two thirds of the first's jobs.

    While developing, TOPGRASP_SMOKE_RUNS=DIR1:DIR2 reuses two finished runs instead."""
    if os.environ.get("TOPGRASP_SMOKE_RUNS"):
        return [Path(d) for d in os.environ["TOPGRASP_SMOKE_RUNS"].split(":")]
    first, second = tmp_path_factory.mktemp("first"), tmp_path_factory.mktemp("second")
    snakemake(first, "-j2", "all")
    training = yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())["training"]
    config = write_config(second / "standoff0.yaml", training={**training, "standoffs": [0]})
    snakemake(second, "-j2", "all", configfile=config)
    return [first, second]
