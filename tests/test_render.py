"""Render stage: ray-cast depth against known geometry, the sensor noise model, the
bounding-box shortcut and the Views output contract (docs/data.md). Real open3d, no mocks."""

import json
import subprocess
import sys

import numpy as np
import pytest
import trimesh

from topgrasp import render
from topgrasp.cli import main
from topgrasp.config import load_config
from topgrasp.geometry import fibonacci_sphere, look_at

DEFAULTS = load_config()
K = render.intrinsics(DEFAULTS["camera"])
W, H = 640, 480
# A quarter-resolution camera for the statistical tests: same field of view, fewer rays.
SMALL = {"width": 160, "height": 120, "fx": 131.25, "fy": 131.25, "cx": 79.5, "cy": 59.5}
NOISE_FREE = {"enabled": False}


def noise(**overrides) -> dict:
    """Noise settings with every effect off except the given ones."""
    off = {"sigma_base": 0.0, "sigma_quad": 0.0, "disparity_step": 0.0,
           "grazing_start_deg": 90.0, "grazing_end_deg": 90.0, "edge_dropout": 0.0}
    return {**DEFAULTS["noise"], **off, **overrides}


def head_on(distance: float) -> np.ndarray:
    """Camera on the +z axis at `distance` from the origin, looking down at it."""
    return look_at(np.array([[0.0, 0.0, distance]]), np.zeros(3))[0]


def depth_of(mesh, pose, k=K, width=W, height=H, bounds=True):
    scene = render.make_scene(mesh)
    hull = mesh.vertices if bounds else None  # as render_views: the vertices' window
    return next(render.render_depths(scene, pose[None], k, width, height, hull))


def test_box_face_head_on(tmp_path):
    path = tmp_path / "box.obj"
    trimesh.creation.box(extents=(0.2, 0.2, 0.02)).export(path)
    mesh = render.load_mesh(str(path))
    pose = head_on(0.5)  # top face at z = 0.01, so 0.49 m from the camera
    depth, cosine = depth_of(mesh, pose)

    # Pixel centres well inside / outside the face's projection (half width 525 * 0.1 / 0.49).
    v, u = np.mgrid[0:H, 0:W]
    half = 525 * 0.1 / 0.49
    inside = (np.abs(u - 319.5) < half - 1) & (np.abs(v - 239.5) < half - 1)
    outside = (np.abs(u - 319.5) > half + 1) | (np.abs(v - 239.5) > half + 1)
    np.testing.assert_allclose(depth[inside], 0.49, atol=1e-5)
    assert np.all(depth[outside] == 0)
    # Incidence cosine between the face normal and each pixel's ray.
    ray_cos = 1 / np.sqrt(1 + ((u - 319.5) / 525) ** 2 + ((v - 239.5) / 525) ** 2)
    np.testing.assert_allclose(cosine[inside], ray_cos[inside], atol=1e-5)

    points, pixels = render.back_project(depth, pose, K)
    assert len(points) == np.count_nonzero(depth)
    np.testing.assert_allclose(points[:, 2], 0.01, atol=1e-5)
    assert np.all(np.abs(points[:, :2]) <= 0.1 + 1e-5)
    np.testing.assert_array_equal(depth[pixels[:, 0], pixels[:, 1]] > 0, True)

    normals = render.estimate_normals(points, pose[:3, 3], radius=0.01, max_nn=30)
    np.testing.assert_allclose(normals, np.tile([0.0, 0.0, 1.0], (len(points), 1)), atol=1e-4)
    # The mesh's own normal at each point, turned toward the eye (an eye below: downward).
    up, scene = np.tile([0.0, 0.0, 1.0], (len(points), 1)), render.make_scene(mesh)
    np.testing.assert_allclose(render.mesh_normals(scene, points, pose[:3, 3]), up, atol=1e-6)
    np.testing.assert_allclose(render.mesh_normals(scene, points, [0, 0, -1]), -up, atol=1e-6)


