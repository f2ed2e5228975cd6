import os
import shutil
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
    """The smoke pipeline (config/smoke.yaml) from scratch, and a second run for the
    reproducibility test that shares the first's data: a copy of the first (with Snakemake's
    records), its training and everything after it run again, for stand-off 0 alone. That the
    data themselves come out byte-identical from scratch is what test_interrupt.py's run
    checks against the first.

    While developing, TOPGRASP_SMOKE_RUNS=DIR1:DIR2 reuses two finished runs instead."""
    if os.environ.get("TOPGRASP_SMOKE_RUNS"):
        return [Path(d) for d in os.environ["TOPGRASP_SMOKE_RUNS"].split(":")]
    first = tmp_path_factory.mktemp("first")
    snakemake(first, "-j2", "all")
    second = tmp_path_factory.mktemp("second") / "run"
    shutil.copytree(first, second, symlinks=True)
    training = yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())["training"]
    config = write_config(second.parent / "standoff0.yaml",
                          training={**training, "standoffs": [0]})
    snakemake(second, "-j2", "all", "--forcerun", "train", configfile=config)
    return [first, second]
