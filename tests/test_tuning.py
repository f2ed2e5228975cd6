"""Equal tuning (training.tune): the grid's candidates, and a job choosing among them by its
cross-validated top-1 on the training objects alone."""

import numpy as np
import pandas as pd
import pytest

from topgrasp import methods, tuning
from topgrasp.synthetic import synthetic_sets
from topgrasp.train import Split, out_of_fold_scores, train_and_score


def test_a_grid_is_every_combination_in_order():
    forest = methods.get("forest")
    grid = {"forest": {"trees": [10, 50], "max_depth": [None, 4]}}
    overrides = tuning.candidates(forest, grid)
    assert overrides == [{"forest": {"trees": 10, "max_depth": None}},
                         {"forest": {"trees": 10, "max_depth": 4}},
                         {"forest": {"trees": 50, "max_depth": None}},
                         {"forest": {"trees": 50, "max_depth": 4}}]
    assert tuning.candidates(forest, None) == [{}]
    assert tuning.label(overrides[1]) == "forest.trees=10,forest.max_depth=4"
    applied = tuning.apply({"forest": {"trees": 100, "probes": 7}, "seeds": [0]}, overrides[3])
    assert applied == {"forest": {"trees": 50, "probes": 7, "max_depth": 4}, "seeds": [0]}
    with pytest.raises(ValueError, match="not config blocks of forest"):
        tuning.candidates(forest, {"classifier": {"lr": [0.1]}})


def split_of(tmp_path, name, seed):
    """Known-answer sets as a train.Split, the sets spread over six objects."""
    x, set_id, y = synthetic_sets(30, 8, size=8, seed=seed)
    np.save(tmp_path / f"{name}.npy", x.astype(np.float16))
    pd.DataFrame({"object": [f"object_{s % 6}" for s in set_id], "set": set_id,
                  "grasp_id_0": np.arange(len(y)), "y0": y, "p0": (y > 0).astype(float)}
                 ).to_parquet(tmp_path / f"{name}.parquet")
    return Split(tmp_path / f"{name}.npy", tmp_path / f"{name}.parquet", 0)


def test_the_job_keeps_the_candidate_of_best_cross_validated_top1(tmp_path, config):
    train, test = split_of(tmp_path, "train", 0), split_of(tmp_path, "test", 1)
    forest = methods.get("forest")
    grid = {"forest": {"trees": [1, 40], "max_depth": [1, None]}}
    training = {**config["training"], "threads": 1, "tune": {"forest": grid}}
    result = train_and_score(forest, "small", 0, 0, train, test, training, None)
    tried = result.candidates
    assert [t["candidate"] for t in tried] == [tuning.label(o)
                                               for o in tuning.candidates(forest, grid)]
    best = max(tried, key=lambda t: t["cv_top1"])
    assert result.metrics["tuned"] == best["candidate"]
    assert result.metrics["cv_top1"] == best["cv_top1"]
    assert min(t["cv_top1"] for t in tried) < best["cv_top1"]  # the grid mattered
    # The kept training scores are the chosen candidate's out-of-fold scores.
    chosen = result.settings
    assert tuning.label({"forest": {k: chosen["forest"][k] for k in ("trees", "max_depth")}}) \
        == best["candidate"]
    oof, _ = out_of_fold_scores(forest, train, chosen, 0, None)
    kept = result.scores[result.scores["split"] == "train"]
    np.testing.assert_allclose(kept["score"].to_numpy(), oof)
    untuned = train_and_score(forest, "small", 0, 0, train, test,
                              {**training, "tune": None}, None)
    assert "tuned" not in untuned.metrics and untuned.candidates == []
