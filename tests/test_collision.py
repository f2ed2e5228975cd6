"""The object's collision shape in simulation: convex pieces merged down to a bound."""

import numpy as np
import pybullet as p
import pytest
import trimesh
from helpers import box_inertia, write_urdf

from topgrasp.collision import bounded_collision, read_pieces, write_pieces


def test_collision_pieces_merged_down_cover_the_shape(tmp_path):
    # Twelve cubes of 1 cm in a row, 1 mm apart, as V-HACD pieces: bounded to 4, each of the 4
    # is the hull of a run of neighbouring cubes, and together they cover every vertex.
    from scipy.spatial import Delaunay

    cube = trimesh.creation.box(extents=(0.01, 0.01, 0.01)).vertices
    pieces = [cube + [0.011 * k, 0.0, 0.0] for k in range(12)]
    write_pieces(tmp_path / "collision.obj", pieces)
    urdf = write_urdf(tmp_path / "object.urdf", '<mesh filename="collision.obj"/>', 0.1,
                      box_inertia(0.1, (0.13, 0.01, 0.01)))
    assert bounded_collision(urdf, 0, tmp_path) == str(urdf)  # 0: no bound
    assert bounded_collision(urdf, 12, tmp_path) == str(urdf)  # within the bound
    folder = tmp_path / "bounded"
    folder.mkdir()
    bounded = bounded_collision(urdf, 4, folder)
    merged = read_pieces(folder / "collision_4.obj")
    assert len(merged) == 4
    # Runs of neighbours: the 4 spans cover the row (13.1 cm) less the 3 gaps between runs.
    spans = [piece[:, 0].max() - piece[:, 0].min() for piece in merged]
    assert sum(spans) == pytest.approx(0.131 - 0.003)
    inside = np.zeros(12 * 8, bool)
    for piece in merged:
        inside |= Delaunay(piece).find_simplex(np.concatenate(pieces), tol=1e-9) >= 0
    assert inside.all()
    client = p.connect(p.DIRECT)
    try:
        low, high = p.getAABB(p.loadURDF(bounded, physicsClientId=client), -1,
                              physicsClientId=client)
        assert high[0] - low[0] == pytest.approx(0.131, abs=0.01)  # with bullet's margin
    finally:
        p.disconnect(client)
