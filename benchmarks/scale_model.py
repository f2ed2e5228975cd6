"""Scale model: per-object cost of each stage from a finished run, projected to other configs.

Reads Snakemake's benchmark files (results/benchmarks/{rule}/*.tsv, one per job) and the
output sizes of a finished run of `--measured` (default config/config.yaml), and projects each
stage to every `--target` (default config/study.yaml and config/paper.yaml).

A job's cost is its wall seconds (the files' `s`), read as core-seconds: measure a run made
with no more jobs than cores (`-j2` here) on an otherwise idle machine, where every job, on
one thread, owns a core. Not the files' `cpu_time`: Snakemake samples a job's process tree
every 0.5 s for 15 s and then every 30 s, and keeps the last sample, so it misses the end of
every job longer than 15 s (on the default run, 388 CPU s of data jobs against 542 s that
/usr/bin/time measured for the whole run, and 535 wall job-seconds).

A data job costs a fixed part f (interpreter, imports, run record: bench_startup.py's figures
per stage, read from results/bench/startup.json when that benchmark has run, else 0) and
work that grows with the settings. A run made by the code before the start-up work
(`--measured-code before`) has its jobs' "before" fixed cost taken off, and every projection
adds this code's ("after"):

| stage | work per object grows with |
|---|---|
| preprocess | nothing (one mesh) |
| render | views |
| grasps | grasp hypotheses (contact points x rolls x 2 stand-offs) |
| simulate | hypotheses x trials |
| templates | views x hypotheses |
| train (per job) | its optimizer steps (CNN-type methods), else its training templates |
| execute (per job) | its group's objects, its fold's test objects, its new picks x trials |
| closed_loop (per job) | views, views x methods, distinct poses a view x views x trials |

simulate's trials are those the run made (the trained stand-offs' grasps; read from the
measured run's robustness files, so a run made before only the trained stand-offs were
simulated is measured right). execute and the closed loop are projected from their jobs'
phases, the `seconds by phase` line of each log (topgrasp.phases): execute's `other`
(start-up) per job, `objects` per object its group names, `store` per test object of its
fold, `trials` per trial (per group); the closed loop's `other` per job, `views` +
`candidates` per view (per group), `score METHOD` per view of each method the target trains
(one not measured at the measured methods' mean), `trials` per trial (per group). A job's
trials come from its log ("M grasps executed here": the shared store of executed grasps) or,
in a run made before the store, from its picks. A target's picks are its test sets (the
measured sets per test object of each group, scaled by views) x stand-offs x (methods x
seeds + the 2 references), of which the measured run's share among the target's methods is
distinct; the closed loop's, its test objects x `closed_loop.views` x (methods + 1) a
(stand-off, seed), of which the measured share of distinct poses. A run whose logs lack the
phases (the code before them) is projected as before: execute a start-up (its quickest job,
start_up_fit) plus its trials, the closed loop a line through its jobs' trials.
`--code before` projects a target as the code before the store did (both stand-offs
simulated, every pick executed): the figures to check against a run made then.

Per-object costs spread widely (bench_population.py: a simulate job costs what its object's
successful trials cost), and a target's objects are not mixed like the measured ones (the
study config has 9 times the random blobs), so each object is projected from the measured
objects of its own kind, (source, group), and a kind the measured run lacks from all its
objects. Besides the core-hours, the table gives each stage's median, 90th percentile and
longest measured job and the target's median and longest (the costliest measured object with
the target's settings): on many cores the longest job, not the mean, bounds a stage's wall
time.

Training is counted per job (methods x groups x stand-offs x folds x seeds, the methods
resolved as the Snakefile does), each from the measured jobs of its method: a fixed part plus
a part that grows with the job's work, fitted as a line through the method's measured jobs. A
CNN-type job's work is its optimizer steps, which the config sets (`steps` per model, or
`epochs` passes over each model's training templates, so that groups of other sizes do other
work); the forest's and LambdaRank's is the group's training templates, projected from the
measured ones per training object.

Disk is scaled the same way from the sizes of each output folder. Prints Markdown tables.

    python benchmarks/scale_model.py [--results results] [--measured config/config.yaml]
        [--target config/study.yaml config/paper.yaml] [--code before]
        [--check execute=5887 closed_loop=2882 ...]   (measured job-seconds of the last target)
        [--check-run <a run of the last target>/results]   (the same, read from its benchmarks)
    python benchmarks/scale_model.py --results <study>/results --measured config/study.yaml \
        --objects-needed   (the cost of a study with the objects each group's verdict needs)
"""

