"""The execute stage with real pybullet: known answers on a box, common random numbers and
determinism, the picks of a method and of the references, and the execution table."""

import numpy as np
import pandas as pd
import pytest
from helpers import BOX, box_inertia, grasp_table, top_face_grasps, write_urdf

from topgrasp import tables
from topgrasp.config import load_config
from topgrasp.execute import TrialStore, execute_picks, method_picks, reference_picks
from topgrasp.simulate import simulate_grasps

CONFIG = load_config({"execution": {"trials": 10}})


@pytest.fixture(scope="module")
def box(tmp_path_factory):
    """A box, its grasps (across the narrow side: p = 1; across a wide one: p = 0; off the
    face's middle, near its edge: in between) and their labels."""
    urdf = write_urdf(tmp_path_factory.mktemp("box") / "box.urdf",
                      '<box size="{} {} {}"/>'.format(*BOX), 0.2, box_inertia(0.2, BOX))
    grasps = pd.concat([top_face_grasps(0.0, (0.0,)), top_face_grasps(np.pi / 2, (0.0,)),
                        grasp_table([0.0, 0.06, 0.055], [0.0, 1.0, 0.0], 0.0, 0.0)],
                       ignore_index=True)
    grasps["grasp_id"] = np.arange(len(grasps))
    labels = simulate_grasps(urdf, grasps, load_config({"simulation": {"trials": 5}}),
                             np.random.default_rng(7), progress=False)
    return urdf, grasps, labels


def picks(*grasp_ids, object_name="box"):
    return pd.DataFrame({"set": [f"{object_name}/{k}" for k in range(len(grasp_ids))],
                         "object": object_name, "grasp_id": list(grasp_ids),
                         "predicted": 1.0})


def test_a_sure_grasp_holds_and_a_failing_one_fails_in_fresh_trials(box):
    urdf, grasps, labels = box
    assert labels["p"].tolist()[:2] == [1.0, 0.0]
    done = execute_picks(picks(0, 1), {"box": (urdf, grasps, 5)}, CONFIG)
    assert done["trials"].tolist() == [10, 10]
    sure, failing = done["success_rate"]
    assert sure >= 0.8 and failing <= 0.2, done
    assert done["collision"].iloc[1] >= 8  # the open jaw meets the 12 cm side
    outcomes = ["collision", "no_contact", "slipped", "success", "invalid"]
    assert (done[outcomes].sum(axis=1) == 10).all()


def test_the_same_grasp_gets_the_same_trials_whichever_set_picks_it(box):
    urdf, grasps, _ = box
    objects = {"box": (urdf, grasps, 5)}
    first = execute_picks(picks(2, 0), objects, CONFIG)
    again = execute_picks(picks(0, 2, 2), objects, CONFIG)
    pd.testing.assert_frame_equal(first, execute_picks(picks(2, 0), objects, CONFIG))
    counts = ["success", "slipped", "collision", "no_contact", "invalid"]
    assert first.loc[0, counts].tolist() == again.loc[1, counts].tolist() \
        == again.loc[2, counts].tolist()
    assert first.loc[1, counts].tolist() == again.loc[0, counts].tolist()
    # Another object seed: other trials for the grasp near the edge (a mixed outcome).
    other = execute_picks(picks(2), {"box": (urdf, grasps, 6)}, load_config(
        {"execution": {"trials": 30}, "simulation": {"position_noise": 0.01}}))
    mixed = execute_picks(picks(2), objects, load_config(
        {"execution": {"trials": 30}, "simulation": {"position_noise": 0.01}}))
    assert 0 < mixed["success"].iloc[0] < 30
    assert other["success"].iloc[0] != mixed["success"].iloc[0] or \
        other["slipped"].iloc[0] != mixed["slipped"].iloc[0]


def test_two_methods_picking_the_same_grasp_cause_one_execution_of_it(box, tmp_path):
    urdf, grasps, _ = box
    objects = {"box": (urdf, grasps, 5)}
    first = TrialStore(tmp_path / "trials")  # one method's job, then another's
    alone = execute_picks(picks(0, 2), objects, CONFIG, first)
    assert first.tried == 2
    second = TrialStore(tmp_path / "trials")
    shared = execute_picks(picks(2, 1, 1), objects, CONFIG, second)
    assert second.tried == 1  # grasp 2 came from the store, grasp 1 was tried once
    pd.testing.assert_frame_equal(alone, execute_picks(picks(0, 2), objects, CONFIG))
    pd.testing.assert_frame_equal(shared, execute_picks(picks(2, 1, 1), objects, CONFIG))
    # Another setting the trials depend on: the store does not answer for it.
    longer = load_config({"execution": {"trials": 4}})
    third = TrialStore(tmp_path / "trials")
    assert execute_picks(picks(2), objects, longer, third)["trials"].tolist() == [4]
    assert third.tried == 1


def test_method_picks_are_the_top_ranked_grasp_of_each_test_set_with_its_tau():
    def rows(split, set_id, scores, ys):
        return pd.DataFrame({"method": "cnn", "group": "small", "standoff": 0, "fold": 0,
                             "seed": 0, "split": split, "set": set_id,
                             "object": set_id.split("/")[0],
                             "grasp_id": np.arange(len(scores)) + 10, "y": ys,
                             "p": (np.array(ys) > 0).astype(float), "score": scores,
                             "cv_fold": 0})

    scores = pd.concat([rows("train", "a/0", [0.9, 0.1], [1, -1]),
                        rows("train", "a/1", [0.2, 0.3], [-1, -1]),
                        rows("test", "b/0", [0.1, 0.8, 0.8], [-1, 1, -1]),
                        rows("test", "b/1", [0.25, 0.0], [1, -1])], ignore_index=True)
    chosen = method_picks(scores)
    assert chosen["set"].tolist() == ["b/0", "b/1"]
    assert chosen["grasp_id"].tolist() == [11, 10]  # the first of two equal scores
    # τ falls between the training sets' top scores 0.3 and 0.9: 0.6.
    assert chosen["predicted"].tolist() == [1.0, 0.0]


