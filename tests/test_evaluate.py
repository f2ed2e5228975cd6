import numpy as np
import pandas as pd
import pytest

from topgrasp.evaluate import choose_threshold, object_folds, set_summary, top1_accuracy
from topgrasp.forest import ProbeForest
from topgrasp.report import markdown, table5

# Three sets: 0 has its positive on top, 1 has no positive, 2 has a negative on top of a
# positive (never correct: predicted positive is wrong, predicted negative misses a positive).
SCORES = np.array([0.9, 0.1, 0.5, 0.2, 0.3, 0.7, 0.6])
SETS = np.array([0, 0, 0, 1, 1, 2, 2])
Y = np.array([1, -1, -1, -1, -1, -1, 1])


def test_top1_by_hand():
    summary = set_summary(SCORES, SETS, Y)
    assert summary["score"].tolist() == [0.9, 0.3, 0.7]
    assert summary["top_positive"].tolist() == [True, False, False]
    assert summary["has_positive"].tolist() == [True, False, True]
    assert top1_accuracy(SCORES, SETS, Y, 0.4) == pytest.approx(2 / 3)  # sets 0 and 1
    assert top1_accuracy(SCORES, SETS, Y, 0.95) == pytest.approx(1 / 3)  # only set 1
    assert top1_accuracy(SCORES, SETS, Y, 0.0) == pytest.approx(1 / 3)  # only set 0


def test_ties_take_the_first_hypothesis():
    assert top1_accuracy([0.5, 0.5], [0, 0], [1, -1], 0.0) == 1.0
    assert top1_accuracy([0.5, 0.5], [0, 0], [-1, 1], 0.0) == 0.0


def test_threshold_maximizes_top1_against_brute_force(rng):
    for _ in range(20):
        n = 60
        scores, sets, y = rng.normal(size=n), rng.integers(0, 12, n), rng.choice([-1, 1], n)
        tau = choose_threshold(scores, sets, y)
        best = max(top1_accuracy(scores, sets, y, t) for t in np.append(scores, -np.inf))
        assert top1_accuracy(scores, sets, y, tau) == pytest.approx(best)


def test_threshold_cannot_cut_inside_a_run_of_tied_scores():
    # A cut between the two sets scored 2 would count 1/3 + ... but cannot be realized:
    # the best realizable τ predicts every set negative (2/3).
    tau = choose_threshold([2.0, 2.0, 3.0], [0, 1, 2], [-1, 1, -1])
    assert tau >= 3.0
    assert top1_accuracy([2.0, 2.0, 3.0], [0, 1, 2], [-1, 1, -1], tau) == pytest.approx(2 / 3)


def test_threshold_maximizes_top1_with_tied_scores(rng):
    for _ in range(200):
        n = int(rng.integers(1, 40))
        scores = rng.integers(0, 4, n) / 3  # few distinct values: vote fractions tie
        sets, y = rng.integers(0, 10, n), rng.choice([-1, 1], n)
        tau = choose_threshold(scores, sets, y)
        best = max(top1_accuracy(scores, sets, y, t) for t in np.append(scores, -np.inf))
        assert top1_accuracy(scores, sets, y, tau) == pytest.approx(best)


def test_folds_keep_each_object_whole():
    objects = np.array(["a", "a", "b", "c", "c", "c", "d", "e"])
    folds = object_folds(objects, 3, seed=0)
    for name in np.unique(objects):
        assert len(set(folds[objects == name])) == 1
    assert set(folds) == {0, 1, 2}


def test_forest_learns_a_probe_visible_pattern(rng):
    x = rng.random((200, 3, 8, 8)).astype(np.float16)
    y = np.where(rng.random(200) < 0.5, 1, -1)
    x[y > 0, 0] = 1.0  # positives: a full surface channel
    forest = ProbeForest(8, probes=10, trees=20, max_depth=None, min_samples_leaf=1, seed=0)
    scores = forest.fit(x[:150], y[:150]).score(x[150:])
    assert ((scores > 0.5) == (y[150:] > 0)).mean() > 0.95


def test_table5_cells_mean_spread_and_na():
    results = pd.DataFrame([
        {"method": m, "group": "bottles", "standoff": 0, "seed": s, "top1": v}
        for m, s, v in [("forest", 0, 0.8), ("forest", 1, 0.6), ("cnn", 0, 0.7),
                        ("ranking", 0, 0.9)]])
    stats = pd.DataFrame({"group": ["bottles", "small"], "split": ["test", "test"],
                          "data_ratio": [0.13, 0.2], "data_ratio_standoff1": [0.1, 0.2]})
    frame = table5(results, stats, standoff=0)
    assert list(frame.index) == ["data ratio", "Forest", "CNN", "OURS"]
    assert list(frame.columns) == ["Bottles", "Small", "Medium", "Large"]
    assert frame.loc["Forest", "Bottles"] == "0.70 ± 0.14"
    assert frame.loc["OURS", "Bottles"] == "0.90"
    assert frame.loc["data ratio", "Small"] == "0.20"
    assert frame.loc["CNN", "Medium"] == "n/a" and frame.loc["data ratio", "Large"] == "n/a"
    assert "| **OURS** | 0.90 | n/a | n/a | n/a |" in markdown(frame, "t")
