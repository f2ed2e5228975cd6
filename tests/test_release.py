"""The release (topgrasp.release, topgrasp.release_data): built from a tiny hand-made pipeline
folder, it holds the sets' rows and templates, loads both ways and `verify` names every
missing, extra or altered file; built by `snakemake release` on the smoke run, training from
it alone gives the train job's scores."""

import json
import re
import shlex
import shutil

import numpy as np
import pandas as pd
import pytest
from helpers import ROOT, hand_made_results, object_files, part_files, snakemake

from topgrasp import cli, methods, release_card, release_data
from topgrasp.config import load_config, load_config_file
from topgrasp.release import DATA_BLOCKS
from topgrasp.tracking import config_hash
from topgrasp.train import Split, train_and_score

OBJECTS = {"ball": "train", "cube": "test"}  # both in the small group


@pytest.fixture
def pipeline(tmp_path, config):
    """A tiny results/ made by hand up to the sets (helpers.hand_made_results)."""
    return hand_made_results(tmp_path / "results", OBJECTS, config)


def files(results, pattern):
    return object_files(results, pattern, OBJECTS)


def parts(results, suffix):
    return part_files(results, suffix, folds=1)


def build(results, config, out):
    stage = json.dumps({"release": config["release"], **{k: config[k] for k in DATA_BLOCKS}})
    cli.main(["release", "--config", stage, "build", "--objects", *OBJECTS,
              "--catalog", str(results / "catalog.csv"),
              "--split", str(results / "dataset" / "split.csv"),
              "--stats", str(results / "dataset" / "stats.csv"),
              "--arrays", *parts(results, "npy"), "--indexes", *parts(results, "parquet"),
              "--meshes", *files(results, "meshes/{object}"),
              "--grasps", *files(results, "grasps/{object}.parquet"),
              "--robustness", *files(results, "robustness/{object}.parquet"),
              "--checksums", str(out / "checksums.sha256"), "--config-hash", "0123456789ab"])
    return out


def assert_same_as_pipeline(release, results, standoffs=(0, 1)):
    """Every shard of `release` holds its sets part's rows, labels and templates, read with
    plain pandas and NumPy and with release_data.load."""
    shards = release_data.read_manifest(release)["shards"]
    for shard in shards:
        stem = f"{shard['group']}_{shard['split']}"
        index = pd.read_parquet(results / "dataset" / f"{stem}.parquet")
        rows = pd.read_parquet(release / shard["hypotheses"])
        assert rows["set"].tolist() == index["set"].tolist()
        for k in standoffs:
            assert rows[f"grasp_id_{k}"].tolist() == index[f"grasp_id_{k}"].tolist()
            assert rows[f"y_{k}"].tolist() == index[f"y{k}"].tolist()
            np.testing.assert_array_equal(rows[f"p_{k}"], index[f"p{k}"])
        np.testing.assert_array_equal(np.load(release / shard["templates"]),
                                      np.load(results / "dataset" / f"{stem}.npy"))
        table, templates = release_data.load(release, shard["split"], shard["group"])
        pd.testing.assert_frame_equal(table, rows)
        np.testing.assert_array_equal(templates, np.load(release / shard["templates"]))
    table, templates = release_data.load(release)
    assert len(table) == len(templates) == sum(s["rows"] for s in shards)


def test_a_release_holds_the_sets_rows_templates_and_outcomes(pipeline, config, tmp_path):
    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    assert release_data.verify(release) == []
    assert_same_as_pipeline(release, pipeline)
    table, _ = release_data.load(release)
    assert set(table["split"]) == {"train", "test"} and set(table["group"]) == {"small"}
    robustness = pd.read_parquet(pipeline / "robustness" / "ball.parquet").set_index("grasp_id")
    ball = table[table["object"] == "ball"]
    for k in (0, 1):
        expected = robustness.loc[ball[f"grasp_id_{k}"], "success"].to_numpy()
        np.testing.assert_array_equal(ball[f"success_{k}"], expected)
    assert sorted(p.name for p in (release / "objects" / "cube").iterdir()) == [
        "collision.obj", "mesh.obj", "object.urdf"]
    card = (release / "README.md").read_text()
    for heading in ("Files", "Loading", "How it was generated", "Labels and their noise",
                    "Sizes and data ratios", "Intended use", "Licences"):
        assert f"## {heading}" in card
    assert "0123456789ab" in card and "docs/benchmarks.md" in card


def test_the_cards_code_runs_as_shown(pipeline, config, tmp_path, monkeypatch):
    """Its pandas / NumPy and loader examples, from the release's parent folder (not the
    Hugging Face one: `datasets` is optional and not installed here)."""
    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    blocks = (release / "README.md").read_text().split("```python\n")[1:]
    examples = [block.split("```")[0] for block in blocks]
    assert len(examples) == 3 and "load_dataset" in examples[2]
    monkeypatch.chdir(tmp_path)
    for example in examples[:2]:
        exec(example, {})