def test_sphere_matches_analytic_intersection():
    radius = 0.1
    mesh = trimesh.creation.icosphere(subdivisions=5, radius=radius)
    pose = look_at(np.array([[0.3, -0.2, 0.35]]), np.array([0.02, 0.0, -0.01]))[0]
    depth, cosine = depth_of(mesh, pose)

    # Ray o + t d with d = R K^-1 [u, v, 1]; solve |o + t d|^2 = r^2 for the nearer root.
    v, u = np.mgrid[0:H, 0:W].astype(float)
    d = np.stack([(u - 319.5) / 525, (v - 239.5) / 525, np.ones_like(u)], -1) @ pose[:3, :3].T
    o = pose[:3, 3]
    a, b, c = np.sum(d * d, -1), 2 * d @ o, o @ o - radius**2
    disc = b * b - 4 * a * c
    t = np.where(disc > 0, (-b - np.sqrt(np.maximum(disc, 0))) / (2 * a), 0.0)

    # Facets sit inside the sphere by < 2e-5 m; the error grows toward the silhouette.
    facing = (disc > 0) & (cosine > 0.3)
    assert facing.sum() > 10000
    np.testing.assert_allclose(depth[facing], t[facing], atol=1e-4)
    # Hit/miss agrees except in a thin band at the silhouette.
    assert np.mean((depth > 0) != (disc > 0)) < 1e-3


def test_hull_and_bounding_box_windows_equal_the_full_frame():
    mesh = trimesh.creation.box(extents=(0.12, 0.05, 0.08))
    mesh.apply_transform(trimesh.transformations.random_rotation_matrix(np.random.default_rng(1).random(3)))
    mesh.apply_translation([0.03, -0.02, 0.01])
    # Six views around it, one from inside its bounding box (falls back to the full frame).
    poses = look_at(np.concatenate([fibonacci_sphere(6, 0.4), [[0.0, 0.0, 0.03]]]), np.zeros(3))
    # One with the box cut by the image border.
    poses = np.concatenate([poses, look_at(np.array([[0.4, 0.0, 0.0]]), np.array([0, 0.22, 0]))])
    scene = render.make_scene(mesh)
    full = [(d.copy(), c.copy()) for d, c in render.render_depths(scene, poses, K, W, H)]
    for points in (render.box_corners(mesh.bounds), mesh.convex_hull.vertices, mesh.vertices):
        windows = render.pixel_windows(points, poses, K, W, H)
        assert np.all(windows[-2] == (0, H - 1, 0, W - 1))  # the view from inside
        for (depth, cosine), (full_depth, full_cosine) in zip(
            render.render_depths(scene, poses, K, W, H, points), full, strict=True
        ):
            np.testing.assert_array_equal(depth, full_depth)
            np.testing.assert_array_equal(cosine, full_cosine)
    # The last view sees the box, cut by the image border.
    assert np.count_nonzero(full_depth) > 0 and np.count_nonzero(full_depth[:, 0]) > 0


def test_vertices_give_the_hull_window():
    # render_views bounds each view by all vertices, not the convex hull's: the same window.
    rng = np.random.default_rng(4)
    poses = look_at(fibonacci_sphere(16, 0.6), np.zeros(3))
    for mesh in (trimesh.creation.icosphere(3), trimesh.creation.annulus(0.02, 0.05, 0.03),
                 trimesh.Trimesh(rng.normal(0, 0.04, (300, 3)),
                                 rng.integers(0, 300, (200, 3)), process=False)):
        np.testing.assert_array_equal(render.pixel_windows(mesh.vertices, poses, K, W, H),
                                      render.pixel_windows(mesh.convex_hull.vertices, poses, K,
                                                          W, H))