import argparse
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

from topgrasp import methods, phases
from topgrasp.comparisons import HEADLINE_COMPARATOR, NEEDED_WIDTHS
from topgrasp.config import load_config_file
from topgrasp.evaluate import HEADLINE
from topgrasp.geometry import POSE_COLUMNS
from topgrasp.methods import OURS
from topgrasp.methods.cnn import steps
from topgrasp.sources import GROUPS, list_objects

ROOT = Path(__file__).resolve().parents[1]
DATA_STAGES = ("preprocess", "render", "grasps", "simulate", "templates")


def work(config: dict, simulated_standoffs: int | None = None) -> dict:
    """Units of work per object (per job for train) of each data stage under `config`;
    simulate tries the grasps of `simulated_standoffs` stand-offs (default: the trained)."""
    views = config["views"]["count"]
    hypotheses = config["grasps"]["contact_points"] * config["grasps"]["rolls"] * 2
    tried = hypotheses / 2 * (simulated_standoffs or len(config["training"]["standoffs"]))
    return {"preprocess": 1.0, "render": views, "grasps": hypotheses,
            "simulate": tried * config["simulation"]["trials"],
            "templates": views * hypotheses, "train": 1.0}


def simulated_trials(results: Path) -> float | None:
    """Trials per object that the measured run's simulate jobs made (None: no files)."""
    files = sorted((results / "robustness").glob("*.parquet"))
    if not files:
        return None
    return sum(pd.read_parquet(f, columns=["trials"])["trials"].sum() for f in files) / len(files)


# Output folder -> the stage whose work its size follows.
DISK = {"meshes": "preprocess", "views": "render", "grasps": "grasps",
        "robustness": "simulate", "templates": "templates", "dataset": "templates"}


def training_jobs(config: dict) -> list:
    """(method, group) of each training job of `config` (stand-offs x folds x partitions x
    seeds of each)."""
    training, split = config["training"], config["split"]
    repeats = (len(training["standoffs"]) * split["folds"] * split["repeats"]
               * len(training["seeds"]))
    return [(method, group) for method in methods.configured(training) for group in GROUPS
            for _ in range(repeats)]


def training_work(config: dict, method: str, hypotheses: float) -> float:
    """What a training job's cost grows with. A method with a step budget (a config block
    with `steps`: the CNN-type methods) costs its optimizer steps, summed over its fold models
    and the final one (cnn.steps: `steps` each, or `epochs` passes over each model's rows);
    any other (the forest, LambdaRank) its `hypotheses` training rows."""
    block = step_block(config, method)
    if block is None:
        return float(hypotheses)
    folds = config["training"]["cv_folds"]
    return float(folds * steps(block, hypotheses * (folds - 1) / folds)
                 + steps(block, hypotheses))


def step_block(config: dict, method: str) -> dict | None:
    """The method's config block with a step budget (`steps`: the CNN-type methods), or
    None (the forest, LambdaRank, the antipodal planner: their cost grows with the rows)."""
    training = config["training"]
    return next((training[name] for name in methods.get(method).config
                 if "steps" in training.get(name, {})), None)


def group_counts(objects: pd.DataFrame) -> pd.Series:
    return objects["group"].value_counts().reindex(GROUPS, fill_value=0)


def training_rows(results: Path, measured: dict, target: dict,
                  target_objects: pd.DataFrame) -> tuple[pd.Series, pd.Series]:
    """Training hypotheses per group: measured (the run's dataset statistics) and projected to
    `target` with `target_objects`: scaled by its training objects per group (objects x
    (1 - test fraction), or with k folds objects x (k - 1) / k) and its templates per object,
    each against the measured config's. A run measured with folds: its jobs' mean training
    rows."""
    def training_objects(config, objects):
        groups = group_counts(objects)
        folds = config["split"]["folds"]
        return groups * (1 - config["split"]["test_fraction"] if folds == 1
                         else (folds - 1) / folds)

    stats = pd.read_csv(results / "dataset" / "stats.csv")
    folds = measured["split"]["folds"]
    if folds == 1:
        rows = stats[stats["split"] == "train"].set_index("group")["hypotheses"]
    else:  # each fold trains on the other k - 1 folds' rows
        rows = stats.groupby("group")["hypotheses"].sum() * (folds - 1) / folds
    scale = work(target)["templates"] / work(measured)["templates"]
    ratio = (training_objects(target, target_objects)
             / training_objects(measured, list_objects(measured)).replace(0, np.nan))
    return rows, (rows * ratio * scale).reindex(GROUPS).fillna(0)


