"""Templates from hand-built scenes whose answer is known: a plane head-on, a step, an empty
region. Depth comes from real open3d ray casting, noise-free, so every number is geometry."""

import numpy as np
import pandas as pd
import pytest
import trimesh

from topgrasp import render
from topgrasp.geometry import look_at
from topgrasp.grasps import grasp_table
from topgrasp.templates import extract, object_templates, template_frames


def view_of(mesh, eye, config):
    """The Views arrays (one view, no noise) of `mesh` seen from `eye` looking at the origin."""
    camera = config["camera"]
    K = render.intrinsics(camera)
    pose = look_at(np.asarray([eye], float), np.zeros(3))[0]
    depth, _ = next(render.render_depths(render.make_scene(mesh), pose[None], K, camera["width"],
                                        camera["height"]))
    points, pixels = render.back_project(depth, pose, K)
    return {"camera_poses": pose[None], "intrinsics": K, "depth": depth[None],
            "points": points, "view_offsets": np.array([0, len(points)]), "pixels": pixels}


def one_template(view, contact, normal, config, roll=0.0):
    grasps = grasp_table(np.array([contact], float), np.array([normal], float),
                         {**config["grasps"], "rolls": 1})
    contact, axes = template_frames(grasps[grasps["standoff_id"] == 0])
    template, count = extract(view["points"], view["camera_poses"][0], view["intrinsics"],
                              view["depth"][0], contact, axes, config["templates"])
    return template[0], count[0]


def cell_centres(config):
    settings = config["templates"]
    size, extent = settings["size"], settings["extent"]
    return (np.arange(size) + 0.5) * extent / size - extent / 2


def test_plane_seen_head_on_is_all_surface(config):
    plate = trimesh.creation.box(extents=[0.4, 0.4, 0.02])
    plate.apply_translation([0, 0, -0.01])  # top face at z = 0
    view = view_of(plate, [0, 0, 0.6], config)
    template, count = one_template(view, [0, 0, 0], [0, 0, 1], config)
    surface, occlusion, free = template
    np.testing.assert_allclose(surface, 0.5, atol=1e-4)  # height 0 maps to the middle
    assert occlusion.max() == 0 and free.max() == 0
    assert count > 30 * 32  # dozens of points per 5 mm cell at 0.6 m


def test_step_occludes_the_side_away_from_the_camera(config):
    low = trimesh.creation.box(extents=[0.2, 0.3, 0.02])
    low.apply_translation([-0.1, 0, -0.01])  # top at z = 0 for x < 0
    high = trimesh.creation.box(extents=[0.2, 0.3, 0.06])
    high.apply_translation([0.1, 0, 0.01])  # top at z = 0.04 for x > 0
    step = trimesh.util.concatenate([low, high])
    # Camera up and to the +x side, 45 degrees: the step's edge shadows x in (-0.04, 0).
    view = view_of(step, [0.45, 0, 0.45], config)
    template, count = one_template(view, [-0.06, 0, 0], [0, 0, 1], config)
    surface, occlusion, free = template
    x = cell_centres(config) - 0.06  # world x of each template column (rows are y)
    shadow = (x > -0.035) & (x < -0.005)
    lit_low = x < -0.045
    top = x > 0.005
    # Below the low plane every sample is hidden; above it, those in the edge's shadow too.
    assert (surface[:, shadow] == 0).all() and (occlusion[:, shadow] >= 0.5).all()
    np.testing.assert_allclose(surface[:, lit_low], 0.5, atol=0.02)
    np.testing.assert_allclose(surface[:, top], (0.04 + 0.08) / 0.16, atol=0.02)
    assert occlusion[:, lit_low].max() == 0 and free[:, shadow].max() <= 0.5
    # Next to the edge, samples up to the step's height are in its shadow as well.
    assert (occlusion[:, (x > -0.012) & (x < -0.005)] == 0.75).all()


