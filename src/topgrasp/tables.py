"""The tables of the report, as strings: Table 5, the methods and metrics tables, the
execution tables and their rank agreement, every method against the CNN, and Markdown. Every
cell is a value with its bootstrap interval over test objects, from the summaries of the
evaluate stage (or of the executed picks, `execution_summary`). The report stage writes
them (topgrasp.report)."""

import numpy as np
import pandas as pd

from topgrasp import methods
from topgrasp.comparisons import HEADLINE_COMPARATOR, MIN_OBJECTS, TOO_FEW
from topgrasp.evaluate import (
    HEADLINE,
    PROTOCOLS,
    natural_threshold,
    paired_table,
    summarize_metrics,
)
from topgrasp.methods import BASELINES, OURS
from topgrasp.sources import GROUPS


def label(method: str) -> str:
    """A method's row label (its own name when it is not installed here)."""
    return methods.registry()[method].label if method in methods.registry() else method


ROWS = {method: label(method) for method in (*BASELINES, OURS)}  # Table 5's methods
REFERENCES = {"oracle": "oracle (best label)", "random": "random pick"}  # execute's
# Per executed pick: its success rate; whether the method was confident (top score > τ); the
# success rate where it was (NaN elsewhere, so that means leave those picks out).
EXECUTION_METRICS = ("success_rate", "confident", "confident_success_rate")


def in_registry_order(trained) -> list[str]:
    """The methods `trained`, installed ones in registry order, any others after them."""
    present = [m for m in methods.registry() if m in set(trained)]
    return present + sorted(set(trained) - set(present))
METRIC_COLUMNS = {"top1": "top-1", "cv_top1": "CV top-1 (training objects)",
                  "top1_best_tau": "top-1 at the test sets' own best τ (a bound)",
                  "top1_with_positive": "top-1, sets with a positive",
                  "predicted_positive": "predicted positive", "has_positive": "hold a positive",
                  "decision_auroc": "decision AUROC", "top_p": "mean p of the pick"}


def number(value: float, low: float = np.nan, high: float = np.nan, sign: str = "") -> str:
    """0.72 [0.61, 0.83]; n/a for a missing value; the interval only where it exists."""
    if not np.isfinite(value):
        return "n/a"
    text = f"{value:{sign}.2f}"
    return f"{text} [{low:{sign}.2f}, {high:{sign}.2f}]" if np.isfinite(low) else text


def lookup(summary: pd.DataFrame) -> dict:
    return {(r.group, r.standoff, r.method, r.metric): r for r in summary.itertuples()}


def cell(found: dict, key: tuple) -> str:
    """value [interval]; the value alone and TOO_FEW below MIN_OBJECTS test objects."""
    row = found.get(key)
    if row is None:
        return "n/a"
    if row.objects < MIN_OBJECTS and np.isfinite(row.value):
        return f"{row.value:.2f} ({TOO_FEW})"
    return number(row.value, row.low, row.high)


def data_metric(found: dict, group: str, standoff: int, metric: str):
    """A metric of the test sets themselves (always_negative, has_positive, oracle_p,
    random_p): the same under every method, so the first method that has it; None if none."""
    rows = [row for (g, k, _, m), row in found.items() if (g, k, m) == (group, standoff, metric)]
    return rows[0] if rows else None


def data_rows(found: dict, group: str, standoff: int) -> tuple[str, str]:
    """`always negative` and `sets with a positive` of a group."""
    always = data_metric(found, group, standoff, "always_negative")
    positive = data_metric(found, group, standoff, "has_positive")
    if always is None:
        return "n/a", "n/a"
    count = int(round(positive.value * positive.sets))
    return number(always.value, always.low, always.high), f"{count} of {positive.sets}"


def data_cell(found: dict, group: str, standoff: int, metric: str) -> str:
    row = data_metric(found, group, standoff, metric)
    return "n/a" if row is None else number(row.value, row.low, row.high)


def test_statistics(stats: pd.DataFrame) -> pd.DataFrame:
    """Per group, the data ratios of its test hypotheses (stats.csv): the test split's, or
    with folds, of all the folds' parts together (every object is a test object once); of the
    first partition (split.repeats: the others hold the same objects)."""
    stats = stats[~stats["split"].str.startswith("repeat")]
    test = stats[stats["split"] == "test"]
    if len(test) or not stats["split"].str.startswith("fold").any():
        return test.set_index("group")
    sums = stats.groupby("group")[["hypotheses", "positives", "positives_standoff1"]].sum()
    return pd.DataFrame({"data_ratio": sums["positives"] / sums["hypotheses"],
                         "data_ratio_standoff1": sums["positives_standoff1"] / sums["hypotheses"]})


