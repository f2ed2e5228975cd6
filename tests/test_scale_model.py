"""The scale model's arithmetic on a results folder written here (benchmarks/scale_model.py)."""

import importlib.util
from pathlib import Path

import pytest

from topgrasp.config import load_config_file
from topgrasp.sources import list_objects

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("scale_model", ROOT / "benchmarks" / "scale_model.py")
scale_model = importlib.util.module_from_spec(spec)
spec.loader.exec_module(scale_model)


def write_benchmark(path: Path, seconds: float, cpu: float) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("s\th:m:s\tmax_rss\tcpu_time\n" f"{seconds}\t0:00:01\t1.0\t{cpu}\n")


def test_jobs_cost_their_wall_seconds_and_training_is_projected_per_method(tmp_path):
    config = load_config_file(ROOT / "config" / "smoke.yaml")
    config["training"]["methods"] = ["cnn", "lambdarank"]
    objects = list_objects(config)["object"]
    for name in objects:
        # Snakemake's cpu_time misses the end of long jobs: the model must read `s`.
        write_benchmark(tmp_path / "benchmarks" / "simulate" / f"{name}.tsv", 12.0, 3.0)
    write_benchmark(tmp_path / "benchmarks" / "train" / "cnn_small_standoff0_seed0.tsv", 100, 1)
    write_benchmark(tmp_path / "benchmarks" / "train" / "lambdarank_small_standoff0_seed0.tsv",
                    10, 1)
    table, _, _, _ = scale_model.project(tmp_path, config, config, {"simulate": 2.0},
                                         {"simulate": 2.0})
    rows = table.set_index("stage")
    assert rows.loc["simulate", "core-h measured"] == pytest.approx(12.0 * len(objects) / 3600)
    assert rows.loc["simulate", "core-h target"] == pytest.approx(12.0 * len(objects) / 3600)
    jobs = scale_model.training_jobs(config)
    per_method = 4 * len(config["training"]["standoffs"]) * len(config["training"]["seeds"])
    assert sorted(set(jobs)) == ["cnn", "lambdarank"] and len(jobs) == 2 * per_method
    assert rows.loc["train", "core-h target"] == pytest.approx((100 + 10) * per_method / 3600)
