"""Bootstrap intervals over test objects (the sets of one object are not independent: an
object is resampled with all its sets) and over all configured seeds.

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


def seed_mean(sets: pd.DataFrame, column: str, objects: np.ndarray, weights: np.ndarray):
    """The mean over seeds of the per-set mean of `column` (sets where it is NaN left out):
    (value on the sample itself, value on each resample). `objects` sorted, `weights` from
    object_weights."""
    points, resampled = [], []
    for _, one in sets.groupby("seed", sort=True):
        values = one[column].to_numpy(float)
        known = ~np.isnan(values)
        index = np.searchsorted(objects, one["object"].to_numpy())[known]
        sums = np.bincount(index, values[known], minlength=len(objects))
        counts = np.bincount(index, minlength=len(objects)).astype(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            points.append(sums.sum() / counts.sum())
            resampled.append((weights @ sums) / (weights @ counts))
    return float(np.mean(points)), np.mean(resampled, axis=0)


def percentile_interval(samples: np.ndarray, confidence: float) -> tuple[float, float]:
    """The central `confidence` interval of the finite samples (NaN, NaN without any)."""
    finite = samples[np.isfinite(samples)]
    if len(finite) == 0:
        return float("nan"), float("nan")
    tail = 50 * (1 - confidence)
    low, high = np.percentile(finite, [tail, 100 - tail])
    return float(low), float(high)