# OURS against each comparator (topgrasp.comparisons), Table 5's rows in this order: OURS −
# CNN, the paper's comparison, first.
COMPARISON_LABELS = {"cnn": f"{ROWS[OURS]} − {ROWS['cnn']}",
                     "forest": f"{ROWS[OURS]} − {ROWS['forest']}",
                     "best baseline": f"{ROWS[OURS]} − best baseline (the better in each resample)"}


def table5(summary, differences, stats, standoff: int) -> pd.DataFrame:
    """The table as strings: rows data ratio, methods, OURS − each comparator with its
    verdict, the paper's OURS − CNN and whether the interval excludes it, the test objects a
    ±0.03 / ±0.05 interval needs, the data rows; columns groups."""
    found = lookup(summary)
    test = test_statistics(stats)
    ratio_column = "data_ratio" if standoff == 0 else "data_ratio_standoff1"
    table = {"data ratio": {g: number(test[ratio_column].get(g, np.nan)) for g in GROUPS}}
    for method, row in ROWS.items():
        table[row] = {g: cell(found, (g, standoff, method, "top1")) for g in GROUPS}
    for comparator, text in COMPARISON_LABELS.items():
        table[text] = difference_row(differences, standoff, HEADLINE, comparator)
    headline = chosen(differences, standoff, HEADLINE, HEADLINE_COMPARATOR)
    table[f"the paper's {COMPARISON_LABELS['cnn']}: excluded by the interval?"] = {
        g: f"{r['paper']:+.2f}: {r['paper_excluded']}" if np.isfinite(r["paper"]) else "n/a"
        for g, r in headline.items()}
    table["test objects for an interval of ±0.03 / ±0.05 (this run's)"] = {
        g: (f"{needed(r['objects_for_0.03'])} / {needed(r['objects_for_0.05'])} "
            f"({r['objects']:.0f})") for g, r in headline.items()}
    return with_data_rows(table, found, standoff)


def needed(count: float) -> str:
    return f"{count:.0f}" if np.isfinite(count) else "n/a"


def chosen(differences: pd.DataFrame, standoff: int, protocol: str, comparator: str) -> dict:
    """Group -> differences.csv's row of OURS − comparator (every group, "n/a" rows where
    a group has none)."""
    rows = {g: {"difference": np.nan, "low": np.nan, "high": np.nan, "verdict": "n/a",
                "paper": np.nan, "paper_excluded": "n/a", "objects": 0,
                "objects_for_0.03": np.nan, "objects_for_0.05": np.nan} for g in GROUPS}
    mine = differences[(differences["standoff"] == standoff)
                       & (differences["protocol"] == protocol)
                       & (differences["comparator"] == comparator)]
    rows.update({r["group"]: r for r in mine.to_dict("records")})
    return rows


def difference_row(differences: pd.DataFrame, standoff: int, protocol: str,
                   comparator: str) -> dict:
    """OURS − comparator [paired interval] (its verdict), per group."""
    return {g: difference_cell(r) for g, r in chosen(differences, standoff, protocol,
                                                     comparator).items()}


def difference_cell(r: dict) -> str:
    if not np.isfinite(r["difference"]):
        return "n/a"
    if r["verdict"] == TOO_FEW:
        return f"{r['difference']:+.2f} ({TOO_FEW})"
    return f"{number(r['difference'], r['low'], r['high'], '+')} ({r['verdict']})"


def with_data_rows(table: dict, found: dict, standoff: int) -> pd.DataFrame:
    """`table` (row -> group -> text) with the rows always negative and sets with a
    positive, as a frame with the groups as columns."""
    data = {g: data_rows(found, g, standoff) for g in GROUPS}
    table["always negative"] = {g: data[g][0] for g in GROUPS}
    table["sets with a positive"] = {g: data[g][1] for g in GROUPS}
    frame = pd.DataFrame(table).T[list(GROUPS)]
    frame.columns = [g.capitalize() for g in GROUPS]
    return frame


def protocols_table(summary, differences, standoff: int) -> pd.DataFrame:
    """Table 5 under both readings of the paper's threshold protocol: (a) τ by
    cross-validation for every method (the headline), (b) each baseline at its natural
    threshold and OURS at its cross-validated τ. Each cell: top-1 [interval] and the share
    of test sets predicted positive; then OURS − CNN per protocol."""
    found = lookup(summary)
    table = {}
    for letter, (protocol, metric) in zip("ab", PROTOCOLS.items(), strict=True):
        share = "predicted_positive" + metric.removeprefix("top1")
        for method, row in ROWS.items():
            natural = metric != "top1" and natural_threshold(method) is not None
            how = "natural threshold" if natural else "τ cross-validated"
            table[f"({letter}) {row}, {how}"] = {
                g: predicted_cell(found, (g, standoff, method), metric, share) for g in GROUPS}
        table[f"({letter}) {COMPARISON_LABELS['cnn']}"] = difference_row(
            differences, standoff, protocol, "cnn")
    return with_data_rows(table, found, standoff)


