"""Objects from elsewhere (config `transfer`): the run's final models on objects they were
never trained on, beside the run's own test objects.

The transfer set's objects go through the data stages on their own (workflow/rules/
transfer.smk: their catalog, labels and sets, `topgrasp dataset transfer`); no training or τ
file holds them. Two steps:
- `scores`: a training job's final model scores the transfer sets of its group; the kept
  scores file carries the job's training rows as well (their out-of-fold scores), so τ comes
  from the training objects exactly as in evaluate (topgrasp.evaluate.score_file_sets);
- `table`: per method, group and metric (top-1, executed and closed-loop success), the
  in-distribution value (the run's test objects) and the transfer set's, each with its
  interval over objects, and their gap in-distribution − transfer, whose interval resamples
  the two sets of objects independently (they share no object); and the same over all
  groups together ("all")."""

import numpy as np
import pandas as pd

from topgrasp import io, methods, model_archive
from topgrasp.clouds import CLOUD_SETTINGS, CloudHypotheses
from topgrasp.comparisons import MIN_OBJECTS, TOO_FEW
from topgrasp.evaluate import score_file_sets, summarize_metrics
from topgrasp.intervals import percentile_interval
from topgrasp.sources import GROUPS
from topgrasp.stage import Input, Output, Stage
from topgrasp.tables import PEER_METRICS, in_registry_order, label, markdown, number
from topgrasp.tracking import Logged
from topgrasp.train import SCORE_COLUMNS, Split, kept_scores

STEPS = {
    "scores": Stage(help="a final model's scores of the transfer sets", files={
        "model": Input("the training job's model file"),
        "scores": Input("the training job's kept scores (its training rows give τ)"),
        "templates": Input("the group's transfer templates array (.npy)"),
        "index": Input("its index (Parquet)"),
        "views": Input("the group's transfer views (.npz), for a method that reads the cloud",
                       many=True, optional=True),
        "grasps": Input("their grasps (Parquet), in the same order", many=True, optional=True),
        "out": Output("kept scores: the job's training rows and the transfer rows (Parquet)"),
    }),
    "table": Stage(help="in-distribution against transfer, per method, group and metric",
                   files={
        "sets": Input("results/evaluation/sets.parquet (the run's own test sets)"),
        "transfer_scores": Input("the transfer set's kept scores of every job", many=True),
        "executions": Input("the execute stage's files", many=True),
        "transfer_executions": Input("the transfer set's executions", many=True),
        "closed_loop": Input("the closed_loop stage's files", many=True),
        "transfer_closed_loop": Input("the transfer set's closed loop files", many=True),
        "csv": Output("the table, long (CSV)", artifact=True),
        "md": Output("the table as Markdown, a table per metric", artifact=True),
    }),
}


def add_arguments(parser, step: str) -> None:
    if step == "scores":
        for key in ("method", "group"):
            parser.add_argument(f"--{key}", required=True)
        for key in ("standoff", "fold", "seed"):
            parser.add_argument(f"--{key}", type=int, required=True)


def transfer_scores(model_path, scores_path, templates, index, views, grasps, config,
                    keys: dict) -> pd.DataFrame:
    """The job's kept training rows and its final model's scores of the transfer rows
    (split "test"), SCORE_COLUMNS; none where the job has no model (a group without data)."""
    try:
        model, info = model_archive.load(model_path)
    except model_archive.ModelFileError as error:
        print(f"no transfer scores: {error}")
        return pd.DataFrame(columns=SCORE_COLUMNS)
    method = methods.get(keys["method"])
    split = Split(templates, index, keys["standoff"])
    if len(split) == 0:
        return pd.DataFrame(columns=SCORE_COLUMNS)
    if method.reads_cloud:
        split.clouds = CloudHypotheses.from_files(
            split.rows, views, grasps, {key: info["settings"][key] for key in CLOUD_SETTINGS})
    scores = method.kind.score(model, split.batch(), config["training"]["device"])
    job = pd.read_parquet(scores_path)
    transfer = kept_scores(split, "test", scores, -1).assign(**keys)[SCORE_COLUMNS]
    return pd.concat([job[job["split"] == "train"], transfer], ignore_index=True)


