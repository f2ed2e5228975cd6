"""The scale model's arithmetic on a results folder written here (benchmarks/scale_model.py)."""

import importlib.util
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from topgrasp import phases
from topgrasp.config import load_config_file
from topgrasp.sources import list_objects

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("scale_model", ROOT / "benchmarks" / "scale_model.py")
scale_model = importlib.util.module_from_spec(spec)
spec.loader.exec_module(scale_model)


def write_benchmark(path: Path, seconds: float, cpu: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("s\th:m:s\tmax_rss\tcpu_time\n" f"{seconds}\t0:00:01\t1.0\t{cpu}\n")


def write_stats(results: Path, hypotheses: dict) -> None:
    """A dataset statistics file: `hypotheses` training rows per group."""
    rows = [f"{group},train,2,4,{n},1,0.1" for group, n in hypotheses.items()]
    (results / "dataset").mkdir(parents=True, exist_ok=True)
    (results / "dataset" / "stats.csv").write_text(
        "group,split,objects,sets,hypotheses,positives,data_ratio\n" + "\n".join(rows) + "\n")


def test_jobs_cost_their_wall_seconds_and_training_is_projected_per_method(tmp_path):
    config = load_config_file(ROOT / "config" / "smoke.yaml")
    config["training"]["methods"] = ["cnn", "lambdarank"]
    config["training"]["classifier"] = {**config["training"]["classifier"], "epochs": 2}
    objects = list_objects(config)["object"]
    for name in objects:
        # Snakemake's cpu_time misses the end of long jobs: the model must read `s`.
        write_benchmark(tmp_path / "benchmarks" / "simulate" / f"{name}.tsv", 12.0, 3.0)
    # cnn: 2 passes, 2 folds: a group of 640 rows makes 2·ceil(2·320/64) + ceil(2·640/64) = 40
    # steps, one of 1280 rows 80; its jobs cost 5 s + 0.5 s a step.
    write_stats(tmp_path, {"bottles": 640, "small": 1280, "medium": 640, "large": 640})
    train = tmp_path / "benchmarks" / "train"
    write_benchmark(train / "cnn_small_standoff0_fold0_seed0.tsv", 45, 1)
    write_benchmark(train / "cnn_bottles_standoff0_fold0_seed0.tsv", 25, 1)
    write_benchmark(train / "lambdarank_small_standoff0_fold0_seed0.tsv", 10, 1)
    assert scale_model.training_work(config, "cnn", 640) == 40
    assert scale_model.training_work(config, "lambdarank", 640) == 640
    table, _, _, _ = scale_model.project(tmp_path, config, config, {"simulate": 2.0},
                                         {"simulate": 2.0})
    rows = table.set_index("stage")
    assert rows.loc["simulate", "core-h measured"] == pytest.approx(12.0 * len(objects) / 3600)
    assert rows.loc["simulate", "core-h target"] == pytest.approx(12.0 * len(objects) / 3600)
    jobs = scale_model.training_jobs(config)
    repeats = len(config["training"]["standoffs"]) * len(config["training"]["seeds"])
    assert sorted({method for method, _ in jobs}) == ["cnn", "lambdarank"]
    assert len(jobs) == 2 * 4 * repeats
    # The target is the measured config: each group's templates as measured, LambdaRank at
    # 10 s per 1280 rows.
    cnn = 25 + 45 + 25 + 25
    lambdarank = 10 / 1280 * (640 + 1280 + 640 + 640)
    assert rows.loc["train", "core-h target"] == pytest.approx((cnn + lambdarank) * repeats / 3600)
    # Methods the run did not train take the line of those whose work is counted alike:
    # ranking (steps) cnn's, the forest (rows) LambdaRank's.
    training = config["training"]
    other = {**config, "training": {**training, "methods": ["ranking", "forest"],
                                    "ranking": {**training["ranking"], "epochs": 2}}}
    table, _, _, _ = scale_model.project(tmp_path, config, other, {}, {})
    projected = table.set_index("stage").loc["train", "core-h target"]
    assert projected == pytest.approx((cnn + lambdarank) * repeats / 3600)


TEST_GROUPS = ["bottles", "small", "medium", "large"]


def write_test_sets(results: Path) -> None:
    """stats.csv of a run whose groups have one test object of 3 test sets each."""
    (results / "dataset").mkdir(parents=True)
    pd.DataFrame({"group": TEST_GROUPS, "split": "test", "objects": 1, "sets": 3}).to_csv(
        results / "dataset" / "stats.csv")


def executed_picks(group: str) -> list[dict]:
    """A group's rows of execution.csv: cnn, the forest and the oracle pick grasps 0, 1, 2
    of its 3 test sets; random 0, 5, 6."""
    picked = [("cnn", [0, 1, 2]), ("forest", [0, 1, 2]), ("oracle", [0, 1, 2]),
              ("random", [0, 5, 6])]
    return [{"method": method, "group": group, "object": group, "grasp_id": g}
            for method, grasps in picked for g in grasps]


def execute_jobs(group: str) -> list[tuple[str, int]]:
    """A group's execute jobs and the grasps each executed (the store has the rest)."""
    return [(f"cnn_{group}_standoff0_fold0_seed0", 3),
            (f"forest_{group}_standoff0_fold0_seed0", 0),
            (f"references_{group}_standoff0_fold0", 2)]


def closed_loop_picks(group: str, views: int, trials: int) -> pd.DataFrame:
    """A group's closed-loop job: cnn, the forest and random at each view, all at one pose."""
    return pd.DataFrame({"method": ["cnn", "forest", "random"] * views, "group": group,
                         "standoff": 0, "fold": 0, "seed": 0, "hypotheses": 5,
                         "set": np.repeat([f"{group}/{v}" for v in range(views)], 3),
                         "trials": trials, **{c: 0.0 for c in scale_model.POSE_COLUMNS}})


def test_execution_is_projected_from_the_trials_each_job_made(tmp_path):
    """A run projected onto its own config costs what it measured: execute and the closed
    loop 2 s a job and 0.1 s a trial, the trials those of the distinct picks; as the code
    before the shared store did, every pick's."""
    config = load_config_file(ROOT / "config" / "smoke.yaml")
    config["training"]["methods"] = ["cnn", "forest"]
    trials = config["execution"]["trials"]
    results = tmp_path / "results"
    write_test_sets(results)
    rows, logs = [], tmp_path / "logs" / "execute"
    logs.mkdir(parents=True)
    for k, group in enumerate(TEST_GROUPS):
        rows += executed_picks(group)
        for job, tried in execute_jobs(group):
            (logs / f"{job}.log").write_text(f"3 picks, {tried} grasps executed here\n")
            write_benchmark(results / "benchmarks" / "execute" / f"{job}.tsv",
                            2 + 0.1 * tried * trials, 1)
        # The closed loop: 2 views; in every other group the models and random pick the
        # same pose at the first view, and the models at the second.
        views = config["closed_loop"]["views"]
        loop = closed_loop_picks(group, views, trials)
        loop["pos_x"] = [0.0, 0.0, 0.0, 0.0, 0.0, 1.0] if k % 2 == 0 else np.arange(6.0)
        distinct = len(loop.drop_duplicates(["set", *scale_model.POSE_COLUMNS]))
        (results / "closed_loop").mkdir(exist_ok=True)
        loop.to_parquet(results / "closed_loop" / f"{group}_standoff0_fold0_seed0.parquet")
        write_benchmark(results / "benchmarks" / "closed_loop"
                        / f"{group}_standoff0_fold0_seed0.tsv", 2 + 0.1 * distinct * trials, 1)
    pd.DataFrame(rows).to_csv(results / "execution.csv")
    (results / "execution" / "trials").mkdir(parents=True)  # the run shared its picks
    after = scale_model.project_execution(results, config, config, True, list_objects(config))
    measured = {stage: scale_model.job_seconds(results, stage).sum()
                for stage in ("execute", "closed_loop")}
    assert after["execute"].sum() == pytest.approx(measured["execute"])
    assert after["closed_loop"].sum() == pytest.approx(measured["closed_loop"])
    before = scale_model.project_execution(results, config, config, False,
                                              list_objects(config))
    assert before["execute"].sum() == pytest.approx(12 * 2 + 0.1 * 4 * 12 * trials)
    assert before["closed_loop"].sum() == pytest.approx(4 * 2 + 0.1 * 4 * 3 * views * trials)


def test_execution_is_projected_from_the_phases_each_job_logged(tmp_path):
    """Jobs whose logs carry `seconds by phase` are projected from them: a run projected onto
    its own config costs what it measured, and a target that trains a method the run did
    not scores its views at the measured methods' mean cost per view."""
    config = load_config_file(ROOT / "config" / "smoke.yaml")
    config["training"]["methods"] = ["cnn", "forest"]
    trials, views = config["execution"]["trials"], config["closed_loop"]["views"]
    named = scale_model.group_counts(list_objects(config))
    results = tmp_path / "results"
    write_test_sets(results)
    rows = []
    for group in TEST_GROUPS:
        rows += executed_picks(group)
        for job, tried in execute_jobs(group):
            job_phases = {"objects": 0.05 * named[group], "store": 0.02,
                          "trials": 0.1 * tried * trials}
            log = tmp_path / "logs" / "execute" / f"{job}.log"
            log.parent.mkdir(parents=True, exist_ok=True)
            log.write_text(f"3 picks, {tried} grasps executed here\n"
                           + phases.Phases(job_phases).line() + "\n")
            write_benchmark(results / "benchmarks" / "execute" / f"{job}.tsv",
                            1 + sum(job_phases.values()), 1)
        # The closed loop: every view's two models and random pick three distinct poses.
        loop = closed_loop_picks(group, views, trials)
        loop["pos_x"] = np.arange(3.0 * views)
        job = f"{group}_standoff0_fold0_seed0"
        (results / "closed_loop").mkdir(exist_ok=True)
        loop.to_parquet(results / "closed_loop" / f"{job}.parquet")
        job_phases = {"views": 0.3 * views, "candidates": 0.2 * views,
                      "score cnn": 0.05 * views, "score forest": 0.01 * views,
                      "trials": 0.1 * 3 * views * trials}
        log = tmp_path / "logs" / "closed_loop" / f"{job}.log"
        log.parent.mkdir(parents=True, exist_ok=True)
        log.write_text(phases.Phases(job_phases).line() + "\n")
        write_benchmark(results / "benchmarks" / "closed_loop" / f"{job}.tsv",
                        2 + sum(job_phases.values()), 1)
    pd.DataFrame(rows).to_csv(results / "execution.csv")
    (results / "execution" / "trials").mkdir(parents=True)
    objects = list_objects(config)
    own = scale_model.project_execution(results, config, config, True, objects)
    for stage in ("execute", "closed_loop"):
        measured = scale_model.job_seconds(results, stage).sum()
        assert own[stage].sum() == pytest.approx(measured)
    # Ranking was not measured: it scores at the mean of cnn's and the forest's 0.03 s a
    # view, and its pick counts as distinct at the measured share (3 of 3 pickers).
    wider = {**config, "training": {**config["training"],
                                    "methods": ["cnn", "forest", "ranking"]}}
    more = scale_model.project_execution(results, config, wider, True, objects)
    extra = 4 * views * (0.03 + 0.1 * trials)
    assert more["closed_loop"].sum() == pytest.approx(own["closed_loop"].sum() + extra)


def test_phases_are_timed_printed_and_read_back():
    timed = phases.Phases()
    for _ in range(2):
        with timed.timed("trials"):
            pass
    timed["views"] += 1.5
    found = phases.parse("pybullet build time\n" + phases.Phases({"x": 9.0}).line() + "\n"
                         + timed.line())
    assert set(found) == {"trials", "views"}
    assert found["views"] == 1.5 and 0 <= found["trials"] < 0.01
    assert phases.parse("no such line") == {}


def test_a_group_at_the_objects_its_verdict_needs_costs_their_data_jobs(tmp_path):
    """objects_at keeps each group's mix of objects (copies of its first ones where it needs
    more); the data stages then cost per object as measured, and needed_counts reads the
    headline row of differences.csv."""
    config = load_config_file(ROOT / "config" / "smoke.yaml")
    base = list_objects(config)
    counts = base["group"].value_counts()
    group = counts.index[0]
    bigger = scale_model.objects_at(base, {group: 2 * counts[group] + 1})
    part = bigger[bigger["group"] == group]
    assert len(part) == 2 * counts[group] + 1 and part["object"].is_unique
    assert part["source"].value_counts().to_dict() == {
        source: n * 2 + (source == part["source"].iloc[0])
        for source, n in base[base["group"] == group]["source"].value_counts().items()}
    assert (bigger["group"] != group).sum() == (base["group"] != group).sum()
    for name in base["object"]:
        write_benchmark(tmp_path / "benchmarks" / "simulate" / f"{name}.tsv", 12.0, 1.0)
    write_stats(tmp_path, {"bottles": 640, "small": 640, "medium": 640, "large": 640})
    table, _, _, _ = scale_model.project(tmp_path, config, config, {}, {},
                                         target_objects=bigger)
    simulate = table.set_index("stage").loc["simulate"]
    assert simulate["jobs target"] == len(bigger)
    assert simulate["core-h target"] == pytest.approx(12.0 * len(bigger) / 3600)
    (tmp_path / "evaluation").mkdir()
    pd.DataFrame([
        {"group": "small", "standoff": 0, "method": "ranking", "comparator": "cnn",
         "protocol": "cross-validated", "objects": 40, "objects_for_0.03": 77.0,
         "objects_for_0.05": 28.0},
        {"group": "small", "standoff": 0, "method": "ranking", "comparator": "forest",
         "protocol": "cross-validated", "objects": 40, "objects_for_0.03": 1.0,
         "objects_for_0.05": 1.0}]).to_csv(tmp_path / "evaluation" / "differences.csv")
    needed = scale_model.needed_counts(tmp_path)
    assert needed.loc["small"].to_dict() == {"objects": 40, "±0.03": 77.0, "±0.05": 28.0}
