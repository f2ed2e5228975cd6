"""`forest`: the random decision forest baseline (paper Sec. VI-B): randomly sampled probes of
each template channel, stacked into one feature vector, classified by scikit-learn's forest.

Model file payload: skops (no pickle) of the probe cells and the scikit-learn forest; loading
trusts exactly one type beyond skops' defaults (scikit-learn's tree node storage)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from topgrasp.methods import Method, ModelKind

if TYPE_CHECKING:
    from sklearn.ensemble import RandomForestClassifier

TRUSTED_TYPES = ["sklearn.tree._tree.Tree"]


def probe_cells(size: int, probes: int, seed: int) -> np.ndarray:
    """`probes` distinct random cells of a size×size template (the same for every channel)."""
    rng = np.random.default_rng(seed)
    return rng.choice(size * size, size=min(probes, size * size), replace=False)


def probe_features(x, cells: np.ndarray) -> np.ndarray:
    """The probed cells of every channel of templates x (N,3,H,W), as (N, 3·cells) float32."""
    flat = np.asarray(x).reshape(len(x), x.shape[1], -1)
    return flat[:, :, cells].reshape(len(x), -1).astype(np.float32)


class ProbeForest:
    """`probes` random cells per channel (the same cells for every template), a forest on them;
    its score is the forest's probability of the positive class."""

    def __init__(self, size: int, probes: int, trees: int, max_depth, min_samples_leaf: int,
                 seed: int):
        from sklearn.ensemble import RandomForestClassifier  # here: the registry stays light

        self.cells = probe_cells(size, probes, seed)
        self.forest = RandomForestClassifier(n_estimators=trees, max_depth=max_depth,
                                             min_samples_leaf=min_samples_leaf, n_jobs=1,
                                             random_state=seed)

    @classmethod
    def from_parts(cls, cells: np.ndarray, forest: RandomForestClassifier) -> ProbeForest:
        """A trained forest from its probe cells and scikit-learn forest (a model file)."""
        model = object.__new__(cls)
        model.cells, model.forest = np.asarray(cells), forest
        return model

    def features(self, x) -> np.ndarray:
        return probe_features(x, self.cells)

    def fit(self, x, y) -> ProbeForest:
        self.forest.fit(self.features(x), np.asarray(y) > 0)
        return self

    def score(self, x) -> np.ndarray:
        if len(x) == 0:
            return np.zeros(0)
        probability = self.forest.predict_proba(self.features(x))
        positive = list(self.forest.classes_).index(True) if True in self.forest.classes_ else None
        return probability[:, positive] if positive is not None else np.zeros(len(x))


def fit(data, training: dict, seed: int, device=None, log=None):
    settings = training["forest"]
    forest = ProbeForest(data.x.shape[-1], settings["probes"], settings["trees"],
                         settings["max_depth"], settings["min_samples_leaf"], seed)
    return forest.fit(np.asarray(data.x), data.y), {}


def save(model: ProbeForest) -> bytes:
    import skops.io

    return skops.io.dumps({"cells": model.cells, "forest": model.forest})


def load(payload: bytes, info: dict) -> ProbeForest:
    import skops.io

    untrusted = set(skops.io.get_untrusted_types(data=payload)) - set(TRUSTED_TYPES)
    if untrusted:
        raise ValueError(f"it holds types we do not load: {sorted(untrusted)}")
    content = skops.io.loads(payload, trusted=TRUSTED_TYPES)
    return ProbeForest.from_parts(content["cells"], content["forest"])


def log_model(model: ProbeForest, example) -> None:
    """scikit-learn's forest as an MLflow model (skops), its probe cells as an artifact.
    Requirements are given, not inferred, so logging stays fast and offline."""
    import mlflow.sklearn
    import sklearn

    from topgrasp.tracking import retry_locked

    retry_locked(mlflow.sklearn.log_model, model.forest, name="model",
                 serialization_format="skops", skops_trusted_types=TRUSTED_TYPES,
                 pip_requirements=[f"scikit-learn=={sklearn.__version__}"])
    log_probe_cells(model.cells)


def log_probe_cells(cells: np.ndarray) -> None:
    """A probe model's cells beside its MLflow model, which cannot hold them."""
    import mlflow

    from topgrasp.tracking import retry_locked

    retry_locked(mlflow.log_dict, {"cells": cells.tolist()}, "probe_cells.json")


KIND = ModelKind("forest", save, load, lambda model, x, device: model.score(x), log_model)
# Its score is the forest's probability of the positive class: 0.5 is where predict() cuts.
METHOD = Method(name="forest", label="Forest", config=("forest",), fit=fit, kind=KIND,
                natural_threshold=0.5)
