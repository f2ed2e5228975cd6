import json

import numpy as np
import pybullet
import pytest
import trimesh
from helpers import flat_mesh, nan_mesh, random_bytes, soup_mesh, write_box

from topgrasp.preprocess import preprocess


def run(tmp_path, config, path, group="small", target=0.06, source="mesh_dir", name="thing"):
    out = tmp_path / "out" / name
    meta = preprocess(name, source, str(path), group, target, 7, out, config)
    assert json.loads((out / "meta.json").read_text()) == meta
    return meta, out


def test_box_is_centred_scaled_decomposed_and_loads_in_pybullet(tmp_path, config):
    path = write_box(tmp_path / "box.obj", [0.2, 0.1, 0.1])
    meta, out = run(tmp_path, config, path, target=0.06)
    assert meta["status"] == "ok" and meta["watertight"]
    assert meta["max_extent"] == pytest.approx(0.06)
    assert meta["scale"] == pytest.approx(0.3)
    mesh = trimesh.load(out / "mesh.obj", force="mesh")
    np.testing.assert_allclose(mesh.bounds.mean(axis=0), 0.0, atol=1e-9)
    volume = 0.06 * 0.03 * 0.03
    expected = np.clip(config["mesh"]["density"] * volume, config["mesh"]["min_mass"], None)
    assert meta["mass"] == pytest.approx(expected)
    assert meta["collision_pieces"] >= 1
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(out / "object.urdf"), physicsClientId=client)
        assert pybullet.getDynamicsInfo(body, -1, physicsClientId=client)[0] == pytest.approx(
            meta["mass"], rel=1e-4)
    finally:
        pybullet.disconnect(client)
    collision = trimesh.load(out / "collision.obj", force="mesh")
    np.testing.assert_allclose(collision.bounds, mesh.bounds, atol=0.001)


def test_user_mesh_group_by_size_and_millimetre_mesh_is_rescaled(tmp_path, config):
    path = write_box(tmp_path / "cup.obj", [0.05, 0.05, 0.1])
    meta, _ = run(tmp_path, config, path, group=None, target=float("nan"))
    assert (meta["group"], meta["scale"], meta["repairs"]) == ("medium", 1.0, "")
    path = write_box(tmp_path / "mm.obj", [50.0, 50.0, 100.0])  # millimetres
    meta, _ = run(tmp_path, config, path, group=None, target=float("nan"), name="mm")
    assert meta["status"] == "ok" and meta["group"] == "medium"
    assert meta["max_extent"] == pytest.approx(0.1)
    assert "read as millimetres" in meta["repairs"]
    path = write_box(tmp_path / "huge.obj", [800.0, 800.0, 400.0])  # no unit makes it fit
    meta, _ = run(tmp_path, config, path, group=None, target=float("nan"), name="huge")
    assert meta["group"] == "large" and meta["max_extent"] == pytest.approx(0.3)
    assert "outside every group's range, scaled to 0.3 m" in meta["repairs"]


def test_duplicate_vertices_are_merged(tmp_path, config):
    box = trimesh.creation.box(extents=[0.05, 0.05, 0.05])
    soup = trimesh.Trimesh(box.vertices[box.faces].reshape(-1, 3),
                           np.arange(len(box.faces) * 3).reshape(-1, 3), process=False)
    soup.export(tmp_path / "soup.obj")
    meta, _ = run(tmp_path, config, tmp_path / "soup.obj")
    assert meta["status"] == "ok" and meta["watertight"]
    assert "merged 28 duplicate vertices" in meta["repairs"]


@pytest.mark.parametrize(
    ("make", "reason"),
    [
        (lambda p: p.write_bytes(b""), "missing or empty"),
        (random_bytes, "broken.obj"),
        (nan_mesh, "non-finite"),
        (flat_mesh, "flat"),
        (soup_mesh, "triangle soup"),
    ],
    ids=["empty", "random-bytes", "nan-vertices", "flat", "soup"],
)
def test_bad_meshes_are_rejected_with_a_reason(tmp_path, config, make, reason):
    path = tmp_path / "broken.obj"
    make(path)
    meta, out = run(tmp_path, config, path)
    assert meta["status"] == "rejected"
    assert reason in meta["reason"]
    assert not (out / "mesh.obj").exists()


def test_bottles_are_generated_watertight_in_range(tmp_path, config):
    meta, _ = run(tmp_path, config, "", group="bottles", target=0.2, source="bottles")
    assert meta["status"] == "ok" and meta["watertight"]
    assert meta["extent_z"] == pytest.approx(0.2)
    assert meta["extent_x"] < 0.085  # a body the hand can close around, at least sometimes