def test_references_take_the_best_label_and_a_seeded_random_grasp():
    index = pd.DataFrame({"set": ["a/0"] * 3 + ["a/1"] * 2 + ["b/0"] * 2,
                          "object": ["a"] * 5 + ["b"] * 2, "view": [0, 0, 0, 1, 1, 0, 0],
                          "grasp_id_0": [1, 2, 3, 4, 5, 6, 7], "p0": [0.2, 0.8, 0.8, np.nan, 0.0,
                                                                       0.4, 0.6],
                          "grasp_id_1": [11, 12, 13, 14, 15, 16, 17],
                          "p1": [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]})
    seeds = {"a": 3, "b": 4}
    refs = reference_picks(index, 0, seeds)
    assert refs["oracle"]["grasp_id"].tolist() == [2, 4, 7]  # ties: first; NaN counts as 0
    assert reference_picks(index, 1, seeds)["oracle"]["grasp_id"].tolist() == [11, 14, 16]
    random = refs["random"]
    assert random["set"].tolist() == ["a/0", "a/1", "b/0"]
    for set_id, grasp_id in zip(random["set"], random["grasp_id"], strict=True):
        assert grasp_id in index.loc[index["set"] == set_id, "grasp_id_0"].tolist()
    # A set's random pick does not depend on the other sets.
    alone = reference_picks(index[index["set"] == "b/0"], 0, seeds)["random"]
    assert alone["grasp_id"].tolist() == random["grasp_id"].tolist()[2:]
    # A group without test objects: no picks, and executing none writes an empty table.
    empty = pd.DataFrame(columns=["set", "object", "view", "y0", "y1", "p0", "p1"])
    nothing = reference_picks(empty, 0, seeds)
    assert all(len(picks) == 0 for picks in nothing.values())
    assert len(execute_picks(nothing["oracle"], {}, CONFIG)) == 0
    # Over many sets a random pick is spread over the set's members.
    many = pd.DataFrame({"set": [f"a/{v}" for v in range(200) for _ in range(4)],
                         "object": "a", "view": np.repeat(np.arange(200), 4),
                         "grasp_id_0": np.tile(np.arange(4), 200), "p0": 0.0})
    counts = np.bincount(reference_picks(many, 0, seeds)["random"]["grasp_id"], minlength=4)
    assert counts.min() > 25, counts


def test_execution_table_and_rank_agreement():
    def rows(method, seed, objects, rates, predicted):
        return pd.DataFrame({"method": method, "group": "small", "standoff": 0, "seed": seed,
                             "set": [f"{o}/{k}" for k, o in enumerate(objects)],
                             "object": objects, "success_rate": rates,
                             "predicted": predicted})

    objects = ["a", "a", "b", "c"]
    executions = pd.concat([
        rows("cnn", 0, objects, [1.0, 0.5, 0.0, 0.5], [1.0, 1.0, 0.0, 0.0]),
        rows("ranking", 0, objects, [1.0, 1.0, 1.0, 0.5], [1.0, 1.0, 1.0, 1.0]),
        rows("oracle", -1, objects, [1.0, 1.0, 1.0, 1.0], np.nan),
        rows("random", -1, objects, [0.0, 0.5, 0.0, 0.0], np.nan)], ignore_index=True)
    summary = tables.execution_summary(executions, {"bootstrap": 200, "confidence": 0.9}, 0)
    value = summary.set_index(["method", "metric"])["value"]
    assert value["cnn", "success_rate"] == pytest.approx(0.5)
    assert value["cnn", "confident"] == pytest.approx(0.5)
    assert value["cnn", "confident_success_rate"] == pytest.approx(0.75)
    assert np.isnan(value["oracle", "confident_success_rate"])
    table = tables.execution_table(summary, 0)
    assert list(table.index) == ["CNN", "OURS", "CNN, confident picks", "OURS, confident picks",
                                 "oracle (best label)", "random pick"]
    assert table.loc["CNN, confident picks", "Small"].endswith("(50%)")
    assert table.loc["oracle (best label)", "Small"].startswith("1.00")
    assert table.loc["OURS", "Bottles"] == "n/a"
    top1 = pd.DataFrame({"group": "small", "standoff": 0, "method": ["cnn", "ranking"] * 2,
                         "metric": ["top1", "top1", "top_p", "top_p"],
                         "value": [0.7, 0.6, 0.5, 0.8]})
    agreement = tables.rank_agreement(top1, summary, 0).set_index("group")
    assert agreement.loc["Small", "by label top-1"] == "CNN > OURS"
    assert agreement.loc["Small", "by executed success"] == "OURS > CNN"
    assert agreement.loc["Small", "Kendall τ"] == "-1.00"
    assert agreement.loc["Small", "τ, mean p of the pick vs executed"] == "+1.00"
    assert tables.kendall_tau([1, 2, 3], [1, 2, 3]) == 1.0
    assert tables.kendall_tau([1, 2, 3], [2, 1, 3]) == pytest.approx(1 / 3)


def test_every_random_stream_has_its_own_id():
    from topgrasp import streams

    ids = {name: value for name, value in vars(streams).items() if name.endswith("_STREAM")}
    assert len(ids) >= 6 and len(set(ids.values())) == len(ids) and 0 not in ids.values()
    assert all(name in streams.__doc__ for name in ids)  # each listed with its key
