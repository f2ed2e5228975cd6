"""OURS against its comparators, as results/evaluation/differences.csv gives them: the
comparators fixed before the data (OURS − CNN the headline, the paper's comparison), each
difference's paired interval and its verdict at a margin (evaluation.margin), whether the
interval excludes the paper's own difference, and how many test objects an interval of
±0.03 and ±0.05 would need. docs/learning.md defines every column."""

import numpy as np
from scipy import stats

from topgrasp import intervals
from topgrasp.methods import BASELINES, OURS

# The comparisons, fixed before the data: OURS − CNN (the paper's, the headline), OURS −
# forest, and OURS − the better baseline of each resample (so its interval carries the choice).
COMPARATORS = {"cnn": ("cnn",), "forest": ("forest",), "best baseline": BASELINES}
HEADLINE_COMPARATOR = "cnn"
# The paper's Table 5 (Fig. 5), top-1 at stand-off 0: what it found, to compare with.
PAPER_TOP1 = {"forest": {"bottles": 0.83, "small": 0.43, "medium": 0.45, "large": 0.31},
              "cnn": {"bottles": 0.83, "small": 0.39, "medium": 0.51, "large": 0.41},
              OURS: {"bottles": 0.85, "small": 0.59, "medium": 0.70, "large": 0.84}}
# Fewer test objects than this in a group: the point estimate alone, no interval.
MIN_OBJECTS = 5
TOO_FEW = "too few objects for an interval"


def paper_difference(comparator: str, group: str) -> float:
    """The paper's OURS − comparator in `group` (the better of its baselines for "best")."""
    if group not in PAPER_TOP1[OURS]:
        return float("nan")
    return round(PAPER_TOP1[OURS][group]
                 - max(PAPER_TOP1[b][group] for b in COMPARATORS[comparator]), 2)


def comparison_rows(key: tuple, samples: dict, objects: int, repeats: int, protocols: dict,
                    settings: dict):
    """differences.csv's rows of one (group, stand-off) of evaluate's samples (method,
    metric) -> (value, resampled): per protocol (name -> the comparators' metric) and
    comparator, OURS − comparator with its paired interval, its verdict at
    evaluation.margin, whether the interval excludes the paper's own difference, and the test
    objects a ±0.03 and ±0.05 interval would need (objects_needed)."""
    group, standoff = key
    rows = []
    for protocol, metric in protocols.items():
        for comparator, candidates in COMPARATORS.items():
            present = [b for b in candidates
                       if np.isfinite(samples.get((b, metric), (np.nan,))[0])]
            if (OURS, "top1") not in samples or len(present) < len(candidates):
                continue
            point = max(samples[b, metric][0] for b in present)
            resampled = np.max([samples[b, metric][1] for b in present], axis=0)
            difference, low, high = paired_difference(samples[OURS, "top1"],
                                                      (point, resampled),
                                                      settings["confidence"])
            if objects < MIN_OBJECTS:
                low = high = float("nan")
            paper = paper_difference(comparator, group) if standoff == 0 else float("nan")
            spread = float(np.nanstd(samples[OURS, "top1"][1] - resampled))
            rows.append({
                "group": group, "standoff": standoff, "method": OURS, "comparator": comparator,
                "protocol": protocol, "interval": interval_method(repeats),
                "difference": difference, "low": low, "high": high,
                "margin": settings["margin"],
                "verdict": verdict(low, high, settings["margin"], objects),
                "paper": paper, "paper_excluded": paper_excluded(paper, low, high),
                "objects": objects,
                **{f"objects_for_{w:.2f}": objects_needed(spread, objects, w,
                                                          settings["confidence"])
                   for w in NEEDED_WIDTHS}})
    return rows


NEEDED_WIDTHS = (0.03, 0.05)
DIFFERENCE_COLUMNS = ["group", "standoff", "method", "comparator", "protocol", "interval",
                      "difference", "low", "high", "margin", "verdict", "paper",
                      "paper_excluded", "objects",
                      *(f"objects_for_{w:.2f}" for w in NEEDED_WIDTHS)]


def paper_excluded(paper: float, low: float, high: float) -> str:
    """Whether the interval excludes the paper's own difference: yes, no, or n/a."""
    if not (np.isfinite(paper) and np.isfinite(low) and np.isfinite(high)):
        return "n/a"
    return "yes" if paper < low or paper > high else "no"


def objects_needed(spread: float, objects: int, half_width: float, confidence: float) -> float:
    """The test objects an interval of ±`half_width` needs, from this run's: the resampled
    difference's SD `spread` over `objects` objects scales as 1 / √objects (NaN without an
    interval). With partitions the spread holds their part too, which more objects do not
    shrink (more partitions do): then the count is a lower bound."""
    if objects < MIN_OBJECTS or not np.isfinite(spread) or spread == 0:
        return float("nan")
    z = stats.norm.ppf(0.5 + confidence / 2)
    return float(np.ceil(objects * (z * spread / half_width) ** 2))


def interval_method(repeats: int) -> str:
    """The interval's name, as differences.csv gives it."""
    return (f"bootstrap over objects and {repeats} partitions" if repeats > 1 else
            "bootstrap over objects (one partition: the training objects' effect not covered)")


def paired_difference(a: tuple, b: tuple, confidence: float) -> tuple[float, float, float]:
    """a − b of two (value, resampled) of summarize_metrics over the same resampled objects:
    (difference, low, high)."""
    low, high = intervals.percentile_interval(a[1] - b[1], confidence)
    return a[0] - b[0], low, high


def verdict(low: float, high: float, margin: float, objects: int | None = None) -> str:
    """OURS − comparator: "better" or "worse" where the interval excludes 0, "equivalent
    within ±margin" where it lies inside ±margin, else "undecided"; TOO_FEW below
    MIN_OBJECTS test objects, n/a without an interval."""
    if objects is not None and objects < MIN_OBJECTS:
        return TOO_FEW
    if not (np.isfinite(low) and np.isfinite(high)):
        return "n/a"
    if low > 0 or high < 0:
        return "better" if low > 0 else "worse"
    if -margin <= low and high <= margin:
        return f"equivalent within ±{margin:g}"
    return "undecided"
