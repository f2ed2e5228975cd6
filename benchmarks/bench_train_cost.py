"""Where a training job's time goes: one `topgrasp train` job, timed by part.

Runs the CNN and the ranking job of one (group, stand-off 0, seed 0) on the training arrays of
a finished run (`--data`, default results/dataset), each in a fresh process as Snakemake runs
it (one thread, tracked in a temporary MLflow store as in a run), with the real functions
wrapped by timers (exclusive time: a part called inside another counts once):

- start-up: the imports of `topgrasp train` (torch, pandas, topgrasp) before the job begins;
- data: opening the memory-mapped arrays and index, reading fold subsets into memory, and
  gathering each mini-batch from the map into a tensor;
- forward, backward, optimizer: the learning itself (every training step, 3 cross-validation
  models and the final one);
- sampler: the ranking sampler's sampling and updates and the Eq. 7 loss;
- scoring: predict() over held-out folds, the training and the test set; τ and top-1;
- model file and MLflow: the model file, the run's metrics and the model logged to MLflow;
- other: the rest of the job's time.

All in CPU seconds of the job's process (torch on one thread: on an idle core CPU and wall
time agree), so that other work on the machine does not enter the figures.

    python benchmarks/bench_train_cost.py [--group medium] [--data results/dataset]
        [--configfile config/config.yaml]

`--configfile` gives the jobs another config's training settings (e.g. config/study.yaml's
1,500 steps a model against the default's 10 passes), on the same data.

With `--before REV` it times each method's whole job instead, under that git revision and
this checkout side by side (taking turns, best of `--repeat`), and checks that both kept the
same scores.
"""

import argparse
import filecmp
import functools
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# A job should spend most of its time learning: its fixed costs (start-up, MLflow, scoring,
# the model file) at most as much as its optimizer steps, on the default config's data.
LEARNING_TARGET = 0.5
PARTS = ("start-up", "data", "forward", "backward", "optimizer", "sampler", "scoring",
         "model file", "MLflow", "other")


class Timers:
    """Exclusive time per label of wrapped callables."""

    def __init__(self):
        self.total, self.calls, self.stack = defaultdict(float), defaultdict(int), []

    def wrap(self, owner, name: str, label: str) -> None:
        real = getattr(owner, name)

        # wraps: the signature stays visible (torch.export, which MLflow's model logging runs
        # on the CNN's forward, refuses a bare *args wrapper).
        @functools.wraps(real)
        def timed(*args, **kwargs):
            start = time.process_time()
            self.stack.append(0.0)
            try:
                return real(*args, **kwargs)
            finally:
                elapsed = time.process_time() - start
                self.total[label] += elapsed - self.stack.pop()
                self.calls[label] += 1
                if self.stack:
                    self.stack[-1] += elapsed

        setattr(owner, name, timed)


def job(argv: list, out: Path, configfile: str) -> None:
    """In the child process: import, wrap, run the job, write the timings to `out`."""
    start = time.process_time()
    import torch

    from topgrasp import cli, model_archive, networks, optimization, top1, tracking, train
    from topgrasp.config import load_config_file

    imports = time.process_time() - start
    timers = Timers()
    for owner, name, label in [
        (train.Split, "__init__", "data"), (train.Split, "subset", "data"),
        (optimization, "batch", "data"),
        (networks.GraspCNN, "forward", "forward"), (torch.Tensor, "backward", "backward"),
        (torch.optim.Adam, "step", "optimizer"),
        (top1.TopRankSampler, "sample", "sampler"),
        (top1.TopRankSampler, "update", "sampler"), (optimization, "eq7_loss", "sampler"),
        (networks, "predict", "scoring"), (train, "choose_threshold", "scoring"),
        (train, "top1_accuracy", "scoring"), (train, "cv_folds", "scoring"),
        (model_archive, "save", "model file"),
        (tracking, "log_model", "MLflow"), (tracking.JobRun, "metrics", "MLflow"),
        (tracking.JobRun, "params", "MLflow"), (tracking.JobRun, "artifact", "MLflow"),
    ]:
        timers.wrap(owner, name, label)
    config = load_config_file(configfile)
    tracking.start_invocation(config, "bench_train_cost")  # a store in this folder
    begin = time.process_time()
    cli.main(argv)
    wall = time.process_time() - begin
    parts = {"start-up": imports, **timers.total}
    parts["other"] = wall - sum(timers.total.values())
    out.write_text(json.dumps({"parts": parts, "calls": timers.calls, "wall": wall + imports}))


def method_config(config: dict, method: str) -> str:
    """The train rule's --config for `method` (workflow/rules/common.smk, method_config)."""
    from topgrasp import methods
    from topgrasp.train import DATA_SETTINGS, JOB_SETTINGS

    training = config["training"]
    keys = [*JOB_SETTINGS, *methods.get(method).config]
    return json.dumps({"seed": config["seed"], **{k: config[k] for k in DATA_SETTINGS},
                       "training": {k: training[k] for k in keys}}, sort_keys=True)


