"""Render stage (`topgrasp render`, writes results/views/): noisy depth images of a mesh from
viewpoints spread on a sphere, their back-projected point clouds and per-view estimated
normals (docs/data.md, Views).

Depth comes from open3d ray casting with a pinhole camera, then passes through a structured-light
sensor model (docs/render.md): axial Gaussian noise, disparity quantization, and dropout at
grazing angles and depth edges, in that order.

Imports are kept to what a render job uses (docs/benchmarks.md, Start-up): open3d's compute
core (topgrasp.open3d_core), the mesh read as OBJ text, no trimesh, scipy or pandas."""

from typing import NamedTuple

import numpy as np

from topgrasp.geometry import fibonacci_sphere, look_at
from topgrasp.io import read_obj, write_npz
from topgrasp.open3d_core import open3d_core
from topgrasp.stage import MESH_FOLDER, Output, Stage
from topgrasp.tracking import Logged

o3d = open3d_core()


def intrinsics(camera: dict) -> np.ndarray:
    """Pinhole matrix K (3,3) from a camera settings dict."""
    return np.array(
        [[camera["fx"], 0.0, camera["cx"]], [0.0, camera["fy"], camera["cy"]], [0.0, 0.0, 1.0]]
    )


class Mesh(NamedTuple):
    vertices: np.ndarray  # (V,3)
    faces: np.ndarray  # (F,3) vertex indices


def load_mesh(mesh) -> Mesh:
    """Vertices and triangles of a mesh given as a path or as a mesh object (a trimesh).
    An OBJ file of triangles (mesh.obj) is read directly; other files by trimesh
    (multi-part files are concatenated)."""
    if hasattr(mesh, "faces"):
        return Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces))
    if str(mesh).lower().endswith(".obj"):
        try:
            return Mesh(*read_obj(mesh))
        except ValueError:
            pass  # polygons: trimesh triangulates them
    import trimesh

    loaded = trimesh.load(mesh, force="mesh", process=False)
    return Mesh(np.asarray(loaded.vertices), np.asarray(loaded.faces))


def make_scene(mesh: Mesh) -> "o3d.t.geometry.RaycastingScene":
    scene = o3d.t.geometry.RaycastingScene()
    scene.add_triangles(
        o3d.core.Tensor(np.ascontiguousarray(mesh.vertices, dtype=np.float32)),
        o3d.core.Tensor(np.ascontiguousarray(mesh.faces, dtype=np.uint32)),
    )
    return scene


# The 8 corners of a box, as (min, max) row indices per axis.
_CORNERS = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def box_corners(bounds) -> np.ndarray:
    """The 8 corners (8,3) of the box `bounds` (2,3: min, max corner)."""
    return np.asarray(bounds, dtype=float)[_CORNERS, [0, 1, 2]]


def pixel_windows(points, poses, K, width, height) -> np.ndarray:
    """For each camera pose (V,4,4), the row and column ranges (V,4: r0, r1, c0, c1, inclusive)
    of the pixels whose rays can hit the convex hull of `points` (M,3, object frame: e.g. the
    mesh's hull vertices, or the corners of its bounding box). The full image where a point is
    not in front of the camera (then any pixel may hit); an empty range (r0 > r1 or c0 > c1)
    where the hull is out of view. K has no skew, as intrinsics() builds it."""
    rot, eye = poses[:, :3, :3], poses[:, :3, 3]
    # Camera-frame x, y, z rows (V,3,M) of R^T (p - eye): the min and max run along rows.
    cam = rot.transpose(0, 2, 1) @ np.asarray(points, dtype=float).T
    cam -= (rot.transpose(0, 2, 1) @ eye[:, :, None])
    with np.errstate(divide="ignore", invalid="ignore"):  # z <= 0: the full image, below
        u = cam[:, 0] / cam[:, 2] * K[0, 0] + K[0, 2]
        v = cam[:, 1] / cam[:, 2] * K[1, 1] + K[1, 2]
    # A pixel's ray hits the hull only if its centre lies inside the convex hull of the
    # projected points; one pixel of margin absorbs rounding.
    windows = np.stack([np.maximum(np.floor(v.min(1)) - 1, 0),
                        np.minimum(np.ceil(v.max(1)) + 1, height - 1),
                        np.maximum(np.floor(u.min(1)) - 1, 0),
                        np.minimum(np.ceil(u.max(1)) + 1, width - 1)], axis=1)
    windows[cam[:, 2].min(1) <= 1e-6] = (0, height - 1, 0, width - 1)
    return windows.astype(np.int64)


