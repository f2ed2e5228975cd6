"""Physics labelling with real pybullet: known answers on boxes and spheres, determinism, the
labels contract and invalid trials."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pybullet as p
import pytest
import trimesh
from helpers import BOX, box_inertia, grasp_table, top_face_grasps, write_urdf

from topgrasp import cli, io
from topgrasp.config import load_config
from topgrasp.geometry import fibonacci_sphere, hand_rotation, matrix_to_quaternion
from topgrasp.grasps import Grasp
from topgrasp.simulate import (
    LABEL_COLUMNS,
    OUTCOMES,
    GraspSimulator,
    Outcome,
    perturb_pose,
    perturbations,
    simulate_grasps,
)

CONFIG = load_config({"simulation": {"trials": 5}})


def rng(seed=3):
    return np.random.default_rng(seed)


def cfg(**sections):
    """The validated config with some stage settings changed, e.g. cfg(simulation={...})."""
    return load_config(sections)

@pytest.fixture(scope="module")
def box_urdf(tmp_path_factory):
    folder = tmp_path_factory.mktemp("box")
    return write_urdf(folder / "box.urdf", '<box size="{} {} {}"/>'.format(*BOX), 0.2,
                      box_inertia(0.2, BOX))


@pytest.fixture(scope="module")
def mesh_box_urdf(tmp_path_factory):
    """The same box as a triangle mesh, as preprocessing writes objects."""
    folder = tmp_path_factory.mktemp("mesh_box")
    trimesh.creation.box(extents=BOX).export(folder / "box.obj")
    return write_urdf(folder / "object.urdf", '<mesh filename="box.obj"/>', 0.2,
                      box_inertia(0.2, BOX))


@pytest.fixture(scope="module")
def sphere_urdf(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sphere")
    return write_urdf(folder / "sphere.urdf", '<sphere radius="0.05"/>', 0.3,
                      np.full(3, 0.4 * 0.3 * 0.05**2))


def pose(grasps, row=0) -> Grasp:
    return Grasp.from_row(grasps.iloc[row])


@pytest.mark.parametrize("urdf", ["box_urdf", "mesh_box_urdf"])
def test_box_across_its_narrow_side_is_always_a_success(urdf, request):
    grasps = top_face_grasps(roll=0.0)
    np.testing.assert_allclose(hand_rotation(np.array([0, -1.0, 0]), 0.0)[0][:, 0], [1, 0, 0],
                               atol=1e-12)  # the closing axis is the 4 cm side
    labels = simulate_grasps(request.getfixturevalue(urdf), grasps, CONFIG, rng(), progress=False)
    assert labels["success"].tolist() == [5, 5]
    assert labels["p"].tolist() == [1.0, 1.0]


def test_box_across_a_wide_side_is_a_collision(box_urdf):
    # Top face with the jaw across the 12 cm side, and the large 12 x 12 cm side face.
    grasps = pd.concat([top_face_grasps(roll=np.pi / 2),
                        grasp_table(np.tile([0.02, 0.0, 0.0], (2, 1)),
                                    np.tile([1.0, 0.0, 0.0], (2, 1)), [0.0, np.pi / 2], 0.0)],
                       ignore_index=True)
    grasps["grasp_id"] = np.arange(len(grasps))
    labels = simulate_grasps(box_urdf, grasps, CONFIG, rng(), progress=False)
    assert labels["collision"].tolist() == [5] * 4
    assert labels["p"].tolist() == [0.0] * 4


def test_sphere_wider_than_the_aperture_never_succeeds(sphere_urdf):
    normals = fibonacci_sphere(6, 1.0)
    grasps = grasp_table(0.05 * normals, normals, np.linspace(0, np.pi, 6, endpoint=False),
                         [0.0, 0.02, 0.0, 0.02, 0.0, 0.02])
    labels = simulate_grasps(sphere_urdf, grasps, cfg(simulation={"trials": 2}), rng(),
                             progress=False)
    assert labels["success"].sum() == 0
    assert (labels["collision"] == 2).all()


def test_pre_grasp_intersecting_the_object_is_a_collision(box_urdf):
    # Palm at the centre, approach +z, closing along y (12 cm): the fingers, 6 cm back at the
    # pre-grasp pose, are still inside the box.
    quat = matrix_to_quaternion(hand_rotation(np.array([0.0, 0.0, 1.0]), np.pi / 2))[0]
    with GraspSimulator(box_urdf, CONFIG) as sim:
        assert sim.trial(Grasp([0.0, 0.0, 0.0], quat)) == (Outcome.COLLISION, 0)
        # Closing along x (4 cm) instead, the open fingers straddle the box there: the palm
        # rests on its face and the grasp holds.
        assert sim.trial(Grasp([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]))[0] == Outcome.SUCCESS


def test_closing_on_nothing_is_no_contact(box_urdf):
    # Stand-off longer than the fingers: they close in the air above the box.
    grasps = top_face_grasps(roll=np.pi / 2, standoffs=(0.07,))
    with GraspSimulator(box_urdf, CONFIG) as sim:
        outcome, steps = sim.trial(pose(grasps))
    assert outcome == Outcome.NO_CONTACT and steps > 0


def test_same_seed_gives_identical_labels_and_bytes(box_urdf, tmp_path):
    # Grasps off the centre of the face too, so perturbed trials disagree.
    contacts = [[0.0, 0.06, 0.0], [0.0, 0.06, 0.05], [0.015, 0.06, 0.0]]
    grasps = grasp_table(contacts, np.tile([0.0, 1.0, 0.0], (3, 1)), [0.0, 0.3, 0.0], 0.0)
    config = cfg(simulation={"trials": 4, "position_noise": 0.01})
    first = simulate_grasps(box_urdf, grasps, config, rng(11), progress=False)
    second = simulate_grasps(box_urdf, grasps, config, rng(11), progress=False)
    pd.testing.assert_frame_equal(first, second)
    io.write_parquet(tmp_path / "a.parquet", first)
    io.write_parquet(tmp_path / "b.parquet", second)
    assert (tmp_path / "a.parquet").read_bytes() == (tmp_path / "b.parquet").read_bytes()


def test_a_standoff_left_out_gets_no_trial_and_the_other_the_same_labels(box_urdf):
    # Stand-off 0 and 0.02 m (standoff_id 1) at a centred and an off-centre contact.
    contacts = [[0.0, 0.06, 0.0], [0.0, 0.06, 0.0], [0.015, 0.06, 0.0], [0.015, 0.06, 0.0]]
    grasps = grasp_table(contacts, np.tile([0.0, 1.0, 0.0], (4, 1)), 0.0, [0.0, 0.02] * 2)
    config = cfg(simulation={"trials": 3, "position_noise": 0.01})
    both = simulate_grasps(box_urdf, grasps, config, rng(5), progress=False)
    near = simulate_grasps(box_urdf, grasps, config, rng(5), progress=False, standoffs=[0])
    pd.testing.assert_frame_equal(near.iloc[::2], both.iloc[::2])
    far = near.iloc[1::2]
    assert (far[["trials", "valid", *OUTCOMES]] == 0).all().all() and far["p"].isna().all()
    assert both["trials"].tolist() == [3] * 4


def test_perturbations_follow_the_seed():
    draws = perturbations(4, CONFIG, rng(3))
    again = perturbations(4, CONFIG, rng(3))
    other_seed = perturbations(4, CONFIG, rng(4))
    for a, b, c in zip(draws, again, other_seed, strict=True):
        assert a.shape[:2] == (4, 4)
        np.testing.assert_array_equal(a, b)
        assert not np.array_equal(a, c)
    low, high = CONFIG["simulation"]["friction_scale"]
    assert ((draws[2] >= low) & (draws[2] <= high)).all()


def test_perturb_pose_turns_by_the_rotation_vector():
    quat = matrix_to_quaternion(hand_rotation(np.array([0.0, -1.0, 0.0]), 0.4))[0]
    same = perturb_pose(Grasp([1.0, 2.0, 3.0], quat), np.zeros(3), np.zeros(3))
    np.testing.assert_allclose(same.quaternion, quat)
    np.testing.assert_allclose(same.position, [1.0, 2.0, 3.0])
    rotvec = np.array([0.02, -0.05, 0.03])
    turned = perturb_pose(same, np.zeros(3), rotvec).quaternion
    a = np.reshape(p.getMatrixFromQuaternion(quat), (3, 3))
    b = np.reshape(p.getMatrixFromQuaternion(turned.tolist()), (3, 3))
    angle = np.arccos((np.trace(b @ a.T) - 1) / 2)
    np.testing.assert_allclose(angle, np.linalg.norm(rotvec), rtol=1e-6)


def test_labels_follow_the_contract(box_urdf):
    grasps = pd.concat([top_face_grasps(0.0), top_face_grasps(np.pi / 2)], ignore_index=True)
    grasps["grasp_id"] = [7, 3, 5, 1]  # order is kept, ids are copied
    labels = simulate_grasps(box_urdf, grasps, cfg(simulation={"trials": 3}), rng(),
                             progress=False)
    assert list(labels.columns) == list(LABEL_COLUMNS) == [
        "grasp_id", "trials", "valid", "collision", "no_contact", "slipped", "success",
        "invalid", "p"]
    assert all(labels[c].dtype == np.int64 for c in LABEL_COLUMNS[:-1])
    assert labels["p"].dtype == np.float64
    assert labels["grasp_id"].tolist() == [7, 3, 5, 1]
    assert (labels["trials"] == 3).all()
    assert OUTCOMES == tuple(outcome.value for outcome in Outcome)
    outcomes = labels[list(OUTCOMES)]
    assert (outcomes.sum(axis=1) == labels["trials"]).all()
    assert (labels["valid"] == labels["trials"] - labels["invalid"]).all()
    assert labels["p"].between(0, 1).all()
    np.testing.assert_allclose(labels["p"], labels["success"] / labels["valid"])


def test_invalid_trials_never_succeed_and_the_job_goes_on(box_urdf):
    grasps = top_face_grasps(0.0, standoffs=(0.0, 0.0, 0.0))
    grasps.loc[1, "pos_x"] = np.nan
    grasps.loc[2, "quat_w"] = np.inf
    labels = simulate_grasps(box_urdf, grasps, CONFIG, rng(), progress=False)
    assert labels["success"].tolist() == [5, 0, 0]
    assert labels["invalid"].tolist() == [0, 5, 5]
    assert labels["valid"].tolist() == [5, 0, 0]
    assert labels["p"].iloc[0] == 1.0 and labels["p"].iloc[1:].isna().all()


def test_runaway_speed_is_invalid(box_urdf):
    # With a 1 mm/s bound the lift itself is a "runaway": the trial stops, invalid.
    grasps = top_face_grasps(0.0, standoffs=(0.0,))
    config = cfg(simulation={"max_speed": 0.001})
    with GraspSimulator(box_urdf, config) as sim:
        outcome, steps = sim.trial(pose(grasps))
        assert outcome == Outcome.INVALID and steps > 0
        assert sim.trial(Grasp([np.nan, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0])) == (Outcome.INVALID, 0)
    labels = simulate_grasps(box_urdf, grasps, cfg(simulation={"max_speed": 0.001, "trials": 2}),
                             rng(), progress=False)
    assert labels[["invalid", "valid", "success"]].iloc[0].tolist() == [2, 0, 0]
    assert np.isnan(labels["p"].iloc[0])


def test_a_trial_does_not_depend_on_the_trials_before(box_urdf):
    grasps = top_face_grasps(0.0, standoffs=(0.0,))
    perturbed = perturb_pose(pose(grasps), np.array([0.003, 0.002, 0.01]),
                             np.array([0.05, 0.0, 0.03]))

    def final_state(sim):
        return (p.getBasePositionAndOrientation(sim.object.body, physicsClientId=sim.client),
                p.getJointStates(sim.hand.body, [0, 1], physicsClientId=sim.client))

    with GraspSimulator(box_urdf, CONFIG) as fresh:
        alone = fresh.trial(perturbed, 0.9), final_state(fresh)
    with GraspSimulator(box_urdf, CONFIG) as used:
        used.trial(pose(grasps))
        used.trial(pose(top_face_grasps(np.pi / 2)), 1.2)
        used.trial(perturbed, 0.9)
        after = used.trial(perturbed, 0.9), final_state(used)
    assert alone[0][0] == Outcome.SUCCESS
    assert alone == after


def test_no_grasps_give_an_empty_labels_table(tmp_path):
    labels = simulate_grasps(tmp_path / "missing.urdf", top_face_grasps(0.0).iloc[:0], CONFIG,
                             rng(), progress=False)
    assert list(labels.columns) == list(LABEL_COLUMNS) and len(labels) == 0
    assert labels["p"].dtype == np.float64 and labels["success"].dtype == np.int64


def test_gripper_settings_must_match_the_urdf():
    with pytest.raises(ValueError, match="finger_length"):
        GraspSimulator("unused.urdf", cfg(gripper={"finger_length": 0.06}))


def test_cli_writes_the_robustness_file(box_urdf, tmp_path):
    grasps = pd.concat([top_face_grasps(0.0), top_face_grasps(np.pi / 2)], ignore_index=True)
    grasps["grasp_id"] = np.arange(4)
    io.write_parquet(tmp_path / "grasps.parquet", grasps)
    config = cfg(simulation={"trials": 2})
    out = tmp_path / "robustness" / "box.parquet"
    folder = tmp_path / "box"  # the object's folder from preprocess: its object.urdf
    folder.mkdir()
    (folder / "object.urdf").write_text(Path(box_urdf).read_text())
    assert cli.main(["simulate", "--config", json.dumps(config), "--object", "box",
                     "--mesh", str(folder),
                     "--grasps", str(tmp_path / "grasps.parquet"), "--out", str(out),
                     "--seed", "1"]) == 0
    expected = simulate_grasps(box_urdf, grasps, config, rng(1), progress=False)
    pd.testing.assert_frame_equal(pd.read_parquet(out), expected)
    assert pd.read_parquet(out)["success"].tolist() == [2, 2, 0, 0]
