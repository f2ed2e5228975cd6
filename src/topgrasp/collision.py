"""The object's collision shape in simulation: its V-HACD convex pieces, bounded in number.

Preprocessing writes collision.obj, one `o` group per convex piece (preprocess.py). An object
of many small pieces touches the fingers with many contacts, and the solver's work per step
grows with them; so simulation loads a copy whose pieces are merged down to
`simulation.max_collision_pieces` (docs/simulation.md)."""

import xml.etree.ElementTree as ElementTree
from pathlib import Path

import numpy as np


def read_pieces(obj_path) -> list[np.ndarray]:
    """The vertices (N,3) of each piece (`o` group) of a V-HACD collision OBJ."""
    pieces = []
    for line in Path(obj_path).read_text().splitlines():
        if line.startswith("o ") or (line.startswith("v ") and not pieces):
            pieces.append([])
        if line.startswith("v "):
            pieces[-1].append(line.split()[1:4])
    return [np.array(piece, dtype=float) for piece in pieces if piece]


def merge_pieces(pieces: list[np.ndarray], limit: int) -> list[np.ndarray]:
    """At most `limit` convex pieces covering `pieces`: while there are more, the two whose
    joint convex hull adds the least volume to theirs are replaced by that hull (its
    vertices). Pieces only grow, so the shape covers the original one."""
    from scipy.spatial import ConvexHull  # only for an object over the limit

    def hull(points):
        h = ConvexHull(points, qhull_options="QJ")  # joggled: flat pieces have a hull too
        return points[np.unique(h.vertices)], h.volume

    pieces = [hull(piece) for piece in pieces]
    added = {}  # (i, j) -> volume the merge of pieces i and j adds, for live pieces
    live = list(range(len(pieces)))

    def merged(i, j):
        return hull(np.concatenate([pieces[i][0], pieces[j][0]]))

    for a, i in enumerate(live):
        for j in live[a + 1:]:
            added[i, j] = merged(i, j)[1] - pieces[i][1] - pieces[j][1]
    while len(live) > limit:
        i, j = min(added, key=added.get)
        pieces.append(merged(i, j))
        live = [k for k in live if k not in (i, j)]
        added = {pair: v for pair, v in added.items() if i not in pair and j not in pair}
        new = len(pieces) - 1
        for k in live:
            added[k, new] = merged(k, new)[1] - pieces[k][1] - pieces[new][1]
        live.append(new)
    return [pieces[k][0] for k in live]


def write_pieces(path, pieces: list[np.ndarray]) -> None:
    """A collision OBJ of convex pieces, one `o` group each (faces: each piece's hull)."""
    from scipy.spatial import ConvexHull

    lines, first = [], 1
    for k, piece in enumerate(pieces):
        lines.append(f"o convex_{k}")
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in piece]
        lines += ["f {} {} {}".format(*(face + first))
                  for face in ConvexHull(piece, qhull_options="QJ").simplices]
        first += len(piece)
    Path(path).write_text("\n".join(lines) + "\n")


def bounded_collision(object_urdf, limit: int, folder) -> str:
    """`object_urdf`, or when its collision mesh has more than `limit` convex pieces, a copy
    in `folder` whose collision mesh is merged down to `limit` (merge_pieces). limit 0: no
    bound. Mass, inertia, friction and the visual mesh are the URDF's own."""
    urdf = Path(object_urdf).resolve()
    tree = ElementTree.parse(urdf)
    meshes = tree.findall(".//collision/geometry/mesh")
    if limit <= 0 or len(meshes) != 1:
        return str(urdf)
    source = urdf.parent / meshes[0].get("filename")
    pieces = read_pieces(source)
    if len(pieces) <= limit:
        return str(urdf)
    merged = Path(folder) / f"{source.stem}_{limit}.obj"
    write_pieces(merged, merge_pieces(pieces, limit))
    meshes[0].set("filename", str(merged))
    for mesh in tree.findall(".//visual/geometry/mesh"):
        mesh.set("filename", str(urdf.parent / mesh.get("filename")))
    bounded = Path(folder) / urdf.name
    tree.write(bounded)
    return str(bounded)