def project_training(seconds: pd.Series, results: Path, measured: dict, target: dict,
                     target_objects: pd.DataFrame) -> np.ndarray:
    """Projected seconds of every target training job: per method, a fixed part plus a part
    that grows with its work (training_work), fitted on the measured jobs of that method (a
    line through its groups' jobs; through zero where they all did the same work); a method
    not measured at the mean line of the measured methods whose work is counted alike (steps,
    or rows: step_block), else of all jobs per unit of work. A benchmark file is
    {method}_{group}_standoff{s}_fold{f}_seed{n} (a method's name may hold "_", a group's not)."""
    measured_rows, target_rows = training_rows(results, measured, target, target_objects)
    parts = seconds.index.str.rsplit("_", n=4)
    jobs = pd.DataFrame({"method": parts.str[0], "group": parts.str[1], "s": seconds.values})
    jobs["work"] = [training_work(measured, m, measured_rows.get(g, 0))
                    for m, g in zip(jobs["method"], jobs["group"], strict=True)]
    fits = {method: line_fit(part["work"].to_numpy(), part["s"].to_numpy())
            for method, part in jobs.groupby("method")}
    def alike(method: str) -> tuple[float, float]:
        lines = [fits[m] for m in fits
                 if (step_block(measured, m) is None) == (step_block(target, method) is None)]
        return (tuple(np.mean(lines, axis=0)) if lines
                else (0.0, jobs["s"].sum() / jobs["work"].sum()))

    return np.array([fixed + per_work * training_work(target, method, target_rows[group])
                     for method, group in training_jobs(target)
                     for fixed, per_work in [fits.get(method) or alike(method)]])


def line_fit(work: np.ndarray, seconds: np.ndarray) -> tuple[float, float]:
    """(fixed, per unit of work) of a line through the jobs; through zero where the line
    would not have both parts positive (or all jobs did the same work)."""
    if len(set(work)) > 1:
        slope, intercept = np.polyfit(work, seconds, 1)
        if slope > 0 and intercept > 0:
            return intercept, slope
    return 0.0, seconds.sum() / max(work.sum(), 1e-9)


def start_up_fit(work: np.ndarray, seconds: np.ndarray) -> tuple[float, float]:
    """(fixed, per unit of work) of jobs whose cost is a start-up and their work: the fixed
    part the quickest job's seconds (a job that did nothing costs its start-up alone), the
    rest spread over the work. A line through the jobs would mistake the groups' different
    costs per unit of work for a fixed part."""
    fixed = float(seconds.min())
    return fixed, (seconds.sum() - len(seconds) * fixed) / max(work.sum(), 1e-9)


def execute_trials(results: Path, seconds: pd.Series, trials: int) -> pd.Series:
    """The trials each measured execute job made: its log's "M grasps executed here" x
    trials (the store), else (a run before the store) its picks x trials."""
    logs = results.parent / "logs" / "execute"
    done = {}
    for job in seconds.index:
        log = logs / f"{job}.log"
        said = re.search(r"(\d+) grasps executed here", log.read_text()) if log.exists() else None
        if said:
            done[job] = int(said.group(1)) * trials
            continue
        # {method}_{group}_standoff{s}_fold{f}_seed{n}, or references_{group}_..._fold{f}
        method = "references" if job.startswith("references_") else job.rsplit("_", 4)[0]
        path = results / "execution" / method / f"{job.removeprefix(method + '_')}.parquet"
        done[job] = len(pd.read_parquet(path, columns=["set"])) * trials
    return pd.Series(done)


def closed_loop_trials(results: Path, seconds: pd.Series, shared: bool) -> pd.Series:
    """The trials each measured closed-loop job made: its picks' trials, once per distinct
    hand pose of a view where the run shares them (`shared`)."""
    done = {}
    for job in seconds.index:
        table = pd.read_parquet(results / "closed_loop" / f"{job}.parquet")
        if shared:
            table = table.drop_duplicates(["set", *POSE_COLUMNS])
        done[job] = table["trials"].sum()
    return pd.Series(done)


