"""The project's own linters, run as tests: ruff for the Python, `snakemake --lint` for the
workflow's practices and snakefmt for the rule files' formatting (ruff does not read them)."""

import subprocess
import sys

import pytest
from helpers import ROOT, SNAKEMAKE

BIN = [sys.executable, "-m"]


@pytest.mark.parametrize(
    "command",
    [[*BIN, "ruff", "check", "."], [*BIN, "snakefmt", "--check", "."], [*SNAKEMAKE, "--lint"]],
    ids=["ruff", "snakefmt", "snakemake-lint"],
)
def test_linter_is_clean(tmp_path, command):
    if command[-1] == "--lint":  # in a scratch directory: nothing is written to the checkout
        command = [*command, "--directory", str(tmp_path)]
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
