"""The antipodal score (topgrasp.antipodal) on scenes whose answer is known: boxes whose
faces are sampled as a camera would see them, with their outward normals."""

import numpy as np
import pytest

from topgrasp.antipodal import NO_OBJECT, antipodal_scores
from topgrasp.config import load_config
from topgrasp.render import intrinsics

SETTINGS = {"finger_half_width": 0.01, "finger_thickness": 0.01, "min_points": 5,
            "contact_band": 0.003, "occlusion_weight": 1.0, "occlusion_samples": 4}
HAND = load_config()["gripper"]  # opening 0.085, fingers 0.05
FRICTION = 0.8
FROM_ABOVE = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, -1.0]])  # x closing, z = -world z


def box_faces(extents, faces=("top", "+x", "-x"), step=0.004):
    """Points and outward normals on the named faces of a box centred at the origin."""
    half = np.asarray(extents) / 2
    points, normals = [], []
    for face in faces:
        axis = {"top": 2, "+x": 0, "-x": 0}[face]
        sign = -1.0 if face == "-x" else 1.0
        others = [a for a in range(3) if a != axis]
        grid = np.meshgrid(*(np.arange(-half[a], half[a] + 1e-9, step) for a in others),
                           indexing="ij")
        face_points = np.zeros((grid[0].size, 3))
        face_points[:, others[0]], face_points[:, others[1]] = grid[0].ravel(), grid[1].ravel()
        face_points[:, axis] = sign * half[axis]
        normal = np.zeros(3)
        normal[axis] = sign
        points.append(face_points)
        normals.append(np.tile(normal, (len(face_points), 1)))
    return np.concatenate(points), np.concatenate(normals)


def score(points, normals, positions, camera=None):
    positions = np.atleast_2d(positions)
    return antipodal_scores(points, normals, positions, np.tile(FROM_ABOVE, (len(positions), 1, 1)),
                            HAND, FRICTION, SETTINGS, camera)


def test_the_grasp_across_a_box_scores_above_jaws_closing_on_a_faces_edge():
    narrow = box_faces((0.04, 0.06, 0.06))
    wide = box_faces((0.12, 0.06, 0.06))
    across = score(*narrow, [0.0, 0.0, 0.03])[0]
    on_edge = score(*wide, [0.06, 0.0, 0.03])[0]
    assert across == pytest.approx(np.arctan(FRICTION))  # both normals on the closing axis
    # The -x jaw sweeps through the top face (a collision) and the outermost point it could
    # close on is the +x face's, whose normal points away from it.
    assert on_edge == pytest.approx(np.arctan(FRICTION) - np.pi - np.pi)


def test_an_unseen_far_side_fails_the_friction_cone():
    seen = score(*box_faces((0.04, 0.06, 0.06)), [0.0, 0.0, 0.03])[0]
    half_seen = score(*box_faces((0.04, 0.06, 0.06), faces=("top", "+x")), [0.0, 0.0, 0.03])[0]
    assert seen > 0 > half_seen


def test_a_hand_with_nothing_between_its_jaws_scores_lowest():
    assert score(*box_faces((0.04, 0.06, 0.06)), [0.3, 0.0, 0.03])[0] == NO_OBJECT


def test_fingers_in_occluded_space_lower_the_score():
    # A camera straight above the 4 cm box: the space beside its side faces, below the table
    # of its top face's silhouette, is seen free; a deeper hand puts its fingers' tips where
    # the camera sees nothing but the box's top (occluded) only if they reach under it.
    camera = load_config()["camera"]
    k = intrinsics(camera)
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = FROM_ABOVE, [0.0, 0.0, 0.5]  # looking down -z
    depth = np.zeros((camera["height"], camera["width"]))
    depth[:] = 0.5 - 0.03  # a table-wide surface at the box's top: everything below is hidden
    points, normals = box_faces((0.04, 0.06, 0.06))
    free = score(points, normals, [0.0, 0.0, 0.03])[0]
    hidden = score(points, normals, [0.0, 0.0, 0.03], camera=(pose, k, depth))[0]
    assert hidden == pytest.approx(free - 1.0)  # every finger sample lies behind that surface


def test_the_method_scores_a_rendered_cloud_through_the_registry(config):
    """The method as the pipeline and `topgrasp predict` call it: the registry's kind on a
    box's hypotheses in one cloud (CloudHypotheses.from_view), its model from `fit`."""
    from helpers import grasp_table

    from topgrasp import methods
    from topgrasp.clouds import CLOUD_SETTINGS, CloudHypotheses
    from topgrasp.predict import depth_image

    points, normals = box_faces((0.04, 0.12, 0.06))
    pose = np.eye(4)
    pose[:3, :3], pose[:3, 3] = FROM_ABOVE, [0.0, 0.0, 0.5]
    k = intrinsics(config["camera"])
    view = {"points": points, "normals": normals, "camera_poses": pose[None], "intrinsics": k,
            "depth": depth_image(points, pose, k, config["camera"]["height"],
                                 config["camera"]["width"])[None],
            "view_offsets": np.array([0, len(points)])}
    # Closing along x (4 cm: fits) and along y (12 cm: the fingers hit the top face).
    grasps = grasp_table(np.tile([0.0, 0.0, 0.03], (2, 1)), np.tile([0.0, 0.0, 1.0], (2, 1)),
                         np.array([0.0, np.pi / 2]), 0.0)
    method = methods.get("antipodal")
    assert method.reads_cloud
    model, _ = method.fit(None, config["training"], 0)
    assert method.kind.load(method.kind.save(model), {}) == model
    hypotheses = CloudHypotheses.from_view(grasps, view,
                                           {key: config[key] for key in CLOUD_SETTINGS})
    across, along = method.kind.score(model, hypotheses, "cpu")
    assert across > 0 > along + np.pi