REFERENCES = {"execute": ("oracle", "random"), "closed_loop": ("random",)}


def distinct_shares(results: Path, chosen: list | None = None) -> tuple[float, float]:
    """The measured run's share of distinct executed picks (per object and grasp) and of
    distinct closed-loop poses (per view), among all picks of the methods `chosen` (those a
    target trains; every measured method where the run trained none of them) and the
    references."""
    executed = pd.read_csv(results / "execution.csv")
    loop = pd.concat([pd.read_parquet(f) for f in sorted((results / "closed_loop")
                                                          .glob("*.parquet"))])
    loop = loop[loop["hypotheses"] > 0]
    shares = []
    for table, stage, keys in ((executed, "execute", ["object", "grasp_id"]),
                               (loop, "closed_loop", ["group", "standoff", "fold", "seed",
                                                      "set", *POSE_COLUMNS])):
        learned = set(table["method"]) - set(REFERENCES[stage])
        kept = learned & set(chosen or learned) or learned
        table = table[table["method"].isin([*kept, *REFERENCES[stage]])]
        shares.append(len(table.drop_duplicates(keys)) / max(len(table), 1))
    return shares[0], shares[1]


def job_phases(results: Path, stage: str, seconds: pd.Series) -> pd.DataFrame | None:
    """Each measured job's seconds by phase (the `seconds by phase` line of its log,
    topgrasp.phases) and `other`, its benchmark seconds less them (start-up, waiting for
    another job's lock); None where a job's log lacks the line (a run of the code before)."""
    rows = {}
    for job, total in seconds.items():
        log = results.parent / "logs" / stage / f"{job}.log"
        found = phases.parse(log.read_text()) if log.exists() else {}
        if not found:
            return None
        rows[job] = {**found, "other": max(total - sum(found.values()), 0.0)}
    return pd.DataFrame(rows).T.fillna(0.0)


def job_group(job: str) -> str:
    """The group of a job's name: {group}_standoff..., {method}_{group}_standoff... or
    references_{group}_standoff... (a method's name may hold "_", a group's not)."""
    return job.split("_standoff")[0].rsplit("_", 1)[-1]


def per_group(numerator: pd.Series, denominator: pd.Series) -> pd.Series:
    """numerator / denominator summed over each group's jobs (0 where it did nothing)."""
    groups = numerator.index.map(job_group)
    totals = numerator.groupby(groups).sum() / denominator.groupby(groups).sum()
    return totals.replace([np.inf, -np.inf], np.nan).reindex(GROUPS).fillna(
        numerator.sum() / max(denominator.sum(), 1e-9))


def test_objects(config: dict, objects: pd.DataFrame) -> pd.Series:
    """A target's test objects per group: every object once with folds, else the test
    fraction of them, at least one each way (as dataset.split_objects deals them)."""
    groups = group_counts(objects)
    if config["split"]["folds"] > 1:
        return groups
    return (groups * config["split"]["test_fraction"]).round().clip(1, (groups - 1).clip(1))


