"""Table 5, the metrics table and the figures, from the numbers of the evaluate stage.

Table 5 (one per trained stand-off): rows data ratio (positives / hypotheses of the test
objects), Forest, CNN, OURS (the ranking CNN), OURS − best baseline, always negative and sets
with a positive; columns Bottles, Small, Medium, Large. A method's cell is its top-1 on the
test objects, the mean over the configured seeds, with its bootstrap interval over test
objects; the difference row pairs OURS with the baseline of higher top-1 on the same
resampled objects. n/a: a group without test objects or without a positive in training.
The metrics table adds what a robot cares about (docs/learning.md). Fig. 6: the minimum and
maximum per-hypothesis update count over the iterations of ranking training (first trained
stand-off, first seed), one panel per group."""

import matplotlib

matplotlib.use("Agg")
from pathlib import Path  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from topgrasp import io, methods  # noqa: E402
from topgrasp.evaluate import summarize_metrics  # noqa: E402
from topgrasp.methods import BASELINES, OURS  # noqa: E402
from topgrasp.sources import GROUPS  # noqa: E402
from topgrasp.tracking import Logged  # noqa: E402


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
METRIC_COLUMNS = {"top1": "top-1", "top1_with_positive": "top-1, sets with a positive",
                  "top_p": "mean p of the pick"}


def number(value: float, low: float = np.nan, high: float = np.nan, sign: str = "") -> str:
    """0.72 [0.61, 0.83]; n/a for a missing value; the interval only where it exists."""
    if not np.isfinite(value):
        return "n/a"
    text = f"{value:{sign}.2f}"
    return f"{text} [{low:{sign}.2f}, {high:{sign}.2f}]" if np.isfinite(low) else text


def lookup(summary: pd.DataFrame) -> dict:
    return {(r.group, r.standoff, r.method, r.metric): r for r in summary.itertuples()}


def cell(found: dict, key: tuple) -> str:
    row = found.get(key)
    return "n/a" if row is None else number(row.value, row.low, row.high)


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


def table5(summary, differences, stats, standoff: int) -> pd.DataFrame:
    """The table as strings: rows data ratio, methods, difference, data rows; columns groups."""
    found = lookup(summary)
    test = stats[stats["split"] == "test"].set_index("group")
    ratio_column = "data_ratio" if standoff == 0 else "data_ratio_standoff1"
    table = {"data ratio": {g: number(test[ratio_column].get(g, np.nan)) for g in GROUPS}}
    for method, row in ROWS.items():
        table[row] = {g: cell(found, (g, standoff, method, "top1")) for g in GROUPS}
    difference = {g: "n/a" for g in GROUPS}
    for r in differences[differences["standoff"] == standoff].itertuples():
        difference[r.group] = (f"{number(r.difference, r.low, r.high, '+')}"
                               f" vs {label(r.baseline)}")
    table[f"{ROWS[OURS]} − best baseline"] = difference
    data = {g: data_rows(found, g, standoff) for g in GROUPS}
    table["always negative"] = {g: data[g][0] for g in GROUPS}
    table["sets with a positive"] = {g: data[g][1] for g in GROUPS}
    frame = pd.DataFrame(table).T[list(GROUPS)]
    frame.columns = [g.capitalize() for g in GROUPS]
    return frame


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
    """Per stand-off, group and method: top-1, top-1 on the sets with a positive, mean p of
    the top-ranked grasp and precision_at_1..k; then the oracle (best p of each set) and a
    random pick (mean p of each set) as the bounds of mean p."""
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
    the oracle and random references; columns groups."""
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
                  for ref, text in REFERENCES.items()})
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
    """Per group: the methods ordered by label top-1 and by executed success (best first)
    and Kendall's τ between the two orders (1 the same, −1 reversed)."""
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
        known = top1.notna() & success.notna()
        rows.append({"group": group.capitalize(), "by label top-1": order(top1[known]),
                     "by executed success": order(success[known]),
                     "Kendall τ": number(kendall_tau(top1[known], success[known]), sign="+")})
    return pd.DataFrame(rows)


def markdown(frame: pd.DataFrame, title: str, index: bool = True) -> str:
    header = ["", *frame.columns] if index else list(frame.columns)
    lines = [f"**{title}**", "", "| " + " | ".join(header) + " |", "|---" * len(header) + "|"]
    for name, row in frame.iterrows():
        values = [str(v) for v in row]
        lines.append("| " + " | ".join([f"**{name}**", *values] if index else values) + " |")
    return "\n".join(lines) + "\n"


