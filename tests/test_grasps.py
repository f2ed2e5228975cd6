import numpy as np
import pandas as pd
import pybullet
import trimesh

from topgrasp import io
from topgrasp.cli import main
from topgrasp.grasps import (
    Grasp,
    face_areas_and_normals,
    farthest_points,
    pose_arrays,
    sample_grasps,
    sample_surface,
)


def test_grasp_grid_counts_order_and_poses(config, rng):
    settings = config["grasps"]
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    grasps = sample_grasps(sphere.triangles, settings, rng)
    points, rolls = settings["contact_points"], settings["rolls"]
    assert len(grasps) == points * rolls * 2
    assert (grasps["grasp_id"] == np.arange(len(grasps))).all()
    assert (grasps.groupby("point_id").size() == rolls * 2).all()
    assert sorted(grasps["standoff"].unique()) == [0.0, settings["standoff"]]
    contact = grasps[["contact_x", "contact_y", "contact_z"]].to_numpy()
    normal = grasps[["normal_x", "normal_y", "normal_z"]].to_numpy()
    # Outward normals on a sphere point away from its centre.
    assert (np.sum(normal * contact, axis=1) / np.linalg.norm(contact, axis=1) > 0.95).all()
    position, _ = pose_arrays(grasps)
    np.testing.assert_allclose(position, contact + grasps[["standoff"]].to_numpy() * normal)
    for row in grasps.sample(10, random_state=0).itertuples():
        quaternion = Grasp.from_row(row._asdict()).quaternion.tolist()
        r = np.array(pybullet.getMatrixFromQuaternion(quaternion)).reshape(3, 3)
        np.testing.assert_allclose(r[:, 2], -np.array([row.normal_x, row.normal_y,
                                                       row.normal_z]), atol=1e-9)
    assert grasps["roll"].between(0, np.pi, inclusive="left").all()


def test_contact_points_are_spread_evenly(config, rng):
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    settings = {**config["grasps"], "contact_points": 40}
    grasps = sample_grasps(sphere.triangles, settings, rng).drop_duplicates("point_id")
    points = grasps[["contact_x", "contact_y", "contact_z"]].to_numpy()
    spacing = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(spacing, np.inf)
    uniform = trimesh.sample.sample_surface(sphere, 40, seed=1)[0]
    random_spacing = np.linalg.norm(uniform[:, None] - uniform[None], axis=2)
    np.fill_diagonal(random_spacing, np.inf)
    assert spacing.min() > 2 * random_spacing.min()


def test_surface_sampling_is_trimeshs_bit_for_bit(tmp_path):
    """grasps reads and samples the mesh without trimesh (a second of start-up), but must
    give the points, faces and normals trimesh gives, so the grasps files stay the same."""
    rng = np.random.default_rng(5)
    box = trimesh.creation.box([0.03, 0.05, 0.08])
    blob = trimesh.creation.icosphere(subdivisions=3, radius=0.04)
    blob.vertices *= rng.uniform(0.7, 1.3, size=(len(blob.vertices), 1))  # uneven faces
    degenerate = trimesh.Trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0]],
                                 [[0, 1, 2], [0, 1, 3]], process=False)  # a zero-area face
    for k, mesh in enumerate([box, blob, degenerate]):
        mesh.export(tmp_path / f"{k}.obj")
        loaded = trimesh.load(tmp_path / f"{k}.obj", force="mesh")  # as grasps once read it
        vertices, faces = io.read_obj(tmp_path / f"{k}.obj")
        areas, normals = face_areas_and_normals(vertices[faces])
        assert np.array_equal(areas, loaded.area_faces)
        assert np.array_equal(normals, loaded.face_normals)
        for seed in (0, 123):
            points, index = sample_surface(vertices[faces], areas, 500, seed)
            expected, expected_index = trimesh.sample.sample_surface(loaded, 500, seed=seed)
            assert np.array_equal(index, expected_index)
            assert np.array_equal(points, expected)


def test_farthest_points_picks_extremes():
    line = np.linspace(0, 1, 11)[:, None] * [1.0, 0.0, 0.0]
    assert list(farthest_points(line, 3)) == [0, 10, 5]


def test_cli_is_deterministic_and_empty_for_rejected_objects(tmp_path, config):
    import json

    folder = tmp_path / "ball"  # as preprocess writes it: mesh.obj, meta.json
    folder.mkdir()
    trimesh.creation.icosphere(subdivisions=2, radius=0.04).export(folder / "mesh.obj")
    (folder / "meta.json").write_text(json.dumps({"status": "ok", "reason": ""}))
    args = ["grasps", "--config", json.dumps(config), "--seed", "3", "--mesh", str(folder)]
    main([*args, "--out", str(tmp_path / "a.parquet")])
    main([*args, "--out", str(tmp_path / "b.parquet")])
    assert (tmp_path / "a.parquet").read_bytes() == (tmp_path / "b.parquet").read_bytes()
    (folder / "meta.json").write_text(json.dumps({"status": "rejected", "reason": "flat"}))
    main([*args, "--out", str(tmp_path / "c.parquet")])
    empty = pd.read_parquet(tmp_path / "c.parquet")
    assert len(empty) == 0
    assert list(empty.columns) == list(pd.read_parquet(tmp_path / "a.parquet").columns)
