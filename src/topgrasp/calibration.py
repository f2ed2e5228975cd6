"""How often each interval method covers a known difference: simulated studies of this
project's shape (benchmarks/bench_calibration.py prints the table, tests/test_calibration.py
holds the headline method to it).

A simulated group has `objects` objects and `repeats` partitions of them into `folds` folds
(each object a test object once per partition). Two paired methods are scored on every test
object; the per-object difference of a partition's model is

    y[i, r] = difference + d[i] + s[r, fold of i in r] + e[i, r]

d: the object's own effect (the same whichever model scores it), s: the effect of the
training objects on the fold's model (a shift of all its test objects), e: the rest of what
a different model makes of the same object. The estimate of every method is the mean of y
over objects (and partitions); its interval should cover `difference` at the nominal rate.
What no simulation here covers: the training objects' shared effect on every model (the
sample of objects as a whole), which no re-partition of the same objects can see."""

from dataclasses import dataclass

import numpy as np
from scipy import stats

from topgrasp import intervals


@dataclass(frozen=True)
class Scenario:
    name: str
    difference: float  # the true difference
    sd_object: float = 0.18  # d
    sd_fold: float = 0.0  # s, per (partition, fold) model
    sd_model: float = 0.08  # e; sqrt(0.18² + 0.08²) ≈ 0.20 per object, as the study's


# The study's shape: per-object SD of OURS − CNN in top-1 about 0.2 (0.15–0.25 by group),
# and a fold effect the size its per-fold spread allows (SD 0.04).
SCENARIOS = (
    Scenario("no fold effect, Δ = 0", 0.0),
    Scenario("no fold effect, Δ = +0.10", 0.10),
    Scenario("no fold effect, small objects' SD, Δ = 0", 0.0, sd_object=0.13, sd_model=0.06),
    Scenario("fold effect SD 0.04, Δ = 0", 0.0, sd_fold=0.04),
    Scenario("fold effect SD 0.04, Δ = −0.10", -0.10, sd_fold=0.04),
    Scenario("fold effect SD 0.04, large objects' SD, Δ = 0", 0.0, sd_object=0.23,
             sd_model=0.1, sd_fold=0.04),
)


def assign_folds(objects: int, folds: int, repeats: int, rng) -> np.ndarray:
    """(objects, repeats): each object's fold in each partition (a permutation dealt
    round-robin, so folds differ by at most one object)."""
    return np.stack([rng.permutation(objects) % folds for _ in range(repeats)], axis=1)


def simulate_group(scenario: Scenario, objects: int, folds: int, repeats: int, rng):
    """(y, fold): the per-object differences and folds, each (objects, repeats). Each method's
    value shares the object's level, which the pairing cancels."""
    fold = assign_folds(objects, folds, repeats, rng)
    level = rng.normal(0.7, 0.1, objects)[:, None]  # both methods' common object level
    shift = rng.normal(0, scenario.sd_fold, (repeats, folds))
    ours = (level + scenario.difference + rng.normal(0, scenario.sd_object, (objects, 1))
            + shift[np.arange(repeats)[None, :], fold]
            + rng.normal(0, scenario.sd_model, (objects, repeats)))
    return ours - level, fold


def objects_only(y, fold, samples, seed, confidence):
    """Objects with replacement (intervals.object_weights), on the first partition alone."""
    return _bootstrap(intervals.object_weights(len(y), samples, seed) @ y[:, 0] / len(y),
                      confidence)


def folds_then_objects(y, fold, samples, seed, confidence):
    """Folds, then each drawn fold's objects (intervals.fold_object_weights), first partition."""
    weights = intervals.fold_object_weights(fold[:, 0], samples, seed)
    return _bootstrap(weights @ y[:, 0] / weights.sum(axis=1), confidence)


def objects_of_repeat_means(y, fold, samples, seed, confidence):
    """Objects with replacement, each object's mean over the partitions."""
    return _bootstrap(intervals.object_weights(len(y), samples, seed) @ y.mean(axis=1) / len(y),
                      confidence)


def objects_and_repeats(y, fold, samples, seed, confidence):
    """Objects and partitions drawn independently, each with replacement
    (intervals.repeat_weights): a resample's estimate is the mean over the drawn partitions
    of the mean over the drawn objects."""
    objects, repeats = intervals.repeat_weights(y.shape[0], y.shape[1], samples, seed)
    return _bootstrap(np.einsum("bi,ir,br->b", objects, y, repeats) / y.size, confidence)


def corrected_t(y, fold, samples, seed, confidence):
    """Nadeau and Bengio's corrected resampled t over the partitions' folds (Bouckaert and
    Frank's repeated k-fold form): the k·R fold means, their variance inflated by
    n_test / n_train for the overlap of the training sets, t on k·R − 1 degrees of freedom."""
    folds = int(fold.max()) + 1
    means = np.array([y[fold[:, r] == f, r].mean() for r in range(y.shape[1])
                      for f in range(folds)])
    correction = 1 / len(means) + 1 / (folds - 1)  # n_test / n_train = 1 / (k − 1)
    half = stats.t.ppf(0.5 + confidence / 2, len(means) - 1) * np.sqrt(
        correction * means.var(ddof=1))
    return y.mean() - half, y.mean() + half


def _bootstrap(resampled, confidence):
    return intervals.percentile_interval(resampled, confidence)


# name -> (interval function, whether it uses every partition)
METHODS = {
    "objects (1 partition)": (objects_only, False),
    "folds, then objects (1 partition)": (folds_then_objects, False),
    "objects, per-object mean over R partitions": (objects_of_repeat_means, True),
    "objects × partitions (R partitions)": (objects_and_repeats, True),
    "corrected resampled t (R partitions)": (corrected_t, True),
}
# The one that held nominal coverage in every scenario with the least width (docs/learning.md).
HEADLINE = "objects × partitions (R partitions)"


def coverage(scenario: Scenario, methods=tuple(METHODS), studies: int = 300, groups: int = 4,
             objects: int = 40, folds: int = 3, repeats: int = 5, samples: int = 1000,
             confidence: float = 0.95, seed: int = 0) -> dict:
    """Per method: (coverage, mean width) over `studies` × `groups` simulated groups."""
    rng = np.random.default_rng([seed, int(1e4 * scenario.difference) % 2**16,
                                 int(1e4 * scenario.sd_fold), int(1e4 * scenario.sd_object)])
    hits = {m: [] for m in methods}
    widths = {m: [] for m in methods}
    for n in range(studies * groups):
        y, fold = simulate_group(scenario, objects, folds, repeats, rng)
        for name in methods:
            low, high = METHODS[name][0](y, fold, samples, n, confidence)
            hits[name].append(low <= scenario.difference <= high)
            widths[name].append(high - low)
    return {m: (float(np.mean(hits[m])), float(np.mean(widths[m]))) for m in methods}


def monte_carlo_error(rate: float, intervals_counted: int) -> float:
    """The standard error of a coverage estimated from that many intervals."""
    return float(np.sqrt(rate * (1 - rate) / intervals_counted))
