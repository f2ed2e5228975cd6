"""Render stage: noisy depth images of a mesh from viewpoints spread on a sphere, their
back-projected point clouds and per-view estimated normals (docs/data.md, Views).

Depth comes from open3d ray casting with a pinhole camera, then passes through a structured-light
sensor model (docs/views.md): axial Gaussian noise, disparity quantization, and dropout at
grazing angles and depth edges, in that order."""

import copy
import zlib
from pathlib import Path

import numpy as np
import open3d as o3d
import trimesh

from topgrasp.geometry import fibonacci_sphere, look_at
from topgrasp.io import write_npz

# Stage settings; the pipeline's config schema mirrors these keys. Any key may be left out.
DEFAULTS = {
    "seed": 0,
    "views": {"count": 16, "radius": 0.6},
    # A 640x480 structured-light sensor (Kinect v1 / PrimeSense class).
    "camera": {"width": 640, "height": 480, "fx": 525.0, "fy": 525.0, "cx": 319.5, "cy": 239.5},
    "noise": {
        "enabled": True,
        # Axial std sigma(z) = sigma_base + sigma_quad * (z - sigma_z0)^2 (Nguyen et al. 2012).
        "sigma_base": 0.0012,
        "sigma_quad": 0.0019,
        "sigma_z0": 0.4,
        # Disparity d = fx * baseline / z, rounded to multiples of disparity_step pixels (0: off).
        "baseline": 0.075,
        "disparity_step": 0.125,
        # Drop probability ramps linearly from 0 at grazing_start_deg to 1 at grazing_end_deg
        # (angle between the surface normal and the ray back to the camera).
        "grazing_start_deg": 75.0,
        "grazing_end_deg": 90.0,
        # Pixels with a 4-neighbour depth jump above edge_threshold (m), object/background
        # borders included, are dropped with probability edge_dropout.
        "edge_threshold": 0.02,
        "edge_dropout": 0.5,
    },
    # Per-view normal estimation: hybrid KD-tree search (radius in m, at most max_nn neighbours).
    "normals": {"radius": 0.01, "max_nn": 30},
}


def merge_config(config: dict | None) -> dict:
    """DEFAULTS overridden by `config`; unknown keys raise so that typos do not pass silently."""
    merged = copy.deepcopy(DEFAULTS)
    for key, value in (config or {}).items():
        if key not in merged:
            raise KeyError(f"unknown render setting {key!r}")
        if isinstance(merged[key], dict):
            unknown = set(value) - set(merged[key])
            if unknown:
                raise KeyError(f"unknown render settings in {key!r}: {sorted(unknown)}")
            merged[key].update(value)
        else:
            merged[key] = value
    return merged


def object_rng(seed: int, name: str) -> np.random.Generator:
    """The stage's random stream for one object: the config seed and crc32 of its name.

    crc32, not hash(): Python salts str hashes per process."""
    return np.random.default_rng([int(seed), zlib.crc32(name.encode())])


def intrinsics(camera: dict) -> np.ndarray:
    """Pinhole matrix K (3,3) from a camera settings dict."""
    return np.array(
        [[camera["fx"], 0.0, camera["cx"]], [0.0, camera["fy"], camera["cy"]], [0.0, 0.0, 1.0]]
    )


def load_mesh(mesh) -> trimesh.Trimesh:
    """A trimesh from a path or a trimesh (multi-part files are concatenated)."""
    if isinstance(mesh, trimesh.Trimesh):
        return mesh
    return trimesh.load(mesh, force="mesh", process=False)


def make_scene(mesh: trimesh.Trimesh) -> o3d.t.geometry.RaycastingScene:
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.ascontiguousarray(mesh.vertices, dtype=np.float32)),
        o3d.core.Tensor(np.ascontiguousarray(mesh.faces, dtype=np.uint32)),
    )
    return scene