def test_empty_region_around_a_small_object_is_free(config):
    cube = trimesh.creation.box(extents=[0.02, 0.02, 0.02])
    cube.apply_translation([0, 0, -0.01])
    view = view_of(cube, [0, 0, 0.5], config)
    template, count = one_template(view, [0, 0, 0], [0, 0, 1], config)
    surface, occlusion, free = template
    centres = cell_centres(config)
    far = (np.abs(centres)[:, None] > 0.02) | (np.abs(centres)[None, :] > 0.02)
    top = (np.abs(centres)[:, None] < 0.01) & (np.abs(centres)[None, :] < 0.01)
    assert count >= 30
    assert (surface[far] == 0).all()
    assert free[far].min() > 0.7 and occlusion[far].max() < 0.3
    np.testing.assert_allclose(surface[top], 0.5, atol=0.01)  # the cube's top, height 0


def test_roll_turns_the_template(config):
    low = trimesh.creation.box(extents=[0.2, 0.3, 0.02])
    low.apply_translation([-0.1, 0, -0.01])
    high = trimesh.creation.box(extents=[0.2, 0.3, 0.06])
    high.apply_translation([0.1, 0, 0.01])
    view = view_of(trimesh.util.concatenate([low, high]), [0.45, 0, 0.45], config)
    straight, _ = one_template(view, [-0.06, 0, 0], [0, 0, 1], config)
    # rolls = 1 keeps roll 0; turn by building the frame for roll pi/2 directly.
    grasps = grasp_table(np.array([[-0.06, 0, 0]]), np.array([[0, 0, 1.0]]),
                         {**config["grasps"], "rolls": 2})
    contact, axes = template_frames(grasps[(grasps["standoff_id"] == 0)
                                           & (grasps["roll_id"] == 1)])
    turned, _ = extract(view["points"], view["camera_poses"][0], view["intrinsics"],
                        view["depth"][0], contact, axes, config["templates"])
    np.testing.assert_allclose(turned[0, 0], np.rot90(straight[0], k=-1), atol=0.02)


def test_object_templates_index_rows_and_rejection(config):
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.04)
    view = view_of(sphere, [0, 0, 0.6], config)
    contacts = np.array([[0, 0, 0.04], [0, 0, -0.04], [0.04, 0, 0]])
    grasps = grasp_table(contacts, contacts / 0.04, config["grasps"])
    templates, index = object_templates("ball", view, grasps, config["templates"])
    # The top point is seen; the bottom one is hidden; the side one is at 90 degrees.
    assert set(index["point_id"]) == {0}
    assert len(index) == config["grasps"]["rolls"] == len(templates)
    assert templates.dtype == np.float16 and templates.shape[1:] == (3, 32, 32)
    top = grasps[(grasps["point_id"] == 0)]
    assert set(index["grasp_id_0"]) == set(top.loc[top["standoff_id"] == 0, "grasp_id"])
    assert set(index["grasp_id_1"]) == set(top.loc[top["standoff_id"] == 1, "grasp_id"])
    assert index["angle"].max() == pytest.approx(0.0, abs=1e-6)
    assert (index[["row", "col"]].to_numpy() == [240, 320]).all()  # the image centre
    strict = {**config["templates"], "min_surface_points": 10**6}
    templates, index = object_templates("ball", view, grasps, strict)
    assert len(templates) == 0 and isinstance(index, pd.DataFrame)