def project_execution(results: Path, measured: dict, target: dict, shared: bool,
                      target_objects: pd.DataFrame) -> dict:
    """Projected seconds of the target's execute and closed-loop jobs ({stage: array}) from
    the measured jobs' phases (execute: project_execute; closed loop: project_closed_loop),
    or, for a run whose logs lack them, a line through the measured jobs' trials
    (execute_trials, closed_loop_trials); `shared`: the target executes each distinct pick
    once (the store), in the measured run's share among the target's methods."""
    stats = pd.read_csv(results / "dataset" / "stats.csv")
    parts = stats if measured["split"]["folds"] > 1 else stats[stats["split"] == "test"]
    tested = parts.groupby("group")[["sets", "objects"]].sum()
    sets_per_object = (tested["sets"] / tested["objects"].replace(0, np.nan)
                       ).reindex(GROUPS).fillna(0)
    tested_objects = test_objects(target, target_objects)
    target_sets = (sets_per_object * tested_objects * target["views"]["count"]
                   / measured["views"]["count"])
    training = target["training"]
    chosen = methods.configured(training)
    n_methods, seeds = len(chosen), len(training["seeds"])
    standoffs, folds = len(training["standoffs"]), target["split"]["folds"]
    trials = target["execution"]["trials"]
    out = {}
    seconds = job_seconds(results, "execute")
    if seconds.empty:  # a run that stopped before execution
        return out
    execute_share, pose_share = distinct_shares(results, chosen) if shared else (1.0, 1.0)
    executed = execute_trials(results, seconds, measured["execution"]["trials"])
    picks = target_sets * standoffs * (n_methods * seeds + 2) * execute_share * trials
    jobs_per_group = standoffs * folds * (n_methods * seeds + 1)
    measured_phases = job_phases(results, "execute", seconds)
    if measured_phases is not None:
        total = project_execute(measured_phases, executed, group_counts(list_objects(measured)),
                                tested["objects"] / measured["split"]["folds"],
                                group_counts(target_objects), tested_objects / folds,
                                jobs_per_group, picks)
    else:
        fixed, per_trial = start_up_fit(executed.reindex(seconds.index).to_numpy(float),
                                        seconds.to_numpy())
        total = len(GROUPS) * jobs_per_group * fixed + per_trial * picks.sum()
    jobs = len(GROUPS) * jobs_per_group
    out["execute"] = np.full(jobs, total / jobs)
    seconds = job_seconds(results, "closed_loop")
    made = closed_loop_trials(results, seconds, (results / "execution" / "trials").is_dir())
    views = tested_objects * target["closed_loop"]["views"] * standoffs * seeds
    loop_trials = views * (n_methods + 1) * pose_share * trials
    jobs = len(GROUPS) * standoffs * folds * seeds
    measured_phases = job_phases(results, "closed_loop", seconds)
    if measured_phases is not None:
        total = project_closed_loop(measured_phases, made, closed_loop_views(results, seconds),
                                    chosen, views, loop_trials, jobs)
    else:
        fixed, per_trial = line_fit(made.reindex(seconds.index).to_numpy(float),
                                    seconds.to_numpy())
        total = jobs * fixed + per_trial * loop_trials.sum()
    out["closed_loop"] = np.full(jobs, total / jobs)
    return out


def project_execute(measured: pd.DataFrame, executed: pd.Series, named: pd.Series,
                    looked_up: pd.Series, target_named: pd.Series, target_looked_up: pd.Series,
                    jobs_per_group: int, picks: pd.Series) -> float:
    """Seconds of the target's execute jobs from the measured jobs' phases: `other` (start-up)
    a job; reading the group's objects (`objects`) per object a job names (`named`: the
    group's objects); the store's look-ups (`store`) per test object of a job (`looked_up`:
    a fold's); the trials (`trials`) per trial executed, per group; a target's `picks` the
    trials it executes per group."""
    groups = measured.index.map(job_group)
    per_named = measured["objects"].sum() / named.reindex(groups).sum()
    per_lookup = measured.get("store", 0 * measured["other"]).sum() / max(
        looked_up.reindex(groups).sum(), 1e-9)
    per_trial = per_group(measured["trials"], executed.reindex(measured.index))
    per_job = (measured["other"].mean() + per_named * target_named
               + per_lookup * target_looked_up)
    return float((jobs_per_group * per_job + per_trial * picks).sum())


def closed_loop_views(results: Path, seconds: pd.Series) -> pd.Series:
    """The views each measured closed-loop job looked at (its parquet's sets)."""
    return pd.Series({job: pd.read_parquet(results / "closed_loop" / f"{job}.parquet",
                                           columns=["set"])["set"].nunique()
                      for job in seconds.index}, dtype=float)


def project_closed_loop(measured: pd.DataFrame, made: pd.Series, views: pd.Series,
                        chosen: list, target_views: pd.Series, target_trials: pd.Series,
                        jobs: int) -> float:
    """Seconds of the target's closed-loop jobs from the measured jobs' phases: `other`
    (start-up, the models) a job; rendering and the candidates per view, per group; each
    method's scoring per view (`score METHOD`; a method not measured at the measured
    methods' mean); the trials per trial, per group. `target_views`, `target_trials` per
    group; `chosen` the target's methods."""
    per_view = per_group(measured["views"] + measured["candidates"], views)
    scoring = {column.removeprefix("score "): measured[column].sum() / views.sum()
               for column in measured.columns if column.startswith("score ")}
    mean_scoring = np.mean(list(scoring.values())) if scoring else 0.0
    per_view_scoring = sum(scoring.get(method, mean_scoring) for method in chosen)
    per_trial = per_group(measured["trials"], made.reindex(measured.index))
    return float(jobs * measured["other"].mean()
                 + ((per_view + per_view_scoring) * target_views).sum()
                 + (per_trial * target_trials).sum())