def pixel_window(bounds, pose, K, width, height):
    """Row and column ranges (r0, r1, c0, c1), inclusive, of the pixels whose rays can hit the
    box `bounds` (2,3: min, max corner, object frame); None when the camera is inside the box or
    behind its plane (then every pixel may hit), an empty range when the box is out of view."""
    corners = np.array(np.meshgrid(*np.asarray(bounds, dtype=float).T)).reshape(3, -1).T
    cam = (corners - pose[:3, 3]) @ pose[:3, :3]  # R^T (p - t) for each corner
    if np.any(cam[:, 2] <= 1e-6):
        return None
    uv = cam @ K.T
    u, v = uv[:, 0] / uv[:, 2], uv[:, 1] / uv[:, 2]
    # A pixel's ray hits the box only if its centre lies inside the convex hull of the projected
    # corners; one pixel of margin absorbs rounding.
    c0, c1 = int(np.floor(u.min())) - 1, int(np.ceil(u.max())) + 1
    r0, r1 = int(np.floor(v.min())) - 1, int(np.ceil(v.max())) + 1
    return max(r0, 0), min(r1, height - 1), max(c0, 0), min(c1, width - 1)


def render_depth(scene, pose, K, width, height, bounds=None, nthreads=0):
    """Noise-free depth along the optical axis (H,W float32, 0 = miss) and the cosine of the
    incidence angle between the hit triangle's normal and the ray (H,W float32, 0 = miss).

    With `bounds` (2,3 box in the object frame, e.g. mesh.bounds) only the pixels inside the
    box's projection are cast; the rest of the image stays 0. pose: camera-to-object (4,4).
    nthreads: ray-casting threads, 0 = all cores."""
    depth = np.zeros((height, width), np.float32)
    cosine = np.zeros((height, width), np.float32)
    window = None if bounds is None else pixel_window(bounds, pose, K, width, height)
    r0, r1, c0, c1 = window or (0, height - 1, 0, width - 1)
    if r0 > r1 or c0 > c1:
        return depth, cosine
    # direction = R K^-1 [u, v, 1]; K is upper triangular, so K^-1 [u, v, 1] has z = 1 and t_hit
    # is the depth along the optical axis. Row and column terms broadcast and are combined
    # elementwise (no matmul), so a pixel's ray is bit-identical whatever the window.
    ki, rot = np.linalg.inv(K), pose[:3, :3]
    u = np.arange(c0, c1 + 1, dtype=float)[None, :]
    v = np.arange(r0, r1 + 1, dtype=float)[:, None]
    x, y = ki[0, 0] * u + ki[0, 1] * v + ki[0, 2], ki[1, 1] * v + ki[1, 2]
    rays = np.empty((r1 - r0 + 1, c1 - c0 + 1, 6), np.float32)
    rays[..., :3] = pose[:3, 3]
    for i in range(3):
        rays[..., 3 + i] = rot[i, 0] * x + rot[i, 1] * y + rot[i, 2]
    hits = scene.cast_rays(o3d.core.Tensor.from_numpy(rays), nthreads=nthreads)
    t, normal, ray = hits["t_hit"].numpy(), hits["primitive_normals"].numpy(), rays[..., 3:]
    # |cos|: the triangle winding of arbitrary meshes is not trusted to point outward. Misses
    # have zero normals, hence cosine 0.
    dot = np.abs(np.einsum("...i,...i", normal, ray))
    cosine[r0 : r1 + 1, c0 : c1 + 1] = dot / np.sqrt(np.einsum("...i,...i", ray, ray))
    depth[r0 : r1 + 1, c0 : c1 + 1] = np.where(np.isfinite(t), t, 0.0)
    return depth, cosine


def axial_sigma(z, noise: dict):
    """Axial depth noise std (m) at depth z (m), Nguyen et al. 2012."""
    return noise["sigma_base"] + noise["sigma_quad"] * (z - noise["sigma_z0"]) ** 2


def quantize(z, fx: float, noise: dict):
    """Depth after rounding the disparity fx*b/z to multiples of disparity_step pixels;
    0 where the disparity rounds to 0 (beyond the sensor's range)."""
    step = noise["disparity_step"]
    if step <= 0:
        return z
    fb = fx * noise["baseline"]
    d = np.round(fb / z / step) * step
    return np.where(d > 0, fb / np.where(d > 0, d, 1.0), 0.0)


def depth_edges(depth, threshold: float):
    """Valid pixels with a 4-neighbour whose depth differs by more than threshold; misses count
    as depth 0, so object/background borders are edges."""
    edge = np.zeros(depth.shape, bool)
    rows = np.abs(np.diff(depth, axis=0)) > threshold
    cols = np.abs(np.diff(depth, axis=1)) > threshold
    edge[:-1] |= rows
    edge[1:] |= rows
    edge[:, :-1] |= cols
    edge[:, 1:] |= cols
    return edge & (depth > 0)


