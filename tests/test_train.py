"""The training job's input with folds (split.folds): a fold trains on every other fold's
objects, chooses τ among them and scores its own."""

import numpy as np
from helpers import hand_made_results, part_files

from topgrasp import methods
from topgrasp.dataset import fold_parts
from topgrasp.evaluate import score_file_sets
from topgrasp.train import Split, train_and_score

FOLDS = 3
SPLIT = {f"obj{i}": f"fold{i % FOLDS}" for i in range(9)}


def fold_split(results, fold: int, which: str, standoff=0) -> Split:
    """The Split a fold's job reads (common.smk's fold_files)."""
    train, test = fold_parts(fold, FOLDS)
    names = train if which == "train" else [test]
    chosen = [f"small_{name}" for name in names]
    pick = [p for p in part_files(results, "npy", FOLDS) if p.split("/")[-1][:-4] in chosen]
    return Split(pick, [p[:-4] + ".parquet" for p in pick], standoff)


def test_a_fold_trains_and_chooses_tau_without_its_test_objects(tmp_path, config):
    results = hand_made_results(tmp_path / "results", SPLIT, config, folds=FOLDS, seed=1)
    training = {**config["training"], "forest": {**config["training"]["forest"],
                                                 "trees": 5}}
    scored = set()
    for fold in range(FOLDS):
        own = {name for name, part in SPLIT.items() if part == f"fold{fold}"}
        train, test = fold_split(results, fold, "train"), fold_split(results, fold, "test")
        assert set(test.objects) == own and not own & set(train.objects)
        assert len(train) == 4 * (len(SPLIT) - len(own))  # every other fold's rows, once
        result = train_and_score(methods.get("forest"), "small", 0, 0, train, test, training,
                                 "cpu", fold=fold)
        scores = result.scores
        assert (scores["fold"] == fold).all() and result.metrics["fold"] == fold
        # τ (score_file_sets) comes from the training rows: none is of the fold's objects.
        assert not own & set(scores.loc[scores["split"] == "train", "object"])
        assert set(scores.loc[scores["split"] == "test", "object"]) == own
        sets = score_file_sets(scores, max_k=1)
        assert np.isclose(sets["tau"].iloc[0], result.metrics["tau"])
        scored |= set(sets.loc[sets["split"] == "test", "object"])
    assert scored == set(SPLIT)  # every object scored once, by the model that never saw it
