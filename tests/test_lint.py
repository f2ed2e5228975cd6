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


def _pins(path) -> dict:
    """name -> version of every `name==version` line (names as pip normalises them)."""
    pins = {}
    for line in path.read_text().splitlines():
        if "==" in line and not line.startswith("#"):
            name, version = line.split("==")
            pins[name.strip().lower().replace("_", "-")] = version.strip()
    return pins


def test_lock_holds_every_pinned_requirement_at_its_version():
    """setup.sh installs environment.lock as it is: it must be environment.txt's resolution
    (`workflow/scripts/setup.sh --lock` regenerates it)."""
    wanted, locked = _pins(ROOT / "environment.txt"), _pins(ROOT / "environment.lock")
    assert {name: locked.get(name) for name in wanted} == wanted
