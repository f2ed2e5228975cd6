"""An interrupted run (SIGTERM, and separately SIGKILL of the whole process group) in the
middle of simulation, started again, ends with the same bytes as an uninterrupted run.

The interrupted runs go up to the training input (results/dataset), which every later
stage reads; that training and Table 5 are reproducible is tested on the full smoke runs."""

import os
import signal
import subprocess
import time

import pytest
from helpers import DATA_FILES, ROOT, SNAKEMAKE

TARGET = "results/dataset/stats.csv"
FINAL_FILES = [*DATA_FILES, "results/templates/*.parquet", "results/templates/*.npz",
               "results/dataset/*.parquet", "results/dataset/*.npy", TARGET]


def command(workdir):
    return [*SNAKEMAKE, "--directory", str(workdir), "-j2", TARGET,
            "--configfile", str(ROOT / "config" / "smoke.yaml")]


def interrupted_then_finished(workdir, sig):
    job = subprocess.Popen(command(workdir), stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 300
    while not list((workdir / "logs" / "simulate").glob("*.log")):
        assert job.poll() is None, "the run ended before simulation started"
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.3)  # in the middle of a simulate job
    os.killpg(job.pid, sig)
    job.wait(timeout=120)
    assert job.returncode != 0, "the run finished before it could be interrupted"
    # Nothing half-written may pass as an output. After SIGKILL Snakemake could not clean up:
    # it refuses to go on, naming the way out (--unlock for its lock, or --rerun-incomplete
    # for the jobs it was running, whichever it finds first); then both are given.
    again = command(workdir)
    if sig == signal.SIGKILL:
        refused = subprocess.run(again, capture_output=True, text=True, timeout=300)
        said = refused.stderr + refused.stdout
        assert refused.returncode != 0 and ("--unlock" in said or "--rerun-incomplete" in said)
        subprocess.run([*again, "--unlock"], check=True, capture_output=True, timeout=300)
        again = [*again, "--rerun-incomplete"]
    finished = subprocess.run(again, capture_output=True, text=True, timeout=2400)
    assert finished.returncode == 0, finished.stderr[-3000:]
    return workdir


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_interrupted_run_ends_byte_identical(tmp_path, smoke_runs, sig):
    reference = smoke_runs[0]
    workdir = interrupted_then_finished(tmp_path, sig)
    files = sorted(p.relative_to(reference) for pattern in FINAL_FILES
                   for p in reference.glob(pattern))
    assert len(files) > 20
    for relative in files:
        assert (workdir / relative).read_bytes() == (reference / relative).read_bytes(), relative
    leftovers = [p for p in (workdir / "results").rglob(".*")
                 if p.is_file() and p.name != ".snakemake_timestamp"]  # Snakemake's own
    assert not leftovers, leftovers