def job_argv(config: dict, method: str, group: str, data: Path, out: Path) -> list:
    """The train rule's command line (after `topgrasp`) for one job, its outputs in `out`."""
    return ["train", "--config", method_config(config, method), "--rule", "train",
            "--method", method, "--group", group, "--standoff", "0", "--seed", "0",
            *[f"--{split}-{kind}={data.resolve() / f'{group}_{split}.{ext}'}"
              for split in ("train", "test")
              for kind, ext in (("templates", "npy"), ("index", "parquet"))],
            "--model", f"{out}/model", "--metrics", f"{out}/metrics.json",
            "--history", f"{out}/history.npz", "--scores", f"{out}/scores.parquet",
            "--threads", "1"]


def before_and_after(config: dict, args) -> None:
    """Each method's whole job under `args.before` and this checkout, taking turns: CPU s,
    best of `args.repeat`, and whether both kept the same scores (a forest's model file holds
    a skops archive, stamped with the time it was written: its bytes differ run to run)."""
    from bench_startup import children_cpu, environment, extract

    print(f"whole job, CPU s, best of {args.repeat}; before = {args.before}; load average "
          f"{os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(prefix="bench-train-") as tmp:
        tmp = Path(tmp)
        versions = {"before": extract(args.before, tmp / "code"), "after": None}
        for method in args.methods:
            best = dict.fromkeys(versions, float("inf"))
            for _ in range(args.repeat):
                for name, src in versions.items():
                    out = tmp / name / method
                    out.mkdir(parents=True, exist_ok=True)
                    start = children_cpu()
                    subprocess.run([sys.executable, "-m", "topgrasp.cli",
                                    *job_argv(config, method, args.group, args.data, out)],
                                   env=environment(src, tmp / f"spool-{name}"), cwd=tmp,
                                   check=True, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL)
                    best[name] = min(best[name], children_cpu() - start)
            same = filecmp.cmp(tmp / "before" / method / "scores.parquet",
                               tmp / "after" / method / "scores.parquet", shallow=False)
            print(f"{method:12s} before {best['before']:7.2f}  after {best['after']:7.2f}  "
                  f"ratio {best['before'] / best['after']:.2f}x  same scores: {same}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--group", default="medium")
    parser.add_argument("--data", type=Path, default=ROOT / "results" / "dataset")
    parser.add_argument("--methods", nargs="+", default=["cnn", "ranking"])
    parser.add_argument("--before", help="a git revision: compare its whole jobs with this "
                        "checkout's instead of timing the parts")
    parser.add_argument("--repeat", type=int, default=3, help="with --before: best of these")
    parser.add_argument("--configfile", type=Path, default=ROOT / "config" / "config.yaml",
                        help="the config whose training settings the jobs get (layered over "
                             "the default as Snakemake does)")
    parser.add_argument("--job", nargs=3, metavar=("ARGV", "OUT", "CONFIGFILE"),
                        help=argparse.SUPPRESS)  # one timed job: this script's own subprocess
    args = parser.parse_args()
    if args.job:
        job(json.loads(args.job[0]), Path(args.job[1]), args.job[2])
        return
    if not (args.data / "stats.csv").exists():
        print(f"no training arrays in {args.data}: run `snakemake -j2 all` first")
        return
    if not (args.data / f"{args.group}_train.npy").exists():
        print(f"no {args.group}_train.npy in {args.data}: the benchmark times a one-split run's "
              f"jobs (split.folds 1, as config/config.yaml)")
        return
    from topgrasp.config import load_config_file

    config = load_config_file(args.configfile)
    # The project's own folders by their relative path: no machine's paths get into docs.
    data = args.data.relative_to(ROOT) if args.data.is_relative_to(ROOT) else args.data
    print(f"one training job per method: group {args.group}, stand-off 0, seed 0, "
          f"{config['training']['cv_folds']} cross-validation models + the final one, "
          f"1 thread; data {data}")
    if args.before:
        before_and_after(config, args)
        return
    print(f"{'part':12s} " + " ".join(f"{m:>16s}" for m in args.methods))
    results = {}
    for method in args.methods:
        with tempfile.TemporaryDirectory(prefix="bench-train-") as tmp:
            argv = job_argv(config, method, args.group, args.data, Path(tmp))
            out = Path(tmp) / "timings.json"
            # Each job in a fresh process of this script (--job), as Snakemake runs one.
            subprocess.run([sys.executable, __file__, "--job", json.dumps(argv), str(out),
                            str(args.configfile)], cwd=tmp, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            results[method] = json.loads(out.read_text())
    for part in PARTS:
        cells = []
        for method in args.methods:
            seconds, wall = results[method]["parts"].get(part, 0.0), results[method]["wall"]
            cells.append(f"{seconds:7.2f} s {seconds / wall:5.1%}")
        print(f"{part:12s} " + " ".join(f"{c:>16s}" for c in cells))
    for method in args.methods:
        r = results[method]
        learning = sum(r["parts"].get(k, 0.0) for k in ("forward", "backward", "optimizer"))
        share = learning / r["wall"]
        print(f"{method}: {r['wall']:.1f} CPU s, learning (forward + backward + optimizer) "
              f"{learning:.1f} s = {share:.0%} (target >= {LEARNING_TARGET:.0%})"
              f"{'' if share >= LEARNING_TARGET else '  NOT MET'}; "
              f"{r['calls'].get('optimizer', 0)} optimizer steps, "
              f"{r['calls'].get('scoring', 0)} scoring calls")


if __name__ == "__main__":
    main()
