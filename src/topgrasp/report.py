"""Table 5 and Fig. 6: the paper's results table and its sampler figure, from this run.

Table 5 (one per stand-off): rows data ratio (positives / hypotheses of the test objects),
Forest, CNN, OURS (the ranking CNN); columns Bottles, Small, Medium, Large; top-1 accuracy on
the test objects, mean over the configured seeds with the spread (standard deviation) when
there is more than one. A group that has no test objects, or no positive in training, shows
n/a. Fig. 6: the minimum and maximum per-hypothesis update count over the iterations of
ranking training (stand-off 0, first seed), one panel per group."""

import matplotlib

matplotlib.use("Agg")
from pathlib import Path  # noqa: E402

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from topgrasp import io, tracking  # noqa: E402
from topgrasp.sources import GROUPS  # noqa: E402

ROWS = {"forest": "Forest", "cnn": "CNN", "ranking": "OURS"}


def cell(values: pd.Series) -> str:
    values = values.dropna()
    if len(values) == 0:
        return "n/a"
    if len(values) == 1:
        return f"{values.iloc[0]:.2f}"
    return f"{values.mean():.2f} ± {values.std(ddof=1):.2f}"


def table5(results: pd.DataFrame, stats: pd.DataFrame, standoff: int) -> pd.DataFrame:
    """The table as strings, rows data ratio + methods, columns the groups."""
    test = stats[stats["split"] == "test"].set_index("group")
    ratio_column = "data_ratio" if standoff == 0 else "data_ratio_standoff1"
    table = {"data ratio": {g: cell(pd.Series([test[ratio_column].get(g, np.nan)]))
                            for g in GROUPS}}
    chosen = results[results["standoff"] == standoff]
    for method, row in ROWS.items():
        mine = chosen[chosen["method"] == method]
        table[row] = {g: cell(mine.loc[mine["group"] == g, "top1"]) for g in GROUPS}
    frame = pd.DataFrame(table).T[list(GROUPS)]
    frame.columns = [g.capitalize() for g in GROUPS]
    return frame


def markdown(frame: pd.DataFrame, title: str) -> str:
    lines = [f"**{title}**", "", "| | " + " | ".join(frame.columns) + " |",
             "|---|" + "---|" * len(frame.columns)]
    lines += [f"| **{name}** | " + " | ".join(row) + " |" for name, row in frame.iterrows()]
    return "\n".join(lines) + "\n"


def draw_table(frame: pd.DataFrame, title: str, path: Path) -> None:
    figure, ax = plt.subplots(figsize=(7, 1.9))
    ax.axis("off")
    shown = ax.table(cellText=frame.to_numpy(), rowLabels=list(frame.index),
                     colLabels=list(frame.columns), loc="center", cellLoc="center")
    shown.scale(1, 1.4)
    ax.set_title(title, fontsize=10)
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
    figure.suptitle("Fig. 6: per-hypothesis update counts of ranking training (stand-off 0)")
    figure.tight_layout()
    save(figure, path)


def save(figure, path: Path) -> None:
    with io.atomic_path(path) as tmp:
        figure.savefig(tmp, format="png", dpi=100, metadata={"Software": None})
    plt.close(figure)


def add_arguments(parser) -> None:
    parser.add_argument("--metrics", nargs="+", required=True, help="metrics JSON of each job")
    parser.add_argument("--stats", required=True, help="results/dataset/stats.csv")
    parser.add_argument("--out-dir", required=True, help="results/")


def run(args) -> None:
    results = pd.DataFrame([io.read_json(p) for p in args.metrics])
    stats = pd.read_csv(args.stats)
    out = Path(args.out_dir)
    with tracking.job_run("report", config=args.config) as run:
        for standoff, suffix in ((0, ""), (1, "_standoff1")):
            title = f"Table 5: top-1 accuracy on test objects, stand-off {standoff}"
            frame = table5(results, stats, standoff)
            io.write_csv(out / f"table5{suffix}.csv", frame.reset_index(names=""))
            io.write_text(out / f"table5{suffix}.md", markdown(frame, title))
            draw_table(frame, title, out / f"table5{suffix}.png")
            print(markdown(frame, title))
        first_seed = min(results["seed"]) if len(results) else 0
        histories = {}
        for path in args.metrics:
            meta = io.read_json(path)
            if (meta["method"], meta["standoff"], meta["seed"]) == ("ranking", 0, first_seed):
                with np.load(Path(path).with_suffix(".npz")) as data:
                    histories[meta["group"]] = {k: data[k] for k in data.files}
        draw_fig6(histories, out / "fig6.png")
        if run:
            for name in ("table5.csv", "table5.md", "table5.png", "table5_standoff1.md",
                         "fig6.png"):
                run.artifact(out / name)
            run.metrics({f"{r.method}/{r.group}/standoff{r.standoff}/seed{r.seed}/top1": r.top1
                         for r in results.itertuples() if np.isfinite(r.top1)})
