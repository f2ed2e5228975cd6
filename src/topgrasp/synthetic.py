"""Hypothesis sets with a known answer (paper Fig. 1a and 2), for tests and benchmarks: top-1
ranking can be right in every set while a classifier cannot."""

import numpy as np


def synthetic_sets(n_sets: int, per_set: int, size: int = 8, confusable: int = 3,
                   cross_noise: float = 0.0,
                   seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hypothesis sets where top-1 ranking is easy and classification is not.

    Three kinds of sets, by set id modulo 3 (every set but kind 1 has an *easy* positive, a
    bright cross in channel 0 at a random place, a pattern no negative has, drawn on a clean
    channel or, with `cross_noise` up to 1, on that share of the plain negatives' noise):
    - 0 (I+-): the easy positive, `confusable` positives showing a confusable image, negatives;
    - 1 (I-, negatives only): one negative showing a confusable image, plain negatives;
    - 2 (I+-): the easy positive and plain negatives.
    Confusable images are two fixed images (the same in every call, whatever the seed), so
    identical pixels carry both labels, positive in confusable / (confusable + 1) of their
    occurrences. Plain negatives are noise with a bar in channel 2. Rows are shuffled, so the
    rows of a set are not contiguous.

    A classifier scores confusable images near that share (0.75 by default), above the 0.5
    threshold, so it calls the top-1 of every kind-1 set positive (paper Fig. 1a); a ranking
    model may leave the confusable positives low (paper Fig. 2), since every set with a
    positive has an easy one, and can be right in every set. Kind 2 lets easy positives be
    the best of their set from the start. Returns x (N, 3, size, size) float32, set_id (N,),
    y (N,) with N = n_sets · per_set."""
    if per_set < confusable + 2:
        raise ValueError("per_set must hold the easy positive, the confusables and a negative")
    rng = np.random.default_rng(seed)
    fixed = np.random.default_rng(12345)  # confusable images: the same in train and test
    pool = fixed.uniform(0.0, 1.0, size=(2, 3, size, size)).astype(np.float32)
    pool[:, 1, size // 4:size // 2, size // 4:size // 2] = 1.0

    n = n_sets * per_set
    x = rng.uniform(0.0, 0.4, size=(n, 3, size, size)).astype(np.float32)  # plain negatives
    x[np.arange(n), 2, rng.integers(0, size, size=n), :] = 1.0
    set_id = np.repeat(np.arange(n_sets), per_set)
    y = -np.ones(n, dtype=np.int64)
    first = np.arange(n_sets) * per_set  # each set's first row, before the shuffle
    kind = np.arange(n_sets) % 3
    # Easy positives: the first row of kinds 0 and 2, a cross in channel 0.
    easy = first[kind != 1]
    r, c = rng.integers(1, size - 1, size=(2, len(easy)))
    x[easy, 0] *= cross_noise
    x[easy, 0, r, :] = 1.0
    x[easy, 0, :, c] = 1.0
    y[easy] = 1
    # Confusable positives (the next rows of kind 0) and negatives (the first row of kind 1).
    conf_pos = (first[kind == 0][:, None] + 1 + np.arange(confusable)[None, :]).ravel()
    conf_neg = first[kind == 1]
    x[conf_pos] = pool[rng.integers(0, len(pool), size=len(conf_pos))]
    x[conf_neg] = pool[rng.integers(0, len(pool), size=len(conf_neg))]
    y[conf_pos] = 1

    shuffle = rng.permutation(n)
    return x[shuffle], set_id[shuffle], y[shuffle]