def test_obj_read_as_trimesh_reads_it(tmp_path):
    path = tmp_path / "mesh.obj"
    mesh = trimesh.creation.torus(0.05, 0.015)
    path.write_text(trimesh.exchange.obj.export_obj(mesh, include_texture=False))
    ours, theirs = render.load_mesh(path), trimesh.load(path, force="mesh", process=False)
    np.testing.assert_array_equal(ours.vertices, theirs.vertices)
    np.testing.assert_array_equal(ours.faces, theirs.faces)
    # Quads are left to trimesh, which splits them into triangles.
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    assert render.load_mesh(path).faces.shape == (2, 3)


def test_windows_of_a_hull_behind_or_beside_the_camera():
    hull = trimesh.creation.box(extents=(0.05, 0.05, 0.05)).vertices
    behind = look_at(np.array([[0.5, 0.0, 0.0]]), np.array([1.0, 0.0, 0.0]))
    beside = look_at(np.array([[0.5, -0.2, 0.0]]), np.array([0.5, 1.0, 0.0]))
    np.testing.assert_array_equal(  # the box behind the camera: no shortcut
        render.pixel_windows(hull, behind, K, W, H), [[0, H - 1, 0, W - 1]])
    r0, r1, c0, c1 = render.pixel_windows(hull, beside, K, W, H)[0]  # in front, out of view
    assert r0 > r1 or c0 > c1
    depth, cosine = next(render.render_depths(render.make_scene(trimesh.creation.box(
        extents=(0.05, 0.05, 0.05))), beside, K, W, H, hull))
    assert np.count_nonzero(depth) == 0 and np.count_nonzero(cosine) == 0


@pytest.mark.parametrize("rays_per_cast", [1, 30_000, render.RAYS_PER_CAST])
def test_views_cast_together_or_apart_are_the_same(monkeypatch, rays_per_cast):
    # One view per cast, a few, or all in one: the same images, and the reused images are
    # cleared from one view to the next.
    mesh = trimesh.creation.box(extents=(0.05, 0.05, 0.05))
    poses = look_at(fibonacci_sphere(5, 0.3), np.zeros(3))
    scene, hull = render.make_scene(mesh), mesh.convex_hull.vertices
    alone = [next(render.render_depths(scene, pose[None], K, W, H, hull))[0].copy()
             for pose in poses]
    monkeypatch.setattr(render, "RAYS_PER_CAST", rays_per_cast)
    together = render.render_depths(scene, poses, K, W, H, hull)
    for (depth, _), expected in zip(together, alone, strict=True):
        np.testing.assert_array_equal(depth, expected)
        assert np.count_nonzero(depth) > 1000


def test_batches_keep_to_the_limit():
    assert list(render._batches(np.array([5, 5, 0, 3, 12, 1]), 10)) == [[0, 1, 2], [3], [4], [5]]
    assert list(render._batches(np.array([], int), 10)) == []


@pytest.mark.parametrize("z", [0.5, 1.5])
def test_axial_noise_std_matches_model(z):
    plate = trimesh.creation.box(extents=(4.0, 4.0, 0.01))
    pose = head_on(z + 0.005)
    k = render.intrinsics(SMALL)
    clean, cosine = depth_of(plate, pose, k, 160, 120)
    assert np.all(clean > 0)
    cfg = noise(sigma_base=0.0012, sigma_quad=0.0019)
    noisy = render.apply_noise(clean, cosine, SMALL["fx"], cfg, np.random.default_rng(0))
    err = (noisy - clean).astype(float)
    sigma = 0.0012 + 0.0019 * (z - 0.4) ** 2
    assert abs(err.std() / sigma - 1) < 0.1
    assert abs(err.mean()) < 3 * sigma / np.sqrt(err.size)


