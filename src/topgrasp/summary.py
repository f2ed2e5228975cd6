"""results/summary.md: a run's tables on one page, headed by what made them.

The report stage writes it from the very Markdown it writes beside each CSV table, so the
page cannot drift from the files (tests/test_workflow.py checks its numbers against the
CSVs). The header says which config (its files and the hash of the validated config, the
same hash as the MLflow parent run's tag), which code (the git commit), when, how long the
invocation that wrote it took, what its jobs cost (Snakemake's benchmark files) and on what
machine. docs/results/*.md are copies of such pages from real runs."""

import os
import platform
import subprocess
import time
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd

from topgrasp import io

# Set by the Snakefile's onstart for its jobs: when the invocation started, with which files.
STARTED_ENV = "TOPGRASP_STARTED"
CONFIGFILES_ENV = "TOPGRASP_CONFIGFILES"


def mark_start(configfiles: list, overrides: list, basedir: str) -> None:
    """For the Snakefile's onstart: the invocation's start and config files for its jobs, in
    the order they are layered (the Snakefile's own, then --configfile's), those inside the
    workflow's folder relative to it."""
    ordered = [f for f in configfiles if f not in overrides] + list(overrides)
    shown = [os.path.relpath(f, basedir) if Path(f).resolve().is_relative_to(
        Path(basedir).resolve()) else str(f) for f in ordered]
    os.environ[STARTED_ENV] = str(time.time())
    os.environ[CONFIGFILES_ENV] = " + ".join(shown)


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def job_cost(benchmarks: Path) -> str:
    """The jobs whose Snakemake benchmark files are in `benchmarks`: how many, and their
    wall and CPU time summed (the last line of each file: its newest measurement)."""
    rows = [pd.read_csv(tsv, sep="\t").iloc[-1] for tsv in sorted(benchmarks.glob("*/*.tsv"))]
    if not rows:
        return "n/a"
    wall, cpu = sum(r["s"] for r in rows), sum(r["cpu_time"] for r in rows)
    return f"{len(rows)} jobs, {wall / 60:.1f} job-minutes, {cpu / 60:.1f} CPU minutes"


def code_version(commit: str) -> str:
    """The commit, and whether the checkout it runs from has uncommitted changes."""
    try:
        changed = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                 capture_output=True, text=True, timeout=10,
                                 cwd=Path(__file__).parent).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        changed = ""
    return f"{commit} (with uncommitted changes)" if changed else commit


def header(config_hash: str, commit: str, benchmarks: Path) -> dict:
    """The header's rows: name -> text."""
    now = time.time()
    started = os.environ.get(STARTED_ENV)
    wall = (f"{(now - float(started)) / 60:.1f} min (the invocation that wrote this page)"
            if started else "n/a (run by hand)")
    return {
        "config": f"{os.environ.get(CONFIGFILES_ENV, 'n/a')} (hash {config_hash})",
        "commit": code_version(commit),
        "date": datetime.fromtimestamp(now, UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "wall time": wall,
        "jobs": job_cost(benchmarks),
        "machine": f"{os.cpu_count()} cores, {cpu_model()}, {platform.system()}",
    }


def write(path, rows: dict, sections: dict) -> None:
    """The page: `rows` as the header table, then each section (heading -> Markdown files,
    their text as it is)."""
    lines = ["# topgrasp results", "", "| | |", "|---|---|",
             *(f"| {name} | {text} |" for name, text in rows.items())]
    parts = ["\n".join(lines)]
    for heading, files in sections.items():
        parts += [f"## {heading}", *(Path(f).read_text().strip() for f in files)]
    io.write_text(path, "\n\n".join(parts) + "\n")
