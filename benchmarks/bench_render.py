"""Depth rendering speed: pybullet's TinyRenderer against open3d ray casting (topgrasp.render).

Scene: pybullet_data's duck, centred on its centroid and scaled to 10 cm, seen from 16 views
on a 0.6 m sphere by a 640x480 camera (fx = fy = 525). Prints ms per view for each renderer,
the speed-ups, and how well the noise-free depth images agree; then the pipeline's cast against
TinyRenderer for other pybullet_data meshes in the same setting.

    python benchmarks/bench_render.py [--views 16] [--repeats 7]
"""

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pybullet as p
import pybullet_data
import trimesh

from topgrasp import render
from topgrasp.config import load_config
from topgrasp.geometry import fibonacci_sphere, look_at

W, H = 640, 480
CONFIG = load_config()
K = render.intrinsics(CONFIG["camera"])
NEAR, FAR = 0.01, 10.0


OTHERS = ("bunny", "soccerball", "teddy2_VHACD_CHs", "sphere_smooth", "cube")


def pybullet_mesh(name: str = "duck") -> trimesh.Trimesh:
    """pybullet_data's `name`.obj, centred on its centroid and scaled to 10 cm."""
    mesh = trimesh.load(Path(pybullet_data.getDataPath()) / f"{name}.obj", force="mesh")
    mesh.apply_translation(-mesh.centroid)
    mesh.apply_scale(0.10 / mesh.extents.max())
    return mesh


def show_in_pybullet(mesh) -> None:
    """Makes `mesh` the only body of pybullet's scene."""
    p.resetSimulation()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "mesh.obj"
        mesh.export(path, include_texture=False)
        visual = p.createVisualShape(p.GEOM_MESH, fileName=str(path))
        p.createMultiBody(baseMass=0, baseVisualShapeIndex=visual)


def projection_matrix(k, width, height, near, far, sample=0.0):
    """OpenGL projection (column-major, 16 floats) for pinhole K, whose pixel (row r, col c) is
    centred at (u, v) = (c, r), for a rasterizer that samples window pixel (i, j) at
    (i + sample, j + sample). TinyRenderer samples at integer window coordinates (sample 0; with
    0.5, the OpenGL convention, its images are off by half a pixel in u and v)."""
    fx, fy, cx, cy = k[0, 0], k[1, 1], k[0, 2], k[1, 2]
    # Window x = u + sample; window y counts up from the bottom row: H - 1 - v + sample.
    proj = np.array([
        [2 * fx / width, 0.0, 1 - 2 * (cx + sample) / width, 0.0],
        [0.0, 2 * fy / height, 2 * (cy + 1 - sample) / height - 1, 0.0],
        [0.0, 0.0, -(far + near) / (far - near), -2 * far * near / (far - near)],
        [0.0, 0.0, -1.0, 0.0],
    ])
    return proj.T.ravel().tolist()


def view_matrix(pose):
    """OpenGL view matrix (column-major) for an OpenCV camera-to-world pose: y and z flip."""
    return (np.diag([1.0, -1.0, -1.0, 1.0]) @ np.linalg.inv(pose)).T.ravel().tolist()


def tiny_depth(pose, proj):
    """Metric depth (H,W, 0 = miss) from TinyRenderer's [0, 1] depth buffer."""
    _, _, _, buffer, _ = p.getCameraImage(
        W, H, view_matrix(pose), proj, renderer=p.ER_TINY_RENDERER,
        flags=p.ER_NO_SEGMENTATION_MASK,
    )
    d = np.reshape(buffer, (H, W))
    z = FAR * NEAR / (FAR - (FAR - NEAR) * d)
    return np.where(d < 1.0 - 1e-6, z, 0.0)


