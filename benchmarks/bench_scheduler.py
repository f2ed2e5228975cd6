"""Benchmark of Snakemake's own CPU while jobs run: its scheduler settings side by side.

Snakemake re-enters its scheduling loop every `--max-jobs-per-timespan` window (default
100/1s: once a second) even when no job has finished, and each pass stats the inputs of every
waiting job and re-selects among them. On the study (hundreds of waiting jobs, the execute
and report jobs naming every object's files) that kept a third of a core busy. This runs a
synthetic workflow of the study's shape (`--jobs` waiting jobs of `--inputs` input files each,
each job a `sleep`, so the jobs themselves cost nothing) at -j2 under each setting, and prints
the CPU time of Snakemake's process (its own and its shells', from wait4) per setting and
their ratio.

    python benchmarks/bench_scheduler.py [--jobs 120] [--inputs 80] [--sleep 2]
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GROUPS = 4  # a job reads its group's inputs, as an execute job reads its group's objects
SNAKEFILE = """
rule all:
    input: expand("out/{{job}}.txt", job=range({jobs}))

rule work:
    input:
        lambda w: expand("in/{{g}}_{{i}}.txt", g=int(w.job) % {groups}, i=range({inputs}))
    output: "out/{{job}}.txt"
    shell: "sleep {sleep}; touch {{output}}"
"""

SETTINGS = {
    "Snakemake's default (100/1s)": [],
    "the default profile's (1000/10s)": ["--max-jobs-per-timespan", "1000/10s"],
}


def snakemake_cpu(workdir: Path, extra: list[str]) -> tuple[float, float]:
    """(wall s, CPU s) of `snakemake -j2` in `workdir` with `extra` flags."""
    command = [sys.executable, "-m", "snakemake", "-j2", "--quiet", "all", *extra]
    start = time.perf_counter()
    process = subprocess.Popen(command, cwd=workdir, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise RuntimeError(f"snakemake {' '.join(extra)} failed in {workdir}")
    return time.perf_counter() - start, usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=120)
    parser.add_argument("--inputs", type=int, default=80)
    parser.add_argument("--sleep", type=float, default=2.0)
    args = parser.parse_args()
    rows = []
    for name, extra in SETTINGS.items():
        with tempfile.TemporaryDirectory() as folder:
            workdir = Path(folder)
            (workdir / "Snakefile").write_text(SNAKEFILE.format(
                jobs=args.jobs, groups=GROUPS, inputs=args.inputs, sleep=args.sleep))
            (workdir / "in").mkdir()
            for group in range(GROUPS):
                for i in range(args.inputs):
                    (workdir / "in" / f"{group}_{i}.txt").touch()
            wall, cpu = snakemake_cpu(workdir, extra)
        rows.append((name, wall, cpu))
        print(f"{name}: {wall:.0f} s wall, {cpu:.1f} s CPU ({cpu / wall:.0%} of a core)")
    (_, wall_a, cpu_a), (_, wall_b, cpu_b) = rows
    print(f"{args.jobs} jobs x {args.inputs} inputs, sleep {args.sleep} s, -j2: CPU ratio "
          f"default / profile {cpu_a / cpu_b:.1f}x, wall ratio {wall_a / wall_b:.2f}")


if __name__ == "__main__":
    main()
