"""The hand from a URDF (topgrasp.hand_urdf, topgrasp.hand): the built-in parallel jaw as it
was, the Panda's hand cut from pybullet_data's robot, and a clear error for each thing a URDF
can lack."""

import shutil

import numpy as np
import pandas as pd
import pybullet as p
import pybullet_data
import pytest
import yaml
from helpers import BOX, ROOT, box_inertia, snakemake, top_face_grasps, write_config, write_urdf

from topgrasp import model_archive
from topgrasp.config import load_config
from topgrasp.hand import Hand
from topgrasp.hand_urdf import HandError, hand_digest, hand_files
from topgrasp.predict import top_grasp
from topgrasp.simulate import simulate_grasps
from topgrasp.sources import list_objects

PANDA = yaml.safe_load((ROOT / "config" / "hands" / "panda.yaml").read_text())["gripper"]


def gripper(**changes):
    return load_config({"gripper": {**PANDA, **changes}})["gripper"]


@pytest.fixture
def client():
    c = p.connect(p.DIRECT)
    yield c
    p.disconnect(c)


@pytest.fixture(scope="module")
def box_urdf(tmp_path_factory):
    return write_urdf(tmp_path_factory.mktemp("box") / "box.urdf",
                      '<box size="{} {} {}"/>'.format(*BOX), 0.2, box_inertia(0.2, BOX))


def test_the_built_in_hand_opens_each_finger_half_the_opening(client):
    hand = Hand(client, load_config()["gripper"])
    assert hand.open_position == 0.085 / 2  # exactly: its joint value is the face's distance
    assert hand.fingers == (0, 1) and hand.finger_groups == ({0}, {1})


def test_the_panda_hand_is_cut_from_the_robot_and_opens_to_its_setting(client):
    hand = Hand(client, gripper())
    assert p.getNumJoints(hand.body, physicsClientId=client) == 4  # hand, 2 fingers, target
    names = [p.getJointInfo(hand.body, f, physicsClientId=client)[1].decode()
             for f in hand.fingers]
    assert names == PANDA["finger_joints"]
    assert 0 < hand.open_position <= 0.04  # within the joint limits, opening 0.0775


def test_the_panda_hand_grasps_the_box_across_and_collides_along_it(box_urdf):
    config = load_config({"gripper": PANDA, "simulation": {"trials": 3}})
    across, along = top_face_grasps(roll=0.0), top_face_grasps(roll=np.pi / 2)
    labels = simulate_grasps(box_urdf, pd.concat([across, along], ignore_index=True), config,
                             np.random.default_rng(0), progress=False)
    assert labels["success"].tolist()[:2] == [3, 3]  # 4 cm between 7.75 cm open fingers
    assert labels["collision"].tolist()[2:] == [3, 3]  # 12 cm does not fit


def test_hand_files_are_its_urdf_and_the_meshes_of_the_links_it_keeps():
    files = hand_files(gripper())
    assert files[0].name == "panda.urdf"
    assert sorted(f.name for f in files[1:]) == ["finger.obj", "finger.obj", "hand.obj",
                                                 "hand.obj"]  # collision and visual
    assert hand_files(load_config()["gripper"])[0].name == "gripper.urdf"
    assert hand_digest(gripper()) != hand_digest(load_config()["gripper"])


@pytest.mark.parametrize(("changes", "named"), [
    ({"urdf": "/no/such/hand.urdf"}, "no such file"),
    ({"base_link": "panda_palm"}, "gripper.base_link 'panda_palm' is not a link"),
    ({"finger_joints": ["panda_joint7", "panda_finger_joint2"]},
     "'panda_joint7' is not a joint of the hand under 'panda_hand'"),
    ({"urdf": "pybullet_data:pr2_gripper.urdf", "base_link": None,
      "finger_joints": ["left_gripper_joint", "right_gripper_joint"]},
     "is revolute; topgrasp closes prismatic fingers"),
    ({"hand_frame": {"xyz": [0, 0, 0.0584], "rpy": [0, 0, 0]}}, "not by it along +x and -x"),
    ({"max_opening": 0.085}, "max_opening 0.085 exceeds the URDF's 0.0778"),
    ({"finger_length": 0.05}, "finger_length 0.05 != the URDF's 0.0548"),
])
def test_a_hand_the_urdf_cannot_make_is_refused_naming_the_setting(client, changes, named):
    with pytest.raises(HandError, match=named.replace("+", r"\+")):
        Hand(client, gripper(**changes))


def test_a_urdf_without_its_meshes_is_refused_naming_the_mesh(tmp_path, client):
    shutil.copy(f"{pybullet_data.getDataPath()}/franka_panda/panda.urdf", tmp_path)
    with pytest.raises(HandError, match="link 'panda_hand' names the mesh"):
        Hand(client, gripper(urdf=str(tmp_path / "panda.urdf")))
    (tmp_path / "broken.urdf").write_text("<robot><link name='a'>")
    with pytest.raises(HandError, match="not XML"):
        Hand(client, gripper(urdf=str(tmp_path / "broken.urdf")))


@pytest.fixture(scope="session")
def panda_run(tmp_path_factory):
    """The smoke config with the Panda's hand, four objects and one method, the report's own
    (ranking: Fig. 6 is its), every stage through the report: the hand is what is tested."""
    folder = tmp_path_factory.mktemp("panda")
    smoke = yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())
    # Four objects (the bottles, mug, duck): every stage, half the smoke run's data jobs.
    config = write_config(folder / "panda.yaml", gripper=PANDA,
                          sources={"random_urdfs": 0, "named": ["mug", "duck"], "bottles": 2},
                          training={**smoke["training"], "methods": ["ranking"]})
    snakemake(folder, "-j2", "all", configfile=config)
    return folder


@pytest.mark.slow
def test_the_panda_hand_runs_end_to_end_and_labels_differ(panda_run):
    """Every stage through the closed loop and `topgrasp predict` with the Panda's hand; its
    labels are another hand's: the built-in hand on the same grasps labels them otherwise."""
    results = panda_run / "results"
    assert (results / "closed_loop_table.csv").is_file()
    assert (results / "execution_table.csv").is_file()
    smoke = load_config(yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text()))
    seeds = list_objects(smoke).set_index("object")["seed"]
    differ = 0
    for name in ["bottle_000", "mug"]:
        grasps = pd.read_parquet(results / "grasps" / f"{name}.parquet")
        panda = pd.read_parquet(results / "robustness" / f"{name}.parquet")
        built_in = simulate_grasps(results / "meshes" / name / "object.urdf", grasps, smoke,
                                   np.random.default_rng(int(seeds[name])),
                                   progress=False, standoffs=smoke["training"]["standoffs"])
        assert panda["grasp_id"].tolist() == built_in["grasp_id"].tolist()
        differ += int(not panda[["success", "collision"]].equals(
            built_in[["success", "collision"]]))
    assert differ > 0
    split = pd.read_csv(results / "dataset" / "split.csv")
    test = split[(split["split"] == "test") & (split["group"] == "bottles")].iloc[0]
    model = results / "models" / "ranking" / f"{test['group']}_standoff0_fold0_seed0.model"
    with np.load(results / "views" / f"{test['object']}.npz") as views:
        points = views["points"][views["view_offsets"][0]:views["view_offsets"][1]]
        pose = views["camera_poses"][0]
    result = top_grasp(*model_archive.load(model), points.astype(np.float64), pose)
    assert result["method"] == "ranking" and np.isfinite(result["score"])
