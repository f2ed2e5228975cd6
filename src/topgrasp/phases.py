"""Where a job's time goes: wall seconds per named phase, printed as one line of its log.

The execute and closed-loop jobs print it (`seconds by phase: views=0.17, trials=5.63`), and
benchmarks/scale_model.py reads it back (`parse`) to project their cost from their work."""

import re
import time
from collections import Counter
from contextlib import contextmanager

PREFIX = "seconds by phase: "


class Phases(Counter):
    """Seconds per phase, added up over every block timed under that phase."""

    @contextmanager
    def timed(self, phase: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            self[phase] += time.perf_counter() - start

    def line(self) -> str:
        return PREFIX + ", ".join(f"{phase}={seconds:.2f}" for phase, seconds in self.items())


def parse(text: str) -> dict[str, float]:
    """The phases of the last such line of a log's `text` ({} if it has none)."""
    lines = [line for line in text.splitlines() if line.startswith(PREFIX)]
    if not lines:
        return {}
    return {phase.strip(): float(seconds) for phase, seconds in
            re.findall(r"([^=,]+)=([0-9.]+)", lines[-1].removeprefix(PREFIX))}