def predicted_cell(found: dict, key: tuple, metric: str, share: str) -> str:
    """top-1 [interval], and the share of sets predicted positive beside it."""
    text, predicted = cell(found, (*key, metric)), found.get((*key, share))
    return text if predicted is None or text == "n/a" else (
        f"{text}, {predicted.value:.0%} predicted positive")


def methods_table(summary: pd.DataFrame, standoff: int) -> pd.DataFrame:
    """Table 5 widened to every trained method: top-1 [interval] per method and group, then
    always negative; a method's rows in registry order (methods no longer installed last)."""
    found = lookup(summary)
    trained = summary.loc[summary["standoff"] == standoff, "method"]
    table = {label(m): {g: cell(found, (g, standoff, m, "top1")) for g in GROUPS}
             for m in in_registry_order(trained)}
    table["always negative"] = {g: data_rows(found, g, standoff)[0] for g in GROUPS}
    frame = pd.DataFrame(table).T.reindex(columns=list(GROUPS))
    frame.columns = [g.capitalize() for g in GROUPS]
    return frame


def metrics_table(summary: pd.DataFrame, max_k: int) -> pd.DataFrame:
    """Per stand-off, group and method: top-1, the decision diagnostics beside it (CV top-1,
    top-1 at the best test τ, the shares of sets predicted positive and holding a positive,
    the decision AUROC), top-1 on the sets with a positive, mean p of the top-ranked grasp
    and precision_at_1..k; then the oracle (best p of each set) and a random pick (mean p of
    each set) as the bounds of mean p."""
    found = lookup(summary)
    columns = {**METRIC_COLUMNS, **{f"precision_at_{k}": f"P@{k}" for k in range(1, max_k + 1)}}
    present = in_registry_order(summary["method"])
    rows = []
    for standoff in sorted(set(summary["standoff"])):
        for group in GROUPS:
            for method in present:
                rows.append({"stand-off": standoff, "group": group, "method": label(method),
                             **{label: cell(found, (group, standoff, method, metric))
                                for metric, label in columns.items()}})
            for bound, metric in (("oracle", "oracle_p"), ("random pick", "random_p")):
                rows.append({"stand-off": standoff, "group": group, "method": bound,
                             **{label: "" for label in columns.values()},
                             METRIC_COLUMNS["top_p"]: data_cell(found, group, standoff,
                                                                metric)})
    return pd.DataFrame(rows)


def execution_summary(executions: pd.DataFrame, settings: dict, seed: int) -> pd.DataFrame:
    """evaluate's summary rows (mean over seeds, interval over test objects) of the executed
    picks' EXECUTION_METRICS, for every method and reference (whose seed is -1: they do not
    depend on training)."""
    rows = executions.assign(
        confident=executions["predicted"],
        confident_success_rate=executions["success_rate"].where(executions["predicted"] == 1))
    return summarize_metrics(rows, list(EXECUTION_METRICS), settings, seed)[0]


def execution_table(summary: pd.DataFrame, standoff: int) -> pd.DataFrame:
    """Success rate of the executed pick [interval]: a row per trained method, then each
    method on the picks it was confident in (top score > τ; their share in brackets), then
    the references that `summary` has (oracle, random); columns groups."""
    found = lookup(summary)
    trained = trained_methods(summary, standoff)

    def confident(method, group):
        share = found.get((group, standoff, method, "confident"))
        text = cell(found, (group, standoff, method, "confident_success_rate"))
        return text if text == "n/a" else f"{text} ({share.value:.0%})"

    table = {label(m): {g: cell(found, (g, standoff, m, "success_rate")) for g in GROUPS}
             for m in trained}
    table.update({f"{label(m)}, confident picks": {g: confident(m, g) for g in GROUPS}
                  for m in trained})
    table.update({text: {g: cell(found, (g, standoff, ref, "success_rate")) for g in GROUPS}
                  for ref, text in REFERENCES.items() if ref in set(summary["method"])})
    frame = pd.DataFrame(table).T.reindex(columns=list(GROUPS))
    frame.columns = [g.capitalize() for g in GROUPS]
    return frame


def trained_methods(summary: pd.DataFrame, standoff: int) -> list[str]:
    """The methods of `summary` at a stand-off, in registry order, references left out."""
    present = summary.loc[summary["standoff"] == standoff, "method"]
    return [m for m in in_registry_order(present) if m not in REFERENCES]