def per_view_ms(renderers: dict, poses, repeats):
    """Mean milliseconds per view of each renderer, best of `repeats`, and each one's images.

    A renderer renders all views in a row, as the render stage does for an object; the
    renderers take turns round by round, so a slow spell of a noisy machine hits them all
    alike and their ratios hold."""
    totals = {name: np.full(repeats, 0.0) for name in renderers}
    for k in range(repeats):
        for name, renderer in renderers.items():
            start = time.perf_counter()
            for _ in renderer(poses):
                pass
            totals[name][k] = time.perf_counter() - start
    # Copies, untimed: the open3d renderer reuses its images from one view to the next.
    images = {name: np.array([image.copy() for image in renderer(poses)])
              for name, renderer in renderers.items()}
    return {name: 1000 * t.min() / len(poses) for name, t in totals.items()}, images


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--views", type=int, default=16)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()

    mesh = pybullet_mesh()
    poses = look_at(fibonacci_sphere(args.views, 0.6), np.zeros(3))
    p.connect(p.DIRECT)
    show_in_pybullet(mesh)
    scene = render.make_scene(mesh)
    proj = projection_matrix(K, W, H, NEAR, FAR)

    hull, box = mesh.convex_hull.vertices, render.box_corners(mesh.bounds)

    def cast(points, nthreads=0):
        return lambda poses: (depth for depth, _ in
                              render.render_depths(scene, poses, K, W, H, points, nthreads))

    tiny = "pybullet TinyRenderer (DIRECT)"
    renderers = {
        tiny: lambda poses: (tiny_depth(pose, proj) for pose in poses),
        "open3d cast, full frame": cast(None),
        "open3d cast, bounding box window": cast(box),
        "open3d cast, hull window (the pipeline's)": cast(hull),
        "open3d cast, hull window, 1 thread": cast(hull, 1),
    }
    ms, images = per_view_ms(renderers, poses, args.repeats)
    noise_free = load_config({"views": {"count": args.views, "radius": 0.6}})
    stage_ms = []
    for _ in range(args.repeats):
        start = time.perf_counter()
        render.render_views(mesh, noise_free, np.random.default_rng(0))
        stage_ms.append(1000 * (time.perf_counter() - start) / args.views)
    ms["render_views (hull cast + noise + normals)"] = min(stage_ms)

    print(f"duck {mesh.extents.round(3)} m, {len(mesh.faces)} triangles, {args.views} views at "
          f"0.6 m, {W}x{H}, best of {args.repeats}, renderers taking turns")
    for name, value in ms.items():
        print(f"  {name:44s} {value:8.2f} ms/view   speed-up vs TinyRenderer "
              f"{ms[tiny] / value:6.1f}x")
    print("  (target: the pipeline's cast >= 10x TinyRenderer)")
    tr_depth, o3d_depth = images[tiny], images["open3d cast, hull window (the pipeline's)"]
    both = (tr_depth > 0) & (o3d_depth > 0)
    either = (tr_depth > 0) | (o3d_depth > 0)
    diff = np.abs(tr_depth - o3d_depth)[both]
    print("agreement, TinyRenderer vs open3d (all views):")
    print(f"  pixels hit by either / both           {either.sum()} / {both.sum()}")
    print(f"  hit/miss agrees, whole images         {np.mean(both == either):.5f}")
    print(f"  hit/miss agrees, pixels hit by either {both.sum() / either.sum():.4f}")
    print(f"  |depth difference| on pixels both hit median {1e6 * np.median(diff):.1f} um, "
          f"95% {1e6 * np.percentile(diff, 95):.1f} um, max {1e6 * diff.max():.1f} um")

    print("other pybullet_data meshes, same setting: TinyRenderer against the pipeline's cast")
    for name in OTHERS:
        other = pybullet_mesh(name)
        show_in_pybullet(other)
        scene = render.make_scene(other)
        ms, images = per_view_ms({
            tiny: lambda poses: (tiny_depth(pose, proj) for pose in poses),
            "cast": lambda poses, s=scene, h=other.convex_hull.vertices: (
                depth for depth, _ in render.render_depths(s, poses, K, W, H, h)),
        }, poses, args.repeats)
        hits = np.count_nonzero(images["cast"]) / len(poses)
        agree = np.mean((images[tiny] > 0) == (images["cast"] > 0))
        print(f"  {name:18s} {len(other.faces):6d} triangles, {hits:6.0f} px hit/view: "
              f"{ms[tiny]:5.2f} vs {ms['cast']:5.2f} ms/view, "
              f"speed-up {ms[tiny] / ms['cast']:5.1f}x, hit/miss agrees {agree:.5f}")


    p.disconnect()


if __name__ == "__main__":
    main()
