"""The random decision forest baseline (paper Sec. VI-B): randomly sampled probes of each
template channel, stacked into one feature vector, classified by scikit-learn's forest."""

import numpy as np
from sklearn.ensemble import RandomForestClassifier


class ProbeForest:
    """`probes` random cells per channel (the same cells for every template), a forest on them;
    its score is the forest's probability of the positive class."""

    def __init__(self, size: int, probes: int, trees: int, max_depth, min_samples_leaf: int,
                 seed: int):
        rng = np.random.default_rng(seed)
        self.cells = rng.choice(size * size, size=min(probes, size * size), replace=False)
        self.forest = RandomForestClassifier(n_estimators=trees, max_depth=max_depth,
                                             min_samples_leaf=min_samples_leaf, n_jobs=1,
                                             random_state=seed)

    @classmethod
    def from_parts(cls, cells: np.ndarray, forest: RandomForestClassifier) -> "ProbeForest":
        """A trained forest from its probe cells and scikit-learn forest (a model file)."""
        model = object.__new__(cls)
        model.cells, model.forest = np.asarray(cells), forest
        return model

    def features(self, x) -> np.ndarray:
        flat = np.asarray(x).reshape(len(x), x.shape[1], -1)
        return flat[:, :, self.cells].reshape(len(x), -1).astype(np.float32)

    def fit(self, x, y) -> "ProbeForest":
        self.forest.fit(self.features(x), np.asarray(y) > 0)
        return self

    def score(self, x) -> np.ndarray:
        if len(x) == 0:
            return np.zeros(0)
        probability = self.forest.predict_proba(self.features(x))
        positive = list(self.forest.classes_).index(True) if True in self.forest.classes_ else None
        return probability[:, positive] if positive is not None else np.zeros(len(x))