def test_verify_names_every_missing_extra_and_altered_file(pipeline, config, tmp_path):
    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    templates = release / "templates" / "small-train.npy"
    data = bytearray(templates.read_bytes())
    data[-1] ^= 1  # one byte of the last template
    templates.write_bytes(bytes(data))
    shard = release / "hypotheses" / "small-test.parquet"
    rows = pd.read_parquet(shard)
    rows.loc[0, "y_0"] = -rows.loc[0, "y_0"]  # one row's label
    rows.to_parquet(shard, index=False)
    (release / "objects" / "ball" / "mesh.obj").unlink()
    (release / "notes.txt").write_text("not part of the release\n")
    problems = release_data.verify(release)
    assert "altered: templates/small-train.npy (its checksum differs)" in problems
    assert "altered: hypotheses/small-test.parquet (its checksum differs)" in problems
    assert "missing: objects/ball/mesh.obj" in problems
    assert "extra: notes.txt (not in checksums.sha256)" in problems
    with pytest.raises(SystemExit) as exit_:
        cli.main(["release", "verify", str(release)])
    assert exit_.value.code != 0


def test_verify_names_a_shard_whose_rows_disagree_with_the_manifest(pipeline, config, tmp_path):
    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    shard = release / "hypotheses" / "small-train.parquet"
    pd.read_parquet(shard).iloc[1:].to_parquet(shard, index=False)  # one row dropped
    problems = release_data.verify(release)
    assert "altered: hypotheses/small-train.parquet (its checksum differs)" in problems
    assert any(p.startswith("rows: hypotheses/small-train.parquet has 3 rows") for p in problems)


def test_the_torch_dataset_gives_templates_and_labels_of_one_standoff(pipeline, config,
                                                                       tmp_path):
    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    dataset = release_data.TemplateDataset(release, split="test", standoff=1)
    rows = release_data.standoff_rows(pd.read_parquet(release / "hypotheses/small-test.parquet"),
                                      standoff=1)
    assert len(dataset) == len(rows) == 4
    template, label = dataset[2]
    assert tuple(template.shape) == (3, 8, 8) and str(template.dtype) == "torch.float32"
    assert int(label) == rows["y"].iloc[2]
    assert "y_0" not in dataset.rows and "success" in dataset.rows


def test_the_release_block_leaves_the_config_hash_as_it_was():
    assert config_hash(load_config()) == config_hash(load_config({"release": {"version": "9"}}))
    without = {k: v for k, v in load_config().items() if k != "release"}
    assert config_hash(load_config()) == config_hash(without)


def test_a_positive_label_needs_every_trial_at_five_and_09():
    assert release_card.positive_chance(0.8, 5, 0.9) == pytest.approx(0.8**5)
    assert release_card.positive_chance(0.5, 2, 0.4) == pytest.approx(0.75)


def test_the_release_rule_names_its_stage_files_and_is_not_in_all(tmp_path):
    out = snakemake(tmp_path, "-n", "--printshellcmds", "release").stdout
    (line,) = [line for line in out.splitlines()
               if line.startswith("Shell command: topgrasp release")]
    argv = shlex.split(line.removeprefix("Shell command: topgrasp "))
    module, args = cli.parse(argv[:argv.index(">")])
    assert module.__name__ == "topgrasp.release" and args.step == "build"
    assert args.checksums == "results/release/topgrasp-smoke-1.0.0/checksums.sha256"
    stats = snakemake(tmp_path, "-n", "all").stdout.split("Job stats:")[1].split("Reasons:")[0]
    assert "release" not in stats.split() and "train" in stats.split()


@pytest.mark.slow
def test_training_from_the_smoke_release_gives_the_train_jobs_scores(smoke_runs, tmp_path):
    """`snakemake release` on a copy of the smoke run's data (only the release job runs),
    then the forest of one group trained from the release alone."""
    run = tmp_path / "run"
    for folder in ("meshes", "views", "grasps", "robustness", "templates", "dataset"):
        shutil.copytree(smoke_runs[0] / "results" / folder, run / "results" / folder)
    # The MLflow store too: a new one would cost its schema migrations.
    for file in ("catalog.csv", "mlflow.db"):
        shutil.copy2(smoke_runs[0] / "results" / file, run / "results" / file)
    done = snakemake(run, "-j2", "release", "--rerun-triggers", "mtime")
    assert re.search(r"^total\s+1$", done.stdout + done.stderr, re.MULTILINE)  # release alone
    release = run / "results" / "release" / "topgrasp-smoke-1.0.0"
    assert release_data.verify(release) == []
    assert_same_as_pipeline(release, run / "results")
    config = load_config_file(ROOT / "config" / "smoke.yaml")
    group, seed, standoff = "small", 0, 0
    splits = {}
    for split in ("train", "test"):
        table, templates = release_data.load(release, split, group)
        splits[split] = Split.from_rows(templates, release_data.standoff_rows(table, standoff))
    training = config["training"]
    result = train_and_score(methods.get("forest"), group, standoff, seed, splits["train"],
                             splits["test"], training, training["device"])
    kept = pd.read_parquet(smoke_runs[0] / "results" / "scores" / "forest" /
                           f"{group}_standoff{standoff}_fold0_seed{seed}.parquet")
    pd.testing.assert_frame_equal(result.scores.reset_index(drop=True), kept)
