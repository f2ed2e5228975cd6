"""A run interrupted twice in the middle of simulation, first by SIGTERM, then, started again,
by SIGKILL of the whole process group, and started once more, ends with the same bytes as an
uninterrupted run. (One run for both signals: each interruption costs a data run.)

The interrupted run goes up to the training input (results/dataset), which every later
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


def interrupt_in_simulation(workdir, run, sig):
    """Start `run`, send `sig` to its process group in the middle of a simulate job that
    started after this call (one log more than before), and wait for it to end."""
    logs = workdir / "logs" / "simulate"
    before = len(list(logs.glob("*.log")))
    job = subprocess.Popen(run, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True)
    deadline = time.monotonic() + 300
    while len(list(logs.glob("*.log"))) <= before:
        assert job.poll() is None, "the run ended before a new simulate job started"
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.3)  # in the middle of a simulate job
    os.killpg(job.pid, sig)
    job.wait(timeout=300)  # a loaded machine (CI runs two workers) ends the jobs slowly
    assert job.returncode != 0, f"the run finished before it could be interrupted ({sig!r})"


def again_after_sigkill(workdir) -> list:
    """After SIGKILL Snakemake could not clean up: it refuses to go on, naming the way out
    (--unlock for its lock, or --rerun-incomplete for the jobs it was running, whichever it
    finds first); then both are given. Nothing half-written may pass as an output."""
    again = command(workdir)
    refused = subprocess.run(again, capture_output=True, text=True, timeout=300)
    said = refused.stderr + refused.stdout
    assert refused.returncode != 0 and ("--unlock" in said or "--rerun-incomplete" in said)
    subprocess.run([*again, "--unlock"], check=True, capture_output=True, timeout=300)
    return [*again, "--rerun-incomplete"]


@pytest.mark.slow
def test_a_run_interrupted_by_sigterm_then_sigkill_ends_byte_identical(tmp_path, smoke_runs):
    reference = smoke_runs[0]
    interrupt_in_simulation(tmp_path, command(tmp_path), signal.SIGTERM)
    interrupt_in_simulation(tmp_path, command(tmp_path), signal.SIGKILL)
    finished = subprocess.run(again_after_sigkill(tmp_path), capture_output=True, text=True,
                              timeout=2400)
    assert finished.returncode == 0, finished.stderr[-3000:]
    files = sorted(p.relative_to(reference) for pattern in FINAL_FILES
                   for p in reference.glob(pattern))
    assert len(files) > 20
    for relative in files:
        assert (tmp_path / relative).read_bytes() == (reference / relative).read_bytes(), relative
    leftovers = [p for p in (tmp_path / "results").rglob(".*")
                 if p.is_file() and p.name != ".snakemake_timestamp"]  # Snakemake's own
    assert not leftovers, leftovers
