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
