"""Bootstrap intervals over test objects (the sets of one object are not independent: an
object is resampled with all its sets) and over all configured seeds; with partitions
(split.repeats), over the partitions too, drawn independently of the objects
(repeat_weights), so the interval also covers the training objects' effect on a model.
fold_object_weights (folds, then their objects) is kept for the calibration benchmark, which
shows it miscalibrated (topgrasp.calibration).

A metric is a mean over sets. For one method, each seed's per-set values are summed per
object; a resample draws the objects with replacement (multinomial counts, the same draws for
every method of a group, so differences between methods are paired), the metric of a
resample is the set-weighted mean of the drawn objects, and the seeds' metrics are averaged."""

import numpy as np
import pandas as pd


def object_weights(objects: int, samples: int, seed: int) -> np.ndarray:
    """(samples, objects) counts: row b says how often resample b draws each object."""
    if objects == 0:
        return np.zeros((samples, 0))
    rng = np.random.default_rng(seed)
    return rng.multinomial(objects, np.full(objects, 1 / objects), size=samples)


def fold_object_weights(object_fold: np.ndarray, samples: int, seed: int) -> np.ndarray:
    """(samples, objects) counts of a two-level resample: the folds drawn with replacement,
    then, for each draw of a fold, its objects drawn anew with replacement. `object_fold`:
    each object's fold. With one fold, exactly object_weights."""
    folds = np.unique(object_fold)
    if len(folds) <= 1:
        return object_weights(len(object_fold), samples, seed)
    rng = np.random.default_rng(seed)
    fold_draws = rng.multinomial(len(folds), np.full(len(folds), 1 / len(folds)), size=samples)
    weights = np.zeros((samples, len(object_fold)))
    for column, fold in enumerate(folds):
        members = np.flatnonzero(object_fold == fold)
        for draw in range(fold_draws[:, column].max()):
            drawn = fold_draws[:, column] > draw  # the resamples drawing this fold again
            counts = rng.multinomial(len(members), np.full(len(members), 1 / len(members)),
                                     size=samples)
            weights[np.ix_(drawn, members)] += counts[drawn]
    return weights


def repeat_weights(objects: int, repeats: int, samples: int, seed: int):
    """(object counts (samples, objects), partition counts (samples, repeats)): objects and
    partitions (split.repeats) drawn independently, each with replacement, so the interval
    covers the objects' variance and the partitions', the training objects' effect on a model
    (docs/learning.md, topgrasp.calibration). The objects' counts are object_weights' own;
    with one partition it counts once in every resample (objects alone)."""
    weights = object_weights(objects, samples, seed)
    if repeats <= 1:
        return weights, np.ones((samples, max(repeats, 1)))
    rng = np.random.default_rng([seed, repeats])
    return weights, rng.multinomial(repeats, np.full(repeats, 1 / repeats), size=samples)


def seed_mean(sets: pd.DataFrame, column: str, objects: np.ndarray, weights):
    """The mean over seeds of the per-set mean of `column` (sets where it is NaN left out):
    (value on the sample itself, value on each resample). `objects` sorted, `weights` from
    object_weights, or repeat_weights' pair with the partitions in `sets`' column `repeat`:
    each partition's mean, then their mean over the resample's drawn partitions."""
    object_counts, repeat_counts = weights if isinstance(weights, tuple) else (weights, None)
    points, resampled = [], []
    for _, one in sets.groupby("seed", sort=True):
        each = {}
        for repeat, part in partitions(one):
            values = part[column].to_numpy(float)
            known = ~np.isnan(values)
            index = np.searchsorted(objects, part["object"].to_numpy())[known]
            sums = np.bincount(index, values[known], minlength=len(objects))
            counts = np.bincount(index, minlength=len(objects)).astype(float)
            with np.errstate(invalid="ignore", divide="ignore"):
                each[repeat] = sums.sum() / counts.sum(), (object_counts @ sums) / (
                    object_counts @ counts)
        point, again = over_partitions(each, repeat_counts)
        points.append(point)
        resampled.append(again)
    return float(np.mean(points)), np.mean(resampled, axis=0)


def partitions(sets: pd.DataFrame):
    """(partition, its rows) of `sets`: by its column `repeat`, else all of them as one."""
    return sets.groupby("repeat", sort=True) if "repeat" in sets else [(0, sets)]


def over_partitions(each: dict, repeat_counts) -> tuple[float, np.ndarray]:
    """The mean of the partitions' (value, resampled) of `each` (partition -> pair): plain on
    the sample, weighted by how often each resample draws the partition (repeat_weights'
    counts, whose column r is partition r) on the resamples."""
    repeats = sorted(each)
    point = float(np.mean([each[r][0] for r in repeats]))
    if repeat_counts is None or len(repeats) == 1:
        return point, np.mean([each[r][1] for r in repeats], axis=0)
    counts = repeat_counts[:, repeats]
    with np.errstate(invalid="ignore"):
        again = sum(counts[:, k] * each[r][1] for k, r in enumerate(repeats))
    return point, again / counts.sum(axis=1)


def percentile_interval(samples: np.ndarray, confidence: float) -> tuple[float, float]:
    """The central `confidence` interval of the finite samples (NaN, NaN without any)."""
    finite = samples[np.isfinite(samples)]
    if len(finite) == 0:
        return float("nan"), float("nan")
    tail = 50 * (1 - confidence)
    low, high = np.percentile(finite, [tail, 100 - tail])
    return float(low), float(high)


def resampled_auroc(scores: np.ndarray, objects: np.ndarray, positive: np.ndarray,
                    negative: np.ndarray, weights: np.ndarray):
    """The AUROC of `scores` between the `positive` and the `negative` rows (ties count one
    half), and on each resample of object_weights, where a row counts as often as its object
    (`objects`: each row's index into the weights' columns) is drawn: (value, resampled).
    NaN where a class is empty.

    The comparisons are summed per pair of objects first, so a resample costs O(objects²)."""
    n_objects = weights.shape[1]
    pos, neg = np.flatnonzero(positive), np.flatnonzero(negative)
    wins = (np.sign(scores[pos][:, None] - scores[neg][None, :]) + 1) / 2  # 1, ½ on ties, 0
    by_object = np.zeros((n_objects, n_objects))
    np.add.at(by_object, (objects[pos][:, None], objects[neg][None, :]), wins)
    pos_count = np.bincount(objects[pos], minlength=n_objects).astype(float)
    neg_count = np.bincount(objects[neg], minlength=n_objects).astype(float)
    all_drawn = np.ones((1, n_objects))
    with np.errstate(invalid="ignore", divide="ignore"):
        value, again = (np.einsum("bi,ij,bj->b", w, by_object, w)
                        / ((w @ pos_count) * (w @ neg_count)) for w in (all_drawn, weights))
    return float(value[0]), again