def folder_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def job_seconds(results: Path, stage: str) -> pd.Series:
    """Seconds of each job of `stage`, by the benchmark file's name (the object)."""
    files = sorted((results / "benchmarks" / stage).glob("*.tsv"))
    return pd.Series({f.stem: pd.read_csv(f, sep="\t")["s"].iloc[-1] for f in files},
                     dtype=float)


def kinds(objects: pd.DataFrame) -> pd.Series:
    objects = objects.set_index("object")
    return objects["source"] + "/" + objects["group"]


def objects_at(objects: pd.DataFrame, counts: dict) -> pd.DataFrame:
    """`objects` with each group at `counts[group]` objects (a group not named as it is): its
    objects taken in turn, the first ones again (as copies) where it needs more, so that the
    group keeps its mix of sources."""
    parts = []
    for group, part in objects.groupby("group", sort=False):
        n = int(counts.get(group, len(part)))
        chosen = part.iloc[np.arange(n) % len(part)].copy()
        chosen["object"] = [f"{name}#{i // len(part)}" if i >= len(part) else name
                            for i, name in enumerate(chosen["object"])]
        parts.append(chosen)
    return pd.concat(parts, ignore_index=True)


def sampling_interval(variable: pd.Series, fixed: float, factor: float,
                      measured_kinds: pd.Series, target_kinds: pd.Series,
                      resamples: int = 1000, seed: int = 0) -> tuple[float, float]:
    """90 % interval of a data stage's projected total seconds (project_stage) over the
    sampling of the measured objects: each kind's measured objects drawn again with
    replacement (a bootstrap). A few measured objects of a kind whose costs spread widely
    (simulate: an object costs its successful trials) give a wide interval."""
    rng = np.random.default_rng(seed)
    by_kind = {kind: part.to_numpy()
               for kind, part in variable.groupby(measured_kinds.reindex(variable.index))}
    counts, values = target_kinds.value_counts(), variable.to_numpy()
    totals = []
    for _ in range(resamples):
        means = {kind: rng.choice(v, len(v)).mean() for kind, v in by_kind.items()}
        overall = rng.choice(values, len(values)).mean()
        totals.append(sum(n * (fixed + means.get(kind, overall) * factor)
                          for kind, n in counts.items()))
    low, high = np.percentile(totals, [5, 95])
    return float(low), float(high)


def project_stage(variable: pd.Series, fixed: float, factor: float, measured_kinds: pd.Series,
                  target_kinds: pd.Series) -> np.ndarray:
    """Projected seconds of every target object's job: the fixed part plus the mean work of
    the measured objects of its kind (all measured objects for a kind not measured), scaled."""
    by_kind = variable.groupby(measured_kinds.reindex(variable.index)).mean()
    per_object = target_kinds.map(by_kind).fillna(variable.mean()).to_numpy()
    return fixed + per_object * factor


