"""`lambdarank`: a gradient-boosted ranker, LightGBM's LGBMRanker(objective="lambdarank"), on
the forest's kind of features (random probe cells of each channel, `lambdarank.probes` of
them), one query per hypothesis set, relevance 1 for a positive and 0 for a negative,
truncated at the top (`lambdarank_truncation_level`, NDCG@1). A set without a positive gives
LambdaRank no pair to order; its hypotheses still shape the trees' splits.

Model file payload: JSON of the probe cells and LightGBM's own text model (no pickle)."""

import json

import numpy as np

from topgrasp.methods import Method, ModelKind
from topgrasp.methods.forest import log_probe_cells, probe_cells, probe_features


class ProbeRanker:
    """Probe cells and a trained LightGBM booster; its score is the booster's raw score."""

    def __init__(self, cells: np.ndarray, booster):
        self.cells, self.booster = np.asarray(cells), booster

    def score(self, x) -> np.ndarray:
        if len(x) == 0:
            return np.zeros(0)
        return self.booster.predict(probe_features(x, self.cells))


def ranker_input(data, cells: np.ndarray):
    """Features, relevance and query sizes for LightGBM, whose queries must be contiguous:
    the rows sorted by set (stably), and each set's size in that order."""
    order = np.argsort(data.set_id, kind="stable")
    features = probe_features(np.asarray(data.x)[order], cells)
    relevance = (np.asarray(data.y)[order] > 0).astype(np.int64)
    groups = np.bincount(np.asarray(data.set_id)[order])
    return features, relevance, groups[groups > 0]


def fit(data, training: dict, seed: int, device=None, log=None):
    import lightgbm

    settings = training["lambdarank"]
    cells = probe_cells(data.x.shape[-1], settings["probes"], seed)
    features, relevance, groups = ranker_input(data, cells)
    ranker = lightgbm.LGBMRanker(
        objective="lambdarank", n_estimators=settings["rounds"], num_leaves=settings["leaves"],
        learning_rate=settings["learning_rate"],
        min_child_samples=settings["min_child_samples"],
        lambdarank_truncation_level=settings["truncation_level"], random_state=seed,
        n_jobs=training["threads"], deterministic=True, force_row_wise=True, verbose=-1)
    ranker.fit(features, relevance, group=groups, eval_at=[1])
    return ProbeRanker(cells, ranker.booster_), {}


def save(model: ProbeRanker) -> bytes:
    return json.dumps({"cells": model.cells.tolist(),
                       "booster": model.booster.model_to_string()}).encode()


def load(payload: bytes, info: dict) -> ProbeRanker:
    import lightgbm

    content = json.loads(payload)
    return ProbeRanker(np.array(content["cells"]), lightgbm.Booster(model_str=content["booster"]))


def log_model(model: ProbeRanker, example) -> None:
    """LightGBM's booster as an MLflow model, its probe cells as an artifact; requirements
    given, not inferred."""
    import lightgbm
    import mlflow.lightgbm

    from topgrasp.tracking import retry_locked

    retry_locked(mlflow.lightgbm.log_model, model.booster, name="model",
                 pip_requirements=[f"lightgbm=={lightgbm.__version__}"])
    log_probe_cells(model.cells)


KIND = ModelKind("lightgbm", save, load, lambda model, x, device: model.score(x), log_model)
METHOD = Method(name="lambdarank", label="LambdaRank", config=("lambdarank",), fit=fit,
                kind=KIND)
