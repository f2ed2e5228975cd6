import numpy as np
import pandas as pd
import pytest

from topgrasp.dataset import binarize, hypothesis_table, split_objects, statistics


def test_binarize_is_strictly_above_the_threshold_and_nan_is_negative():
    labels = pd.DataFrame({"p": [1.0, 0.9, 0.95, 0.0, np.nan]})
    assert binarize(labels, 0.9).tolist() == [1, -1, 1, -1, -1]
    assert binarize(labels, 0.5).tolist() == [1, 1, 1, -1, -1]


def objects(counts):
    rows = []
    for group, (positive, negative) in counts.items():
        rows += [{"object": f"{group}_p{i}", "group": group, "has_positive": True}
                 for i in range(positive)]
        rows += [{"object": f"{group}_n{i}", "group": group, "has_positive": False}
                 for i in range(negative)]
    return pd.DataFrame(rows)


def test_split_is_by_object_within_groups_stratified_and_seeded():
    table = objects({"bottles": (6, 4), "small": (10, 0), "medium": (1, 1), "large": (1, 0)})
    split = split_objects(table, 0.3, seed=0)
    assert split["object"].is_unique and len(split) == len(table)
    test = split[split["split"] == "test"]["object"]
    assert sum(o.startswith("bottles_p") for o in test) == 2  # round(0.3 * 6)
    assert sum(o.startswith("bottles_n") for o in test) == 1  # round(0.3 * 4)
    assert sum(o.startswith("small") for o in test) == 3
    medium = split[split["group"] == "medium"]["split"]
    assert sorted(medium) == ["test", "train"]  # two objects: one each way
    assert split.loc[split["group"] == "large", "split"].tolist() == ["train"]
    assert split.equals(split_objects(table, 0.3, seed=0))
    assert not split.equals(split_objects(table, 0.3, seed=1))


def test_sets_kinds_and_angle_limit():
    index = pd.DataFrame({
        "object": ["a"] * 5 + ["b"] * 2, "view": [0, 0, 0, 1, 1, 0, 0],
        "grasp_id_0": [0, 2, 4, 0, 2, 0, 2], "grasp_id_1": [1, 3, 5, 1, 3, 1, 3],
        "angle": np.deg2rad([10, 20, 80, 30, 40, 5, 5]),
    })
    labels = pd.DataFrame({"object": ["a"] * 6 + ["b"] * 4,
                           "grasp_id": [0, 1, 2, 3, 4, 5, 0, 1, 2, 3],
                           "y": [1, -1, -1, -1, 1, 1, 1, 1, 1, -1],
                           "p": [1.0, 0.2, 0.4, np.nan, 0.95, 1.0, 1.0, 0.92, 1.0, 0.0]})
    table, keep = hypothesis_table(index, labels, max_angle_deg=70)
    assert keep.tolist() == [True, True, False, True, True, True, True]
    assert table["set"].tolist() == ["a/0", "a/0", "a/1", "a/1", "b/0", "b/0"]
    assert table["y0"].tolist() == [1, -1, 1, -1, 1, 1]
    assert table["y1"].tolist() == [-1, -1, -1, -1, 1, -1]
    assert table["p0"].tolist() == [1.0, 0.4, 1.0, 0.4, 1.0, 1.0]  # robustness rides along
    assert table["p1"].fillna(-1).tolist() == [0.2, -1, 0.2, -1, 0.92, 0.0]
    assert table.drop_duplicates("set")["kind0"].tolist() == ["+-", "+-", "+"]
    assert table.drop_duplicates("set")["kind1"].tolist() == ["-", "-", "+-"]
    stats = statistics(table, "small", "train", objects=2)
    assert stats["hypotheses"] == 6 and stats["positives"] == 4
    assert stats["data_ratio"] == pytest.approx(4 / 6)
    assert (stats["sets_Iplus"], stats["sets_Iminus"], stats["sets_Iplusminus"]) == (1, 2, 2)
    assert stats["sets_with_positive"] == 1.0