def reference_template(points, pose, K, depth, contact, axes, settings):
    """The documented definition, written plainly for one frame (slow, obviously right)."""
    size, extent, r = settings["size"], settings["extent"], settings["height_range"]
    cell = extent / size
    local = (points - contact) @ axes
    out = np.zeros((3, size, size))
    count = 0
    for (x, y, h) in local:
        i, j = int(np.floor((x + extent / 2) / cell)), int(np.floor((y + extent / 2) / cell))
        if 0 <= i < size and 0 <= j < size and abs(h) <= r:
            out[0, j, i] = max(out[0, j, i], (h + r) / (2 * r))
            count += 1
    heights = np.linspace(-r, r, settings["column_samples"])
    for j in range(size):
        for i in range(size):
            if out[0, j, i] > 0:
                continue
            hidden = 0
            for h in heights:
                offset = np.array([(i + 0.5) * cell - extent / 2, (j + 0.5) * cell - extent / 2,
                                   h])
                camera = (contact + axes @ offset - pose[:3, 3]) @ pose[:3, :3]
                col = int(np.floor(K[0, 0] * camera[0] / camera[2] + K[0, 2] + 0.5))
                row = int(np.floor(K[1, 1] * camera[1] / camera[2] + K[1, 2] + 0.5))
                inside = 0 <= row < depth.shape[0] and 0 <= col < depth.shape[1]
                seen = depth[row, col] if inside else 0.0
                hidden += (not inside) or (seen > 0 and camera[2] > seen
                                           + settings["occlusion_margin"])
            out[1, j, i] = hidden / len(heights)
            out[2, j, i] = 1 - out[1, j, i]
    return out, count


def test_fast_extraction_equals_the_plain_definition(config):
    """extract() is written for speed; it must give exactly what the definition says."""
    settings = {**config["templates"], "size": 12}
    mesh = trimesh.creation.annulus(r_min=0.02, r_max=0.05, height=0.04)
    view = view_of(mesh, [0.3, 0.2, 0.45], config)
    rng = np.random.default_rng(5)
    contacts = view["points"][rng.choice(len(view["points"]), 4, replace=False)]
    normals = rng.normal(size=(4, 3)) + [0.3, 0.2, 0.45]
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    grasps = grasp_table(contacts, normals, {**config["grasps"], "rolls": 3})
    contact, axes = template_frames(grasps[grasps["standoff_id"] == 0])
    fast, counts = extract(view["points"], view["camera_poses"][0], view["intrinsics"],
                           view["depth"][0], contact, axes, settings)
    assert fast[:, 0].max() > 0 and 0 < fast[:, 1].mean() < 1  # surface, fog and free all occur
    for k in range(len(contact)):
        slow, count = reference_template(view["points"], view["camera_poses"][0],
                                         view["intrinsics"], view["depth"][0], contact[k],
                                         axes[k], settings)
        assert counts[k] == count
        np.testing.assert_allclose(fast[k], slow, atol=1e-5)


def test_view_frames_take_the_cloud_normal_at_the_nearest_point(config):
    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.04)
    view = view_of(sphere, [0, 0, 0.6], config)
    contacts = np.array([[0, 0, 0.04], [0.02, 0, np.sqrt(0.04**2 - 0.02**2)]])
    grasps = grasp_table(contacts, contacts / 0.04, config["grasps"])
    mesh_mode = object_templates("ball", view, grasps, config["templates"])
    view_mode = {**config["templates"], "frame_normals": "view"}
    # A cloud whose normals are the sphere's own: the frames of the nearest cloud points,
    # within the cloud's spacing (about 1 mm here) of the mesh frames.
    radial = view["points"] / np.linalg.norm(view["points"], axis=1, keepdims=True)
    same = object_templates("ball", {**view, "normals": radial}, grasps, view_mode)
    columns = ["point_id", "roll_id", "grasp_id_0", "grasp_id_1"]
    pd.testing.assert_frame_equal(same[1][columns], mesh_mode[1][columns])
    np.testing.assert_allclose(same[1]["angle"], mesh_mode[1]["angle"], atol=np.radians(3))
    assert np.abs(same[0].astype(float) - mesh_mode[0]).mean() < 0.02
    # Normals tilted by 20 degrees: other frames (the angle to the camera follows them).
    tilt = np.array([np.sin(np.radians(20)), 0.0, np.cos(np.radians(20))])
    tilted = {**view, "normals": np.tile(tilt, (len(view["points"]), 1))}
    _, index = object_templates("ball", tilted, grasps, view_mode)
    top = index[index["point_id"] == 0]  # its camera direction is exactly +z
    assert len(top) == config["grasps"]["rolls"]
    np.testing.assert_allclose(np.degrees(top["angle"]), 20.0, atol=1e-6)
