"""The headline interval holds its coverage on simulated studies of the study's shape
(topgrasp.calibration; the full table: benchmarks/bench_calibration.py)."""

import numpy as np
import pytest

from topgrasp import calibration, intervals

# 500 studies × 4 groups = 2,000 intervals a scenario: at a true coverage of 0.95 the Monte
# Carlo SE is 0.0049, so 0.93 lies 4 SE below the nominal (and 3 below the 0.945 that a
# percentile bootstrap over 40 objects reaches): a pass is not luck, a fail is a real shortfall.
STUDIES, BOUND = 500, 0.93
CHECKED = [s for s in calibration.SCENARIOS if s.name in (
    "no fold effect, Δ = +0.10", "fold effect SD 0.04, Δ = 0")]


@pytest.mark.parametrize("scenario", CHECKED, ids=lambda s: s.name)
def test_headline_interval_holds_its_coverage(scenario):
    rate, width = calibration.coverage(scenario, (calibration.HEADLINE,),
                                       studies=STUDIES)[calibration.HEADLINE]
    assert calibration.monte_carlo_error(0.95, STUDIES * 4) < (0.95 - BOUND) / 3
    assert rate >= BOUND, f"{calibration.HEADLINE}: coverage {rate:.3f} < {BOUND} ({scenario})"
    assert 0 < width < 0.2


def test_the_check_catches_an_interval_that_undercovers():
    """The objects-only interval ignores a fold effect of SD 0.04: the same check fails it
    (400 intervals, SE 0.011: its ~0.87 lies 5 SE below the bound)."""
    scenario = next(s for s in calibration.SCENARIOS if s.name == "fold effect SD 0.04, Δ = 0")
    rate, _ = calibration.coverage(scenario, ("objects (1 partition)",),
                                   studies=100)["objects (1 partition)"]
    assert rate < BOUND


def test_repeat_weights_draw_partitions_independently_of_objects():
    objects, repeats = intervals.repeat_weights(7, 4, 300, seed=2)
    assert np.array_equal(objects, intervals.object_weights(7, 300, seed=2))
    assert (repeats.sum(axis=1) == 4).all() and repeats.std(axis=0).min() > 0
    one_objects, one = intervals.repeat_weights(7, 1, 300, seed=2)
    assert np.array_equal(one_objects, objects) and (one == 1).all()


def test_simulated_partitions_put_every_object_in_one_fold_each():
    y, fold = calibration.simulate_group(calibration.SCENARIOS[3], 40, 3, 5,
                                         np.random.default_rng(0))
    assert y.shape == fold.shape == (40, 5)
    assert all(sorted(np.bincount(fold[:, r])) == [13, 13, 14] for r in range(5))
    assert len({tuple(fold[:, r]) for r in range(5)}) == 5  # R different partitions