def test_disparity_quantization_arithmetic():
    fb, step = 525.0 * 0.075, 0.125
    cfg = noise(disparity_step=step)
    z = np.array([0.45, 0.6, 0.61, 1.2, 3.0])
    expected = fb / (np.round(fb / z / step) * step)
    np.testing.assert_allclose(render.quantize(z, 525.0, cfg), expected, rtol=1e-12)
    assert render.quantize(np.array([0.6]), 525.0, cfg)[0] == pytest.approx(0.6)  # d = 525/8

    # A tilted plate: every returned depth lies on the disparity grid, within half a step.
    plate = trimesh.creation.box(extents=(2.0, 2.0, 0.01))
    pose = look_at(np.array([[0.0, 0.5, 0.7]]), np.zeros(3))[0]
    clean, cosine = depth_of(plate, pose)
    noisy = render.apply_noise(clean, cosine, 525.0, cfg, np.random.default_rng(0))
    valid = clean > 0
    steps = fb / noisy[valid].astype(float) / step
    np.testing.assert_allclose(steps, np.round(steps), atol=2e-3)
    half = clean[valid] ** 2 / fb * step / 2  # depth change of half a disparity step
    assert np.all(np.abs(noisy[valid] - clean[valid]) <= half * 1.01 + 1e-6)
    assert len(np.unique(noisy[valid])) < 0.05 * valid.sum()


def test_grazing_dropout_removes_sphere_silhouette():
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=0.1)
    clean, cosine = depth_of(mesh, head_on(0.5))
    cfg = noise(grazing_start_deg=75.0, grazing_end_deg=90.0)
    noisy = render.apply_noise(clean, cosine, 525.0, cfg, np.random.default_rng(3))
    valid = clean > 0
    angle = np.degrees(np.arccos(np.clip(cosine, 0, 1)))
    dropped = valid & (noisy == 0)
    assert not np.any(dropped & (angle < 75))
    ramp = valid & (angle >= 75)
    assert abs(dropped[ramp].mean() - np.mean((angle[ramp] - 75) / 15)) < 0.05
    # The outermost ring of the disc (a background 4-neighbour) is mostly gone.
    rim = render.depth_edges(clean, 0.02)
    assert rim.sum() > 100 and dropped[rim].mean() > 0.6


def test_edge_dropout_hits_borders_only():
    mesh = trimesh.creation.icosphere(subdivisions=4, radius=0.1)
    clean, cosine = depth_of(mesh, head_on(0.5))
    noisy = render.apply_noise(clean, cosine, 525.0, noise(edge_dropout=1.0),
                              np.random.default_rng(0))
    rim = render.depth_edges(clean, 0.02)
    assert np.all(noisy[rim] == 0)
    np.testing.assert_array_equal(noisy[~rim], clean[~rim])


def small_config(seed=0, **noise_settings):
    return load_config({"seed": seed, "views": {"count": 3, "radius": 0.5}, "camera": SMALL,
                        "noise": noise_settings})


def test_same_seed_same_output_different_seed_differs():
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.08)
    cfg = small_config()
    first = render.render_views(mesh, cfg, np.random.default_rng(0))
    again = render.render_views(mesh, cfg, np.random.default_rng(0))
    for key in first:
        np.testing.assert_array_equal(first[key], again[key])
    other_seed = render.render_views(mesh, cfg, np.random.default_rng(1))
    assert not np.array_equal(first["depth"], other_seed["depth"])


def test_render_views_noise_free_box_normals_face_cameras():
    mesh = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    cfg = load_config({"views": {"count": 4, "radius": 0.5}, "noise": NOISE_FREE})
    out = render.render_views(mesh, cfg, np.random.default_rng(0))
    offsets, half = out["view_offsets"], mesh.extents / 2
    for v, pose in enumerate(out["camera_poses"]):
        p = out["points"][offsets[v] : offsets[v + 1]].astype(float)
        n = out["normals"][offsets[v] : offsets[v + 1]].astype(float)
        assert np.all(np.sum(n * (pose[:3, 3] - p), axis=1) > 0)
        # Farther than the 1 cm search radius from the box's edges, the estimated normal is the
        # face normal.
        margin = half - np.abs(p) < 0.0101  # on which faces each point lies (usually one)
        interior = margin.sum(1) == 1
        face = np.sign(p) * margin
        np.testing.assert_allclose(n[interior], face[interior], atol=1e-3)