def gap_rows(own: pd.DataFrame, other: pd.DataFrame, name: str, settings: dict,
             seed: int) -> list[dict]:
    """One metric's rows of the table: per (group, stand-off, method) of the per-set rows
    `own` (the run's test objects) and `other` (the transfer set's), each one's value with its
    interval and the gap own − other, resampled independently."""
    column = PEER_METRICS[name]
    found = [summarize_metrics(rows, [column], settings, seed + k)[1]
             for k, rows in enumerate((own, other))]
    counts = [rows.groupby(["group", "standoff"])["object"].nunique() for rows in (own, other)]
    rows = []
    for key in sorted(set(found[0]) & set(found[1])):
        objects = [int(c.get(key, 0)) for c in counts]
        for method in in_registry_order({m for m, _ in found[0][key]} & {m for m, _ in
                                                                         found[1][key]}):
            (a, again_a), (b, again_b) = (f[key][method, column] for f in found)
            row = {"metric": name, "group": key[0], "standoff": key[1], "method": method}
            for side, value, again, n in (("in", a, again_a, objects[0]),
                                          ("transfer", b, again_b, objects[1])):
                low, high = (percentile_interval(again, settings["confidence"])
                             if n >= MIN_OBJECTS else (np.nan, np.nan))
                row |= {side: value, f"{side}_low": low, f"{side}_high": high,
                        f"{side}_objects": n}
            low, high = (percentile_interval(again_a - again_b, settings["confidence"])
                         if min(objects) >= MIN_OBJECTS else (np.nan, np.nan))
            rows.append(row | {"gap": a - b, "gap_low": low, "gap_high": high})
    return rows


def transfer_table(rows: pd.DataFrame, standoff: int, metric: str) -> pd.DataFrame:
    """One metric of the table at a stand-off: a row per method, a column per group, each
    cell "in-distribution · transfer · gap", each with its interval (or TOO_FEW)."""
    part = rows[(rows["metric"] == metric) & (rows["standoff"] == standoff)]

    cells = {}
    for r in part.to_dict("records"):
        if min(r["in_objects"], r["transfer_objects"]) < MIN_OBJECTS:
            cells[r["method"], r["group"]] = (f"{r['in']:.2f} · {r['transfer']:.2f} · gap "
                                              f"{r['gap']:+.2f} ({TOO_FEW})")
        else:
            cells[r["method"], r["group"]] = " · ".join([
                number(r["in"], r["in_low"], r["in_high"]),
                number(r["transfer"], r["transfer_low"], r["transfer_high"]),
                "gap " + number(r["gap"], r["gap_low"], r["gap_high"], "+")])
    columns = [*GROUPS, ALL_GROUPS]
    table = {label(m): {g.capitalize(): cells.get((m, g), "n/a") for g in columns}
             for m in in_registry_order(part["method"].unique())}
    return pd.DataFrame(table, index=[g.capitalize() for g in columns]).T


# A transfer set is often a few objects a group: the groups together, each object's sets
# scored by its own group's models, give the interval a group alone cannot.
ALL_GROUPS = "all"


def pooled(rows: pd.DataFrame) -> pd.DataFrame:
    """Per-set rows and the same rows once more as the group ALL_GROUPS."""
    return pd.concat([rows, rows.assign(group=ALL_GROUPS)], ignore_index=True)


def read_all(paths) -> pd.DataFrame:
    frames = [pd.read_parquet(path) for path in paths]
    return pd.concat([f for f in frames if len(f)] or frames[:1], ignore_index=True)


def write_table(args) -> Logged:
    settings, seed = args.config["evaluation"], args.config["seed"]
    own = pd.read_parquet(args.sets)
    transfer_sets = [score_file_sets(pd.read_parquet(path), settings["precision_at"])
                     for path in args.transfer_scores]
    transfer = pd.concat([t for t in transfer_sets if len(t)] or transfer_sets[:1],
                         ignore_index=True)
    pairs = {"top-1": (own[own["split"] == "test"], transfer[transfer["split"] == "test"]),
             "executed success": (read_all(args.executions),
                                  read_all(args.transfer_executions)),
             "closed-loop success": (read_all(args.closed_loop),
                                     read_all(args.transfer_closed_loop))}
    rows = pd.DataFrame([row for name, (a, b) in pairs.items() if len(a) and len(b)
                         for row in gap_rows(pooled(a), pooled(b), name, settings, seed)])
    io.write_csv(args.csv, rows)
    standoffs = sorted(rows["standoff"].unique()) if len(rows) else []
    name = args.config["transfer"]["name"]
    io.write_text(args.md, "\n".join(
        markdown(transfer_table(rows, standoff, metric),
                 f"{metric}: the run's test objects · {name} · gap [95% intervals over "
                 f"objects], stand-off {standoff}")
        for standoff in standoffs for metric in pairs) or "no transfer set was scored\n")
    return Logged(metrics={f"{r.metric}/{r.method}/{r.group}/gap": r.gap
                           for r in rows.itertuples()})


def run(args) -> Logged:
    if args.step == "table":
        return write_table(args)
    keys = {"method": args.method, "group": args.group, "standoff": args.standoff,
            "fold": args.fold, "seed": args.seed}
    table = transfer_scores(args.model, args.scores, args.templates, args.index, args.views,
                            args.grasps, args.config, keys)
    io.write_parquet(args.out, table)
    return Logged(metrics={"transfer_hypotheses": int((table["split"] == "test").sum())})
