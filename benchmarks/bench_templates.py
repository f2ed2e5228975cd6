"""Templates per second per core at 32×32 (target: at least 5,000).

Renders a pybullet_data duck (10 cm) from 16 noisy views, samples 64 contact points × 4 rolls
and times topgrasp.templates.object_templates on one core (BLAS and OpenMP limited to one
thread). Counts every template computed, accepted or rejected, and the accepted ones."""

import argparse
import os
import time

for variable in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[variable] = "1"

import numpy as np  # noqa: E402
import pybullet_data  # noqa: E402
import trimesh  # noqa: E402

from topgrasp import render  # noqa: E402
from topgrasp.config import load_config  # noqa: E402
from topgrasp.grasps import sample_grasps  # noqa: E402
from topgrasp.templates import object_templates  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--points", type=int, default=64)
    args = parser.parse_args()
    config = load_config({"grasps": {"contact_points": args.points}})
    mesh = trimesh.load(pybullet_data.getDataPath() + "/duck.obj", force="mesh")
    mesh.apply_scale(0.1 / mesh.extents.max())
    mesh.apply_translation(-mesh.centroid)
    rendered = render.render_views(mesh, config, np.random.default_rng(0))
    grasps = sample_grasps(mesh.triangles, config["grasps"], np.random.default_rng(0))
    settings = {**config["templates"], "min_surface_points": 0}  # time every candidate
    best = np.inf
    for _ in range(args.repeats):
        start = time.perf_counter()
        templates, _ = object_templates("duck", rendered, grasps, settings)
        best = min(best, time.perf_counter() - start)
    accepted = len(object_templates("duck", rendered, grasps, config["templates"])[0])
    size = config["templates"]["size"]
    print(f"scene: duck 10 cm, {len(rendered['camera_poses'])} views, "
          f"{len(rendered['points'])} points, {len(grasps) // 2} (point, roll) frames")
    print(f"templates computed     {len(templates)} ({size}x{size}, 3 channels), "
          f"{accepted} with >= {config['templates']['min_surface_points']} points")
    print(f"time, best of {args.repeats}      {best:.3f} s on one core")
    print(f"templates per second   {len(templates) / best:,.0f}   (target >= 5,000)")


if __name__ == "__main__":
    main()