def test_cli_writes_views_contract(tmp_path):
    mesh_path = tmp_path / "meshes" / "can" / "mesh.obj"
    mesh_path.parent.mkdir(parents=True)
    trimesh.creation.cylinder(radius=0.03, height=0.1, sections=32).export(mesh_path)
    out = tmp_path / "views" / "can.npz"
    cfg = small_config(seed=7)
    assert main(["render", "--config", json.dumps(cfg), "--mesh", str(mesh_path.parent),
                 "--seed", "7", "--out", str(out)]) == 0

    data = dict(np.load(out))
    v, h, w = 3, SMALL["height"], SMALL["width"]
    assert set(data) == {"camera_poses", "intrinsics", "depth", "points", "normals",
                         "view_offsets", "pixels"}
    assert data["camera_poses"].shape == (v, 4, 4)
    assert data["intrinsics"].shape == (3, 3)
    assert data["depth"].shape == (v, h, w) and data["depth"].dtype == np.float32
    p = len(data["points"])
    assert p > 0
    assert data["points"].shape == (p, 3) and data["points"].dtype == np.float32
    assert data["normals"].shape == (p, 3) and data["normals"].dtype == np.float32
    assert data["view_offsets"].dtype == np.int64 and data["view_offsets"].shape == (v + 1,)
    assert data["pixels"].shape == (p, 2) and data["pixels"].dtype == np.int32
    np.testing.assert_allclose(np.linalg.norm(data["normals"], axis=1), 1.0, atol=1e-5)

    # The noise stream follows from the object's seed.
    expected = render.render_views(str(mesh_path), cfg, np.random.default_rng(7))
    np.testing.assert_array_equal(data["depth"], expected["depth"])

    # Each point projects back to its pixel, at that pixel's depth.
    k = data["intrinsics"]
    for i, pose in enumerate(data["camera_poses"]):
        rows = slice(*data["view_offsets"][i : i + 2])
        pix, pts = data["pixels"][rows], data["points"][rows].astype(float)
        np.testing.assert_array_equal(pix, np.argwhere(data["depth"][i] > 0))
        cam = (pts - pose[:3, 3]) @ pose[:3, :3]
        uv = cam @ k.T
        np.testing.assert_allclose(uv[:, :2] / uv[:, 2:], pix[:, ::-1], atol=1e-3)
        np.testing.assert_allclose(cam[:, 2], data["depth"][i][pix[:, 0], pix[:, 1]], atol=1e-6)


def test_rejected_object_gets_empty_views(tmp_path):
    (tmp_path / "mesh.obj").write_text("")
    (tmp_path / "meta.json").write_text(json.dumps({"status": "rejected", "reason": "empty"}))
    out = tmp_path / "render.npz"
    main(["render", "--config", json.dumps(small_config()), "--mesh", str(tmp_path), "--seed",
          "0", "--out", str(out)])
    data = np.load(out)
    assert data["depth"].shape == (0, SMALL["height"], SMALL["width"])
    assert len(data["points"]) == 0 and list(data["view_offsets"]) == [0]


def test_render_imports_only_what_it_uses():
    # A render job's start-up (docs/benchmarks.md): no trimesh, scipy, pandas or open3d's
    # visualization (plotly, dash); a full `import open3d` afterwards still works.
    code = ("import sys; from topgrasp import render; "
            "heavy = {'trimesh', 'scipy', 'pandas', 'dash', 'plotly', 'open3d.visualization'}; "
            "print(sorted(heavy & set(sys.modules))); import open3d; "
            "assert open3d.geometry.PointCloud is render.o3d.geometry.PointCloud; "
            "assert open3d.t.geometry.RaycastingScene is render.o3d.t.geometry.RaycastingScene")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