def project(results: Path, measured: dict, target: dict, fixed: dict,
            measured_fixed: dict, code: str = "after",
            target_objects: pd.DataFrame | None = None) -> tuple:
    """Per-stage and disk tables of `target` projected from the measured run; its objects
    `target_objects` (default: the config's own)."""
    if target_objects is None:
        target_objects = list_objects(target)
    measured_kinds, target_kinds = kinds(list_objects(measured)), kinds(target_objects)
    w_measured = work(measured)
    w_measured["simulate"] = simulated_trials(results) or w_measured["simulate"]
    w_target = work(target, simulated_standoffs=2 if code == "before" else None)
    executions = project_execution(results, measured, target, code == "after", target_objects)
    rows = []
    for stage in [*w_measured, *executions]:
        seconds = job_seconds(results, stage)
        if seconds.empty:
            continue
        factor = w_target[stage] / w_measured[stage] if stage in w_measured else np.nan
        row = {"stage": stage, "jobs measured": len(seconds),
               "s per job: median": seconds.median(),
               "p90": seconds.quantile(0.9), "max": seconds.max(),
               "core-h measured": seconds.sum() / 3600, "work factor": factor}
        if stage == "train":
            projected = project_training(seconds, results, measured, target, target_objects)
            longest = projected.max()
        elif stage in executions:
            projected = executions[stage]
            longest = projected.max()
        else:
            f = fixed.get(stage, 0.0)
            variable = (seconds - measured_fixed.get(stage, 0.0)).clip(lower=0)
            projected = project_stage(variable, f, factor, measured_kinds, target_kinds)
            longest = f + variable.max() * factor  # the costliest object seen
            low, high = sampling_interval(variable, f, factor, measured_kinds, target_kinds)
            row.update({"core-h target: 5%": low / 3600, "95%": high / 3600})
        row.update({"jobs target": len(projected), "core-h target": projected.sum() / 3600,
                    "target s per job: median": np.median(projected),
                    "target longest": longest})
        rows.append(row)
    table = pd.DataFrame(rows)
    disk = []
    n_measured, n_target = len(measured_kinds), len(target_kinds)
    for folder, stage in DISK.items():
        size = folder_bytes(results / folder)
        disk.append({"folder": f"results/{folder}", "GB measured": size / 1e9,
                     "GB target": size / n_measured * w_target[stage] / w_measured[stage]
                     * n_target / 1e9})
    return table, pd.DataFrame(disk), n_measured, n_target


