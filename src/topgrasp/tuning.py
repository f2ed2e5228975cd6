"""Equal tuning (config `training.tune`): a method's small grid of settings, each candidate
scored by its cross-validated top-1 on the training objects only (the same folds and τ
procedure as every job); the best candidate's settings train the job's final model.

A grid names, per config block of the method, each key and the values to try:
`{"classifier": {"lr": [0.0003, 0.001], "steps": [1000, 2000]}}` is four candidates. Without
a grid a method has one candidate: its configured settings."""

import itertools
import json


def candidates(method, grid: dict | None) -> list[dict]:
    """Every combination of `grid`'s values as overrides {block: {key: value}}, in grid
    order (the first key varies slowest); [{}] without a grid."""
    grid = grid or {}
    foreign = set(grid) - set(method.config)
    if foreign:
        raise ValueError(f"training.tune.{method.name} names {sorted(foreign)}, which are not "
                         f"config blocks of {method.name} ({', '.join(method.config)})")
    axes = [(block, key, values) for block, keys in grid.items() for key, values in keys.items()]
    overrides = []
    for combination in itertools.product(*(values for _, _, values in axes)):
        override = {}
        for (block, key, _), value in zip(axes, combination, strict=True):
            override.setdefault(block, {})[key] = value
        overrides.append(override)
    return overrides


def apply(training: dict, override: dict) -> dict:
    """`training` with the candidate's values in place."""
    return {**training, **{block: {**training[block], **keys} for block, keys in override.items()}}


def label(override: dict) -> str:
    """A candidate's name, e.g. `classifier.lr=0.001,classifier.steps=1000`."""
    return ",".join(f"{block}.{key}={json.dumps(value)}" for block, keys in override.items()
                    for key, value in keys.items()) or "configured"