# Rays cast together at most (about 60 MB with open3d's outputs); one call for many views
# saves a tenth of the casting time against one call per view.
RAYS_PER_CAST = 1 << 20


def render_depths(scene, poses, K, width, height, hull=None, nthreads=0):
    """Yields, for each camera pose (V,4,4, camera-to-object) in turn, the noise-free depth along
    the optical axis (H,W float32, 0 = miss) and the cosine of the incidence angle between the
    hit triangle's normal and the ray (H,W float32, 0 = miss). Both images are reused for the
    next pose: copy what must outlive a step. (Fresh images would cost a third as much as the
    ray casting: each page first written is a page fault.)

    With `hull` (points in the object frame around the mesh: its convex hull's vertices, or its
    bounding box corners) only the pixels of the rectangle around their projection are cast;
    the rest stays 0. Misses cost a fifth of a hit, so a tighter outline than the rectangle
    saves less than it costs to find. nthreads: ray-casting threads, 0 = all cores."""
    poses = np.asarray(poses, dtype=float)
    full = np.tile([0, height - 1, 0, width - 1], (len(poses), 1))
    windows = full if hull is None else pixel_windows(hull, poses, K, width, height)
    shapes = np.maximum(windows[:, [1, 3]] - windows[:, [0, 2]] + 1, 0)
    sizes = np.prod(shapes, axis=1)
    # Each column's x and each row's y of the camera-frame ray [x, y, 1] = K^-1 [u, v, 1].
    xs = ((np.arange(width) - K[0, 2]) / K[0, 0]).astype(np.float32)
    ys = ((np.arange(height) - K[1, 2]) / K[1, 1]).astype(np.float32)
    depth = np.zeros((height, width), np.float32)
    cosine = np.zeros((height, width), np.float32)

    def window_of(i):
        """View i's window as image slices and its columns' x (1,w) and rows' y (h,1)."""
        r0, r1, c0, c1 = windows[i]
        return np.s_[r0 : r1 + 1, c0 : c1 + 1], xs[None, c0 : c1 + 1], ys[r0 : r1 + 1, None]

    for batch in _batches(sizes, RAYS_PER_CAST):
        ends = np.cumsum(sizes[batch])
        rays = np.empty((ends[-1], 6), np.float32)
        # Each view's block of the rays (and of the hits), as (h,w,...) arrays.
        blocks = [np.s_[end - sizes[i] : end] for i, end in zip(batch, ends, strict=True)]
        view_rays = [rays[b].reshape(*shapes[i], 6) for i, b in zip(batch, blocks, strict=True)]
        for i, own in zip(batch, view_rays, strict=True):
            _, x, y = window_of(i)
            fill_rays(poses[i], x, y, own)
        hits = scene.cast_rays(o3d.core.Tensor.from_numpy(rays), nthreads=nthreads)
        t, normal = hits["t_hit"].numpy(), hits["primitive_normals"].numpy()
        for i, block, own in zip(batch, blocks, view_rays, strict=True):
            window, x, y = window_of(i)
            write_hits(t[block].reshape(shapes[i]), normal[block].reshape(*shapes[i], 3), x, y,
                       own, depth[window], cosine[window])
            yield depth, cosine
            depth[window] = 0
            cosine[window] = 0


def _batches(sizes, limit):
    """Consecutive index groups of `sizes` whose sums stay within `limit` (a larger size alone)."""
    batch, total = [], 0
    for i, size in enumerate(sizes):
        if batch and total + size > limit:
            yield batch
            batch, total = [], 0
        batch.append(i)
        total += size
    if batch:
        yield batch


def fill_rays(pose, x, y, rays) -> None:
    """Writes into `rays` (h,w,6 float32) the rays of camera-frame directions [x, y, 1]
    (x: 1,w; y: h,1) from the camera `pose`: origin, then direction R [x, y, 1], whose hit
    parameter is the depth along the optical axis. float32 and elementwise (no matmul): a
    pixel's ray is bit-identical whatever the window."""
    rot = pose[:3, :3].astype(np.float32)
    # The origins, written as one 12-byte item per ray: 3x faster than rays[..., :3] = eye.
    triplet = np.dtype((np.void, 12))
    rays.view(triplet)[..., 0] = pose[:3, 3].astype(np.float32).view(triplet)[0]
    for i in range(3):
        np.add(rot[i, 0] * x, rot[i, 1] * y + rot[i, 2], out=rays[..., 3 + i])


