"""The training job's input: with folds (split.folds) a fold trains on every other fold's
objects, chooses τ among them and scores its own; label flips (training.label_flips) touch
the training labels only."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
from helpers import hand_made_results, part_files

from topgrasp import cli, methods
from topgrasp.dataset import flipped_rows, fold_parts
from topgrasp.evaluate import score_file_sets
from topgrasp.train import DATA_SETTINGS, JOB_SETTINGS, Split, train_and_score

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


def many_rows(objects=4, views=5, grasps=30) -> pd.DataFrame:
    """Training rows as a Split holds them: every grasp of every object at every view."""
    return pd.DataFrame([{"object": f"obj{o}", "set": f"obj{o}/{v}", "grasp_id": g}
                         for o in range(objects) for v in range(views) for g in range(grasps)])


def test_label_flips_are_seeded_nested_and_per_template_or_per_grasp():
    rows = many_rows()
    flipped = flipped_rows(rows, 0.2, "template", seed=0)
    assert 0.15 < flipped.mean() < 0.25
    assert np.array_equal(flipped, flipped_rows(rows, 0.2, "template", seed=0))
    assert not np.array_equal(flipped, flipped_rows(rows, 0.2, "template", seed=1))
    assert (flipped_rows(rows, 0.1, "template", seed=0) <= flipped).all()  # a subset
    assert not flipped_rows(rows, 0.0, "template", seed=0).any()
    # Per template, a grasp's views flip on their own; per grasp, all together.
    by_grasp = pd.Series(flipped).groupby([rows["object"], rows["grasp_id"]]).nunique()
    assert (by_grasp == 2).any()
    together = flipped_rows(rows, 0.2, "grasp", seed=0)
    assert (pd.Series(together).groupby([rows["object"], rows["grasp_id"]]).nunique() == 1).all()
    assert 0.1 < together.mean() < 0.3
    # A row's flip does not depend on which other rows the input holds (another fold's).
    assert np.array_equal(flipped_rows(rows.iloc[::3], 0.2, "template", seed=0), flipped[::3])


def test_the_train_stage_flips_training_labels_only_and_records_them(tmp_path, config):
    split = {f"obj{i}": "test" if i < 3 else "train" for i in range(12)}
    results = hand_made_results(tmp_path / "results", split, config)
    training = {**{k: config["training"][k] for k in JOB_SETTINGS},
                "forest": {**config["training"]["forest"], "trees": 5},
                "label_flips": {"rate": 0.3, "unit": "template"}}
    stage = json.dumps({"seed": 0, "training": training,
                        **{key: config[key] for key in DATA_SETTINGS}})
    out = {name: str(tmp_path / name) for name in
           ("model.model", "metrics.json", "history.npz", "scores.parquet")}
    data = results / "dataset"
    cli.main(["train", "--config", stage,
              "--train-templates", str(data / "small_train.npy"),
              "--train-index", str(data / "small_train.parquet"),
              "--test-templates", str(data / "small_test.npy"),
              "--test-index", str(data / "small_test.parquet"),
              "--model", out["model.model"], "--metrics", out["metrics.json"],
              "--history", out["history.npz"], "--scores", out["scores.parquet"],
              "--method", "forest", "--group", "small", "--standoff", "0", "--seed", "0"])
    scores = pd.read_parquet(out["scores.parquet"])
    for part in ("train", "test"):
        index = pd.read_parquet(data / f"small_{part}.parquet")
        mine = scores[scores["split"] == part]
        assert mine["set"].tolist() == index["set"].tolist()
        original = index["y0"].to_numpy()
        expected = np.where(mine["flipped"], -original, original)
        assert mine["y"].tolist() == expected.tolist()
    test = scores[scores["split"] == "test"]
    assert not test["flipped"].any()  # the test labels are never touched
    train = scores[scores["split"] == "train"]
    assert train["flipped"].any()
    assert json.loads(Path(out["metrics.json"]).read_text())["flipped_labels"] == \
        int(train["flipped"].sum())