def draw_table(frame: pd.DataFrame, title: str, path: Path) -> None:
    figure, ax = plt.subplots(figsize=(14, 0.35 * len(frame) + 0.8))
    ax.axis("off")
    # Row labels are drawn left of the table's box: leave them a seventh of the width.
    shown = ax.table(cellText=frame.to_numpy(), rowLabels=list(frame.index),
                     colLabels=list(frame.columns), cellLoc="center", bbox=[0.14, 0, 0.86, 1])
    shown.auto_set_font_size(False)
    shown.set_fontsize(8)
    ax.set_title(title, fontsize=10)
    save(figure, path)


def draw_intervals(summary: pd.DataFrame, standoff: int, path: Path, rows: dict = ROWS,
                   metric: str = "top1", ylabel: str = "top-1 accuracy (95% interval)",
                   title: str = "Top-1 on test objects") -> None:
    """Per group, each method of `rows` (name -> label) with its `metric` and interval; the
    dashed line, where the summary has it, is always negative, the floor a method must
    beat."""
    found = lookup(summary)
    figure, axes = plt.subplots(1, len(GROUPS), figsize=(12, 3.2), sharey=True, squeeze=False)
    for ax, group in zip(axes[0], GROUPS, strict=True):
        for x, method in enumerate(rows):
            row = found.get((group, standoff, method, metric))
            if row is not None and np.isfinite(row.value):
                error = [[row.value - row.low], [row.high - row.value]]
                ax.errorbar(x, row.value, yerr=error if np.isfinite(row.low) else None,
                            fmt="o", capsize=4, color=f"C{x}")
        floor = data_metric(found, group, standoff, "always_negative")
        if floor is not None and np.isfinite(floor.value):
            ax.axhline(floor.value, color="gray", linestyle="--", linewidth=1,
                       label="always negative")
        ax.set_xticks(range(len(rows)), list(rows.values()), rotation=90 if len(rows) > 3 else 0)
        ax.set_xlim(-0.6, len(rows) - 0.4)
        ax.set_title(group.capitalize())
    axes[0, 0].set_ylabel(ylabel)
    axes[0, 0].set_ylim(0, 1.02)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:
        axes[0, 0].legend(fontsize=8, loc="lower left")
    figure.suptitle(f"{title} with bootstrap intervals over objects, stand-off {standoff}")
    figure.tight_layout()
    save(figure, path)


def draw_fig6(histories: dict, path: Path) -> None:
    figure, axes = plt.subplots(1, len(GROUPS), figsize=(14, 3.2), squeeze=False)
    for ax, group in zip(axes[0], GROUPS, strict=True):
        history = histories.get(group)
        if history is None or "min_updates" not in history:
            ax.text(0.5, 0.5, "n/a", ha="center", va="center", transform=ax.transAxes)
        else:
            steps = np.arange(1, len(history["min_updates"]) + 1)
            ax.plot(steps, history["max_updates"], color="tab:red", label="max update count")
            ax.plot(steps, history["min_updates"], color="tab:blue", label="min update count")
            ax.set_xlabel("iteration")
        ax.set_title(group.capitalize())
    axes[0, 0].set_ylabel("updates per hypothesis")
    axes[0, 0].legend(fontsize=8)
    figure.suptitle("Fig. 6: per-hypothesis update counts of ranking training")
    figure.tight_layout()
    save(figure, path)


def save(figure, path: Path) -> None:
    with io.atomic_path(path) as tmp:
        figure.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(figure)