def shown(path) -> str:
    """`path` as the printout gives it: relative to the project, or (outside it) its last
    two parts, so that no machine's absolute paths get into docs."""
    path = Path(path).resolve()
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(Path(*path.parts[-2:]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default=str(ROOT / "results"))
    parser.add_argument("--measured", nargs="+", default=[str(ROOT / "config" / "config.yaml")],
                        help="the measured run's config files, as its --configfile")
    parser.add_argument("--target", nargs="+", default=[str(ROOT / "config" / "study.yaml"),
                                                        str(ROOT / "config" / "paper.yaml")])
    parser.add_argument("--startup", default=str(ROOT / "results" / "bench" / "startup.json"),
                        help="fixed cost per stage, written by bench_startup.py")
    parser.add_argument("--measured-code", choices=("before", "after"), default="after",
                        help="which code made the measured run: its fixed cost is taken off")
    parser.add_argument("--code", choices=("before", "after"), default="after",
                        help="project the targets as this code does (before: both stand-offs "
                             "simulated, every pick executed)")
    parser.add_argument("--check", nargs="*", default=[], metavar="STAGE=SECONDS",
                        help="measured job-seconds of the last target, to print the error")
    parser.add_argument("--check-run", metavar="RESULTS",
                        help="a finished run of the last target (its results folder): its "
                             "job-seconds per stage (benchmark files) are the --check figures")
    parser.add_argument("--objects-needed", action="store_true",
                        help="instead of the targets: the measured config with each group at "
                             "the test objects its headline interval needs for ±0.03 and "
                             "±0.05 (the run's evaluation/differences.csv)")
    args = parser.parse_args()
    measured = load_config_file(args.measured)
    startup = Path(args.startup)
    costs = json.loads(startup.read_text()) if startup.exists() else {}
    fixed, measured_fixed = costs.get("after", {}), costs.get(args.measured_code, {})
    print(f"Fixed cost per data job (CPU s), from {startup.name if fixed else 'nowhere: 0'}: "
          + ", ".join(f"{k} {v:.2f}" for k, v in fixed.items())
          + f"; taken off the measured jobs: {args.measured_code}'s\n")
    if args.objects_needed:
        print_objects_needed(Path(args.results), measured, fixed, measured_fixed)
        return
    for target_path in args.target:
        target = load_config_file(target_path)
        table, disk, n_measured, n_target = project(Path(args.results), measured, target,
                                                    fixed, measured_fixed, args.code)
        names = " ".join(Path(p).name for p in args.measured)
        print(f"Measured: {names} ({n_measured} objects) in "
              f"{shown(args.results)}; "
              f"projected: {Path(target_path).name} ({n_target} objects).\n")
        print(table.to_markdown(index=False, floatfmt=".3g"))
        data = table[table["stage"].isin(DATA_STAGES)]
        longest = data.loc[data["target longest"].idxmax()]
        print(f"\nProjected total: {table['core-h target'].sum():.1f} core-hours (measured run: "
              f"{table['core-h measured'].sum():.2f}); data stages "
              f"{data['core-h target'].sum():.1f} core-hours, longest data job "
              f"{longest['target longest']:.0f} s ({longest['stage']}). The data stages spread "
              f"over any number of cores; the {len(training_jobs(target))} training jobs bound the "
              "wall time from below.\n")
        print(disk.to_markdown(index=False, floatfmt=".3g"))
        print(f"\nProjected disk: {disk['GB target'].sum():.0f} GB (measured run: "
              f"{disk['GB measured'].sum():.2f} GB).\n")
    checked = dict(item.split("=") for item in args.check)
    if args.check_run:
        checked |= {stage: seconds.sum() for stage in table["stage"]
                    if not (seconds := job_seconds(Path(args.check_run), stage)).empty}
    if checked:
        print_check(table, checked)


def needed_counts(results: Path) -> pd.DataFrame:
    """Per group, the run's test objects and those its headline difference (OURS − CNN,
    cross-validated, stand-off 0) needs for each interval width (differences.csv)."""
    differences = pd.read_csv(results / "evaluation" / "differences.csv")
    headline = differences[(differences["method"] == OURS)
                           & (differences["comparator"] == HEADLINE_COMPARATOR)
                           & (differences["protocol"] == HEADLINE)
                           & (differences["standoff"] == differences["standoff"].min())]
    columns = {f"objects_for_{w:.2f}": f"±{w:.2f}" for w in NEEDED_WIDTHS}
    return headline.set_index("group")[["objects", *columns]].rename(columns=columns)


def print_objects_needed(results: Path, measured: dict, fixed: dict,
                         measured_fixed: dict) -> None:
    """What a config with the objects each group's verdict needs would cost: the measured
    config with each group at the needed count (objects_at), projected like any target."""
    counts = needed_counts(results)
    print(f"Test objects a ±w interval on OURS − CNN needs per group (from "
          f"{shown(results)}/evaluation/differences.csv):\n")
    print(counts.reindex(GROUPS).to_markdown(floatfmt=".0f"))
    rows, measured_total = [], 0.0
    base = list_objects(measured)
    targets = {"this run": group_counts(base).to_dict(),
               **{w: counts[w].dropna().to_dict() for w in counts.columns[1:]}}
    for name, per_group in targets.items():
        objects = objects_at(base, per_group)
        table, _, _, _ = project(results, measured, measured, fixed, measured_fixed,
                                 target_objects=objects)
        stage = table.set_index("stage")["core-h target"]
        measured_total = table["core-h measured"].sum()
        data = stage.reindex(DATA_STAGES).sum()
        executions = stage.reindex(["execute", "closed_loop"]).fillna(0).sum()
        rows.append({"objects for": name, "objects": len(objects),
                     "data stages, core-h": data, "training, core-h": stage.get("train", 0),
                     "execute + closed loop, core-h": executions,
                     "total, core-h": stage.sum()})
    print("\nThe measured config with those objects (its settings otherwise), projected:\n")
    print(pd.DataFrame(rows).to_markdown(index=False, floatfmt=".1f"))
    print(f"\nMeasured (the run's benchmark files): {measured_total:.1f} core-h. With "
          "partitions (split.repeats > 1) the count is a lower bound: more objects do not "
          "shrink the partitions' part of the spread.")


def print_check(table: pd.DataFrame, measured: dict) -> None:
    """The projection of each stage against its measured job-seconds, with the data stages'
    90 % sampling interval (sampling_interval) and whether the measured lies in it."""
    stages = table.set_index("stage")
    rows = []
    for stage, seconds in measured.items():
        projected, seconds = stages.loc[stage, "core-h target"] * 3600, float(seconds)
        low, high = (stages.loc[stage, column] * 3600 if column in stages else np.nan
                     for column in ("core-h target: 5%", "95%"))
        sampled = (f"[{low:,.0f}, {high:,.0f}]" + (" in" if low <= seconds <= high else " out")
                   if np.isfinite(low) else "")
        rows.append({"stage": stage, "measured job-s": seconds, "projected job-s": projected,
                     "error": f"{projected / seconds - 1:+.0%}",
                     "90 % over the measured objects": sampled})
    print(pd.DataFrame(rows).to_markdown(index=False, floatfmt=".0f"))


if __name__ == "__main__":
    main()