def write_hits(t, normal, x, y, rays, depth, cosine) -> None:
    """Writes the depth (t where finite) and incidence cosine of one window's hits."""
    # |cos|: the triangle winding of arbitrary meshes is not trusted to point outward. Misses
    # have zero normals, hence cosine 0. |ray| = |[x, y, 1]|.
    dot = np.abs(normal[..., 0] * rays[..., 3] + normal[..., 1] * rays[..., 4]
                 + normal[..., 2] * rays[..., 5])
    np.divide(dot, np.sqrt(x * x + (y * y + 1)), out=cosine)
    np.copyto(depth, t, where=np.isfinite(t))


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


def mesh_normals(scene, points, eye) -> np.ndarray:
    """The normal (P,3) of the triangle of `scene` (make_scene) nearest each point, oriented
    toward `eye` as estimate_normals orients its own: the frames a cloud would give with
    perfect normals (the oracle of benchmarks/bench_frames.py)."""
    query = o3d.core.Tensor(np.ascontiguousarray(points, dtype=np.float32))
    normals = scene.compute_closest_points(query)["primitive_normals"].numpy().astype(float)
    away = np.einsum("ij,ij->i", normals, np.asarray(eye, dtype=float) - points) < 0
    normals[away] *= -1
    return normals


def render_views(mesh, config: dict, rng: np.random.Generator, viewpoints=None):
    """The Views arrays of docs/data.md for a mesh (path or mesh object, object frame).

    config: the validated config (keys views, camera, noise); rng: the noise stream, seeded
    with the object's own seed; viewpoints (V,3): the camera positions, by default the
    training views' Fibonacci sphere."""
    mesh = load_mesh(mesh)
    scene = make_scene(mesh)
    cam, noise, vws = config["camera"], config["noise"], config["views"]
    K = intrinsics(cam)
    if viewpoints is None:
        viewpoints = fibonacci_sphere(vws["count"], vws["radius"])
    poses = look_at(viewpoints, np.zeros(3))
    # The hull's projection bounds the object's pixels tighter than its box's: fewer rays.
    # The vertices' projection has the same rectangle (a projection's extremes over the hull
    # lie at hull vertices), so the hull itself is not computed.
    hull = mesh.vertices
    images = render_depths(scene, poses, K, cam["width"], cam["height"], hull)

    depths, points, normals, pixels, offsets = [], [], [], [], [0]
    for pose, (clean, cosine) in zip(poses, images, strict=True):
        depth = apply_noise(clean, cosine, cam["fx"], noise, rng)
        pts, pix = back_project(depth, pose, K)
        depths.append(depth)
        points.append(pts)
        eye = pose[:3, 3]
        normals.append(estimate_normals(pts, eye, vws["normal_radius"], vws["normal_max_nn"]))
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


def empty_views(camera: dict) -> dict:
    """The Views arrays with no view: what a rejected object gets."""
    return {
        "camera_poses": np.zeros((0, 4, 4)), "intrinsics": intrinsics(camera),
        "depth": np.zeros((0, camera["height"], camera["width"]), np.float32),
        "points": np.zeros((0, 3), np.float32), "normals": np.zeros((0, 3), np.float32),
        "view_offsets": np.zeros(1, np.int64), "pixels": np.zeros((0, 2), np.int32),
    }


STAGE = Stage({"mesh": MESH_FOLDER, "out": Output("views .npz, results/views/{object}.npz")})


def add_arguments(parser) -> None:
    parser.add_argument("--seed", type=int, required=True, help="the object's own seed")


def run(args) -> Logged:
    return _write(args, render_views(f"{args.mesh}/mesh.obj", args.config,
                                     np.random.default_rng(args.seed)))


def write_empty(args) -> Logged:
    return _write(args, empty_views(args.config["camera"]))


def _write(args, arrays: dict) -> Logged:
    write_npz(args.out, **arrays)
    views, points = len(arrays["camera_poses"]), len(arrays["points"])
    print(f"{views} views, {points} points")
    return Logged(metrics={"views": views, "points": points})
