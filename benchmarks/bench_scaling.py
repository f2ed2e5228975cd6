"""Parallel scaling of data generation: `snakemake -j2` against `-j1`, from scratch.

Runs the data stages of a config (everything up to results/dataset/stats.csv: meshes, views,
grasps, simulation, templates, sets) twice in fresh temporary folders, at -j1 and at -j2, and
prints both wall times and their ratio (target >= 1.8 on 2 cores). MLflow tracking runs as in
a normal invocation.

    python benchmarks/bench_scaling.py [--configfile config/config.yaml] [--jobs 1 2]
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = "results/dataset/stats.csv"


def data_generation_seconds(configfile: Path, jobs: int) -> float:
    with tempfile.TemporaryDirectory(prefix=f"scaling-j{jobs}-") as workdir:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"),
                        "--directory", workdir, f"-j{jobs}", TARGET, "--quiet", "all",
                        "--configfile", str(configfile)],
                       check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configfile", type=Path, default=ROOT / "config" / "config.yaml")
    parser.add_argument("--jobs", type=int, nargs=2, default=[1, 2])
    args = parser.parse_args()
    few, many = args.jobs
    t_few = data_generation_seconds(args.configfile, few)
    t_many = data_generation_seconds(args.configfile, many)
    print(f"data generation of {args.configfile.name} up to {TARGET}:")
    print(f"  -j{few}   {t_few:8.1f} s")
    print(f"  -j{many}   {t_many:8.1f} s")
    print(f"  speed-up -j{many} / -j{few}: {t_few / t_many:.2f}x   (target >= 1.8)")


if __name__ == "__main__":
    main()
