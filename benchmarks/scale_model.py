"""Scale model: per-object cost of each stage from a finished run, projected to another config.

Reads Snakemake's benchmark files (results/benchmarks/{rule}/*.tsv, one per job: wall seconds
of a single-threaded job, i.e. core-seconds) and the output sizes of a finished run of
`--measured` (default config/config.yaml), and scales each stage by how its work grows with
the settings of `--target` (default config/paper.yaml):

| stage | work per object grows with |
|---|---|
| preprocess | nothing (one mesh) |
| render | views |
| grasps | grasp hypotheses (contact points x rolls x 2 stand-offs) |
| simulate | hypotheses x trials |
| templates | views x hypotheses |
| train (per job) | 1 (fixed optimizer steps) to its group's templates (scoring, forest) |

Training is counted per job (methods x groups x stand-offs x seeds), not per object; its
projection is a range, as one run cannot tell the fixed from the data-bound part of a job. Disk is
scaled the same way from the sizes of each output folder. Prints a Markdown table.

    python benchmarks/scale_model.py [--results results] [--measured config/config.yaml]
        [--target config/paper.yaml]
"""

import argparse
from pathlib import Path

import pandas as pd

from topgrasp.config import load_config_file
from topgrasp.sources import list_objects

ROOT = Path(__file__).resolve().parents[1]


def work(config: dict) -> dict:
    """Units of work per object (per job for train) of each stage under `config`."""
    views = config["views"]["count"]
    hypotheses = config["grasps"]["contact_points"] * config["grasps"]["rolls"] * 2
    return {"preprocess": 1.0, "render": views, "grasps": hypotheses,
            "simulate": hypotheses * config["simulation"]["trials"],
            "templates": views * hypotheses, "train": 1.0}


# Output folder -> the stage whose work its size follows.
DISK = {"meshes": "preprocess", "views": "render", "grasps": "grasps", "labels": "simulate",
        "templates": "templates", "dataset": "templates"}


def training_jobs(config: dict) -> int:
    return 3 * 4 * 2 * len(config["training"]["seeds"])


def folder_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob("*") if f.is_file())


def project(results: Path, measured: dict, target: dict) -> pd.DataFrame:
    n_measured, n_target = len(list_objects(measured)), len(list_objects(target))
    jobs = {"measured": training_jobs(measured), "target": training_jobs(target)}
    w_measured, w_target = work(measured), work(target)
    rows = []
    for stage in w_measured:
        files = sorted((results / "benchmarks" / stage).glob("*.tsv"))
        if not files:
            continue
        seconds = pd.concat([pd.read_csv(f, sep="\t") for f in files])["s"]
        count = jobs if stage == "train" else {"measured": n_measured, "target": n_target}
        factor = w_target[stage] / w_measured[stage]
        # A training job's templates grow with the objects per group and with each object's.
        upper = (n_target / n_measured * w_target["templates"] / w_measured["templates"]
                 if stage == "train" else factor)
        rows.append({"stage": stage, "jobs measured": len(files),
                     "s per job measured": seconds.mean(), "work factor": factor,
                     "core-h measured": seconds.sum() / 3600,
                     "jobs target": count["target"],
                     "core-h target": seconds.mean() * factor * count["target"] / 3600,
                     "core-h target, upper": seconds.mean() * upper * count["target"] / 3600})
    table = pd.DataFrame(rows)
    disk = []
    for folder, stage in DISK.items():
        size = folder_bytes(results / folder)
        disk.append({"folder": f"results/{folder}", "GB measured": size / 1e9,
                     "GB target": size / n_measured * w_target[stage] / w_measured[stage]
                     * n_target / 1e9})
    return table, pd.DataFrame(disk), n_measured, n_target


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default=str(ROOT / "results"))
    parser.add_argument("--measured", default=str(ROOT / "config" / "config.yaml"))
    parser.add_argument("--target", default=str(ROOT / "config" / "paper.yaml"))
    args = parser.parse_args()
    measured = load_config_file(args.measured)
    target = load_config_file(args.target)
    table, disk, n_measured, n_target = project(Path(args.results), measured, target)
    print(f"Measured: {args.measured} ({n_measured} objects) in {args.results}; "
          f"projected: {args.target} ({n_target} objects).\n")
    print(table.to_markdown(index=False, floatfmt=".3g"))
    low, high = table["core-h target"].sum(), table["core-h target, upper"].sum()
    print(f"\nProjected total: {low:.0f} to {high:.0f} core-hours (measured run: "
          f"{table['core-h measured'].sum():.2f}). The data stages spread over any number "
          f"of cores; the {int(table.iloc[-1]['jobs target'])} training jobs bound the wall "
          "time from below.\n")
    print(disk.to_markdown(index=False, floatfmt=".3g"))
    print(f"\nProjected disk: {disk['GB target'].sum():.0f} GB (measured run: "
          f"{disk['GB measured'].sum():.2f} GB).")


if __name__ == "__main__":
    main()