def kendall_tau(a, b) -> float:
    """Kendall's τ-a of two score lists over the same items (NaN for fewer than 2)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    i, j = np.triu_indices(len(a), 1)
    if len(i) == 0:
        return float("nan")
    return float(np.mean(np.sign(a[i] - a[j]) * np.sign(b[i] - b[j])))


def rank_agreement(summary: pd.DataFrame, executed: pd.DataFrame, standoff: int):
    """Per group: the methods ordered by label top-1 and by executed success (best first),
    Kendall's τ between the two orders (1 the same, −1 reversed), and τ between the order by
    the mean label p of the pick (τ-free: how good the pick is by its label) and executed
    success."""
    methods, rows = trained_methods(executed, standoff), []

    def values(table, group, metric):
        chosen = table[(table["group"] == group) & (table["standoff"] == standoff)
                       & (table["metric"] == metric)]
        return chosen.set_index("method")["value"].reindex(methods)

    def order(values):  # best first; equal values joined by "="
        ranked = list(values.sort_values(ascending=False, kind="stable").items())
        text = label(ranked[0][0]) if ranked else ""
        for (_, before), (method, value) in zip(ranked, ranked[1:], strict=False):
            text += f" {'=' if value == before else '>'} {label(method)}"
        return text

    for group in GROUPS:
        top1, success = values(summary, group, "top1"), values(executed, group, "success_rate")
        pick_p = values(summary, group, "top_p")
        known = top1.notna() & success.notna()
        both = pick_p.notna() & success.notna()
        rows.append({"group": group.capitalize(), "by label top-1": order(top1[known]),
                     "by executed success": order(success[known]),
                     "Kendall τ": number(kendall_tau(top1[known], success[known]), sign="+"),
                     "τ, mean p of the pick vs executed": number(
                         kendall_tau(pick_p[both], success[both]), sign="+")})
    return pd.DataFrame(rows)


# What a robot user compares planners by: the label's top-1 of each test set, the success of
# the executed pick, the closed loop's; each the column of its per-set rows.
PEER_METRICS = {"top-1": "top1", "executed success": "success_rate",
                "closed-loop success": "success_rate"}


def peer_differences(rows: dict, settings: dict, seed: int,
                     against: str = HEADLINE_COMPARATOR) -> pd.DataFrame:
    """Every trained method − `against` (the CNN, the paper's comparison), per PEER_METRICS
    name, group and stand-off, paired over the same resampled test objects
    (evaluate.paired_table), its verdict at evaluation.margin; `rows` maps each metric name
    to its per-set rows (the test sets of results/evaluation/sets.parquet, execution.csv,
    closed_loop.csv). Columns: metric, group, standoff, method, against, difference, low,
    high, verdict, objects; NaN interval and TOO_FEW below MIN_OBJECTS test objects."""
    frames = []
    for name, table in rows.items():
        column = PEER_METRICS[name]
        trained = [m for m in in_registry_order(table["method"].unique())
                   if m not in REFERENCES and m != against]
        pairs = [(m, column, against, column) for m in trained]
        found = paired_table(table, pairs, settings, seed)
        if found.empty:
            continue
        objects = table.groupby(["group", "standoff"])["object"].nunique()
        found["objects"] = [objects[key] for key in zip(found["group"], found["standoff"],
                                                        strict=True)]
        few = found["objects"] < MIN_OBJECTS
        found.loc[few, ["low", "high"]] = np.nan
        found.loc[few, "verdict"] = TOO_FEW
        frames.append(found.rename(columns={"a": "method", "b": "against"}).assign(metric=name))
    columns = ["metric", "group", "standoff", "method", "against", "difference", "low", "high",
               "verdict", "objects"]
    return pd.concat(frames, ignore_index=True)[columns] if frames else pd.DataFrame(
        columns=columns)


def peers_table(differences: pd.DataFrame, standoff: int, metric: str) -> pd.DataFrame:
    """One metric of peer_differences at a stand-off: a row per method, a column per group,
    each cell "difference [interval] verdict"."""
    part = differences[(differences["metric"] == metric)
                       & (differences["standoff"] == standoff)]
    cells = {(r.method, r.group): (f"{r.difference:+.2f} ({TOO_FEW})" if r.verdict == TOO_FEW
                                   else f"{number(r.difference, r.low, r.high, '+')} "
                                        f"{r.verdict}")
             for r in part.itertuples()}
    table = {label(m): {g.capitalize(): cells.get((m, g), "n/a") for g in GROUPS}
             for m in in_registry_order(part["method"].unique())}
    return pd.DataFrame(table, index=[g.capitalize() for g in GROUPS]).T


def markdown(frame: pd.DataFrame, title: str, index: bool = True) -> str:
    header = ["", *frame.columns] if index else list(frame.columns)
    lines = [f"**{title}**", "", "| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for name, row in frame.iterrows():
        values = [str(v) for v in row]
        lines.append("| " + " | ".join([f"**{name}**", *values] if index else values) + " |")
    return "\n".join(lines) + "\n"
