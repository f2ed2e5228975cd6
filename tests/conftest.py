import numpy as np
import pytest
import trimesh

from topgrasp.config import load_config


@pytest.fixture
def config():
    """The default config, validated against the schema, as every stage receives it."""
    return load_config()


@pytest.fixture
def rng():
    return np.random.default_rng(0)


def write_box(path, extents, **kwargs):
    mesh = trimesh.creation.box(extents=extents, **kwargs)
    mesh.export(path)
    return path


@pytest.fixture(scope="session")
def smoke_runs(tmp_path_factory):
    """The smoke pipeline, run twice from scratch in two directories (shared by test files)."""
    from test_workflow import snakemake

    runs = []
    for name in ("first", "second"):
        workdir = tmp_path_factory.mktemp(name)
        snakemake(workdir, "-j2", "all")
        runs.append(workdir)
    return runs