def apply_noise(depth, cosine, fx: float, noise: dict, rng: np.random.Generator):
    """Noisy depth image (float32) from a noise-free one: axial noise, then disparity
    quantization, then dropout (grazing angle and depth edges, both from the noise-free
    geometry). Draws, in this order: one normal per valid pixel, then two uniforms per valid
    pixel, valid pixels in row-major order."""
    if not noise["enabled"]:
        return depth.copy()
    valid = depth > 0
    z_true = depth[valid].astype(np.float64)
    z = z_true + rng.standard_normal(z_true.size) * axial_sigma(z_true, noise)
    z = quantize(np.maximum(z, 1e-6), fx, noise)

    u = rng.random((2, z.size))
    angle = np.degrees(np.arccos(np.clip(cosine[valid], 0.0, 1.0)))
    start, end = noise["grazing_start_deg"], noise["grazing_end_deg"]
    p_grazing = np.clip((angle - start) / max(end - start, 1e-9), 0.0, 1.0)
    p_edge = noise["edge_dropout"] * depth_edges(depth, noise["edge_threshold"])[valid]
    z[(u[0] < p_grazing) | (u[1] < p_edge)] = 0.0

    out = np.zeros_like(depth)
    out[valid] = z
    return out


def back_project(depth, pose, K):
    """Points (P,3, object frame) and (row, col) pixels (P,2) of the valid pixels of a depth
    image, in row-major order."""
    rows, cols = np.nonzero(depth > 0)
    z = depth[rows, cols].astype(np.float64)
    pix = np.stack([cols, rows, np.ones_like(rows)], axis=1).astype(np.float64)
    cam = (pix @ np.linalg.inv(K).T) * z[:, None]
    return cam @ pose[:3, :3].T + pose[:3, 3], np.stack([rows, cols], axis=1)


def estimate_normals(points, eye, radius: float, max_nn: int):
    """Normals (P,3) estimated from one view's cloud by local PCA, oriented toward `eye`."""
    if len(points) == 0:
        return np.zeros((0, 3))
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=max_nn))
    cloud.orient_normals_towards_camera_location(np.asarray(eye, dtype=float))
    return np.asarray(cloud.normals)


def render_views(mesh, config: dict | None = None, rng: np.random.Generator | None = None):
    """The Views arrays of docs/data.md for a mesh (path or trimesh, object frame).

    rng: the noise stream, normally object_rng(seed, object name); None uses
    object_rng(config seed, "")."""
    cfg = merge_config(config)
    rng = object_rng(cfg["seed"], "") if rng is None else rng
    mesh = load_mesh(mesh)
    scene = make_scene(mesh)
    cam, noise, nrm = cfg["camera"], cfg["noise"], cfg["normals"]
    K = intrinsics(cam)
    poses = look_at(fibonacci_sphere(cfg["views"]["count"], cfg["views"]["radius"]), np.zeros(3))

    depths, points, normals, pixels, offsets = [], [], [], [], [0]
    for pose in poses:
        clean, cosine = render_depth(scene, pose, K, cam["width"], cam["height"], mesh.bounds)
        depth = apply_noise(clean, cosine, cam["fx"], noise, rng)
        pts, pix = back_project(depth, pose, K)
        depths.append(depth)
        points.append(pts)
        normals.append(estimate_normals(pts, pose[:3, 3], nrm["radius"], nrm["max_nn"]))
        pixels.append(pix)
        offsets.append(offsets[-1] + len(pts))

    return {
        "camera_poses": poses,
        "intrinsics": K,
        "depth": np.stack(depths).astype(np.float32),
        "points": np.concatenate(points).astype(np.float32).reshape(-1, 3),
        "normals": np.concatenate(normals).astype(np.float32).reshape(-1, 3),
        "view_offsets": np.array(offsets, dtype=np.int64),
        "pixels": np.concatenate(pixels).astype(np.int32).reshape(-1, 2),
    }


def add_arguments(parser) -> None:
    parser.add_argument("--mesh", required=True, help="mesh in the object frame (mesh.obj)")
    parser.add_argument("--out", required=True, help="output .npz (results/views/{object}.npz)")
    parser.add_argument("--object", help="object name for the noise seed (default: --out stem)")


def run(args) -> None:
    cfg = merge_config(args.config)
    name = args.object or Path(args.out).stem
    write_npz(args.out, **render_views(args.mesh, cfg, object_rng(cfg["seed"], name)))