def add_arguments(parser) -> None:
    parser.add_argument("--summary", required=True, help="results/evaluation/summary.csv")
    parser.add_argument("--differences", required=True, help="results/evaluation/differences.csv")
    parser.add_argument("--stats", required=True, help="results/dataset/stats.csv")
    parser.add_argument("--fig6-histories", nargs=len(GROUPS), required=True,
                        help=f"ranking training history of each group, in the order {GROUPS}")
    parser.add_argument("--standoffs", type=int, nargs="+", required=True,
                        help="the trained stand-offs, one Table 5 each")
    for ext in ("csv", "md", "png"):
        parser.add_argument(f"--table5-{ext}", nargs="+", required=True,
                            help=f"Table 5 as {ext} to write, in the order of --standoffs")
    parser.add_argument("--intervals", required=True, help="interval figure to write (PNG)")
    parser.add_argument("--metrics-csv", required=True, help="metrics table to write (CSV)")
    parser.add_argument("--metrics-md", required=True, help="metrics table to write (Markdown)")
    parser.add_argument("--methods-csv", required=True,
                        help="every method's top-1, first stand-off, to write (CSV)")
    parser.add_argument("--methods-md", required=True, help="the same as Markdown")
    parser.add_argument("--fig6", required=True, help="Fig. 6 to write (PNG)")
    parser.add_argument("--executions", nargs="+", required=True,
                        help="the execute stage's files (methods and references)")
    parser.add_argument("--execution-csv", required=True,
                        help="every executed pick, all jobs together, to write (CSV)")
    parser.add_argument("--execution-table-csv", required=True,
                        help="success rate of the executed picks, per stand-off (CSV)")
    parser.add_argument("--execution-table-md", required=True, help="the same as Markdown")
    parser.add_argument("--execution-intervals", required=True,
                        help="executed success with intervals, first stand-off (PNG)")


def run(args) -> Logged:
    summary, differences = io.read_csv(args.summary), io.read_csv(args.differences)
    stats = pd.read_csv(args.stats)
    tables = list(zip(args.standoffs, args.table5_csv, args.table5_md, args.table5_png,
                      strict=True))
    for standoff, csv, md, png in tables:
        title = f"Table 5: top-1 accuracy on test objects [95% interval], stand-off {standoff}"
        frame = table5(summary, differences, stats, standoff)
        io.write_csv(csv, frame.reset_index(names=""))
        io.write_text(md, markdown(frame, title))
        draw_table(frame, title, Path(png))
        print(markdown(frame, title))
    draw_intervals(summary, args.standoffs[0], Path(args.intervals))
    max_k = args.config["evaluation"]["precision_at"]
    metrics = metrics_table(summary, max_k)
    io.write_csv(args.metrics_csv, metrics)
    io.write_text(args.metrics_md, markdown(
        metrics, "Metrics on test objects [95% interval over objects]", index=False))
    wide = methods_table(summary, args.standoffs[0])
    io.write_csv(args.methods_csv, wide.reset_index(names=""))
    io.write_text(args.methods_md, markdown(
        wide, f"Every method's top-1 on test objects [95% interval], stand-off "
              f"{args.standoffs[0]}"))
    histories = {}
    for group, path in zip(GROUPS, args.fig6_histories, strict=True):
        with np.load(path) as data:
            histories[group] = {k: data[k] for k in data.files}
    draw_fig6(histories, Path(args.fig6))
    execution = report_execution(args, summary)
    written = [path for table in tables for path in table[1:]]
    return Logged(artifacts=[*written, args.intervals, args.metrics_csv, args.metrics_md,
                             args.methods_csv, args.methods_md, args.fig6,
                             args.execution_table_csv, args.execution_table_md,
                             args.execution_intervals],
                  parent_metrics={f"executed/{r.method}/{r.group}/standoff{r.standoff}": r.value
                                  for r in execution.itertuples()
                                  if r.metric == "success_rate"})


def report_execution(args, summary: pd.DataFrame) -> pd.DataFrame:
    """execution.csv, the execution table of every stand-off with its rank agreement, and
    the interval figure of the first; returns the execution summary."""
    executions = pd.concat([pd.read_parquet(path) for path in args.executions],
                           ignore_index=True)
    io.write_csv(args.execution_csv, executions)
    executed = execution_summary(executions, args.config["evaluation"], args.config["seed"])
    frames, text = [], []
    for standoff in args.standoffs:
        frame = execution_table(executed, standoff)
        frames.append(frame.reset_index(names="").assign(**{"stand-off": standoff}))
        text += [markdown(frame, f"Success rate of the executed pick [95% interval over test "
                                 f"objects], stand-off {standoff}"),
                 markdown(rank_agreement(summary, executed, standoff),
                          f"Do label top-1 and executed success rank the methods alike? "
                          f"stand-off {standoff}", index=False)]
    io.write_csv(args.execution_table_csv, pd.concat(frames, ignore_index=True))
    io.write_text(args.execution_table_md, "\n".join(text))
    print("\n".join(text))
    standoff = args.standoffs[0]
    shown = {m: label(m) for m in trained_methods(executed, standoff)} | REFERENCES
    draw_intervals(executed, standoff, Path(args.execution_intervals), shown,
                   "success_rate", "executed success rate (95% interval)",
                   "Success of the executed pick")
    return executed
