"""The release (topgrasp.release, topgrasp.release_data): built from a tiny hand-made pipeline
folder, it holds the sets' rows and templates, loads both ways and `verify` names every
missing, extra or altered file; built by `snakemake release` on the smoke run, training from
it alone gives the train job's scores."""

import json
import re
import shlex
import shutil

import numpy as np
import open3d as o3d
import pandas as pd
import pytest
from helpers import ROOT, hand_made_results, object_files, part_files, snakemake

from topgrasp import cli, methods, model_archive, release_card, release_data, release_meta, tracking
from topgrasp.config import load_config, load_config_file
from topgrasp.release import DATA_BLOCKS
from topgrasp.tracking import config_hash
from topgrasp.train import Split, model_info, train_and_score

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


def test_release_models_is_its_own_target_and_release_needs_no_training(tmp_path):
    out = snakemake(tmp_path, "-n", "--printshellcmds", "release_models").stdout
    (line,) = [line for line in out.splitlines()
               if line.startswith("Shell command: topgrasp release") and " models " in line]
    argv = shlex.split(line.removeprefix("Shell command: topgrasp "))
    module, args = cli.parse(argv[:argv.index(">")])
    assert module.__name__ == "topgrasp.release" and args.step == "models"
    assert args.release == "results/release/topgrasp-smoke-1.0.0/checksums.sha256"
    assert args.index == "results/release/topgrasp-smoke-1.0.0/models/models.csv"
    assert "results/models/forest/small_standoff0_fold0_seed0.model" in args.models
    assert args.closed_loop == "results/closed_loop.csv"
    stats = out.split("Job stats:")[1].split("Reasons:")[0].split()
    assert "train" in stats and "release" in stats
    stats = snakemake(tmp_path, "-n", "release").stdout.split("Job stats:")[1]
    assert "train" not in stats.split("Reasons:")[0].split()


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


def release_with_models(pipeline, config, tmp_path):
    """The tiny release with the forest trained on its train split as the run's one final
    model, beside a hand-made Table 5 row and closed-loop rows of it."""
    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    splits = {}
    for split in ("train", "test"):
        table, templates = release_data.load(release, split, "small")
        splits[split] = Split.from_rows(templates, release_data.standoff_rows(table, 0))
    training = config["training"]
    method = methods.get("forest")
    result = train_and_score(method, "small", 0, 0, splits["train"], splits["test"], training,
                             "cpu")
    assert result.model is not None
    model = pipeline / "models" / "forest" / "small_standoff0_fold0_seed0.model"
    data = {**config, "templates": {**config["templates"], "size": 8}}
    model_archive.save(result.model, model,
                       model_info(result.metrics, data, result.settings, method))
    empty = pipeline / "models" / "forest" / "medium_standoff0_fold0_seed0.model"
    empty.write_bytes(b"")  # a group without training data: no model, no card
    summary = pd.DataFrame([{"group": "small", "standoff": 0, "method": "forest",
                             "metric": metric, "value": value, "low": value - 0.25,
                             "high": min(value + 0.125, 1.0), "seeds": 1, "folds": 1,
                             "objects": 1, "sets": 2}
                            for metric, value in (("top1", 0.625), ("cv_top1", 0.375))])
    summary.to_csv(pipeline / "evaluation_summary.csv", index=False)
    closed = pd.DataFrame({"method": "forest", "group": "small", "standoff": 0, "fold": 0,
                           "seed": 0, "set": ["cube/0", "cube/1", "cube/2"], "object": "cube",
                           "view": [0, 1, 2], "predicted": [1, 0, 1],
                           "success_rate": [1.0, 0.0, 0.5]})
    closed.to_csv(pipeline / "closed_loop.csv", index=False)
    stage = json.dumps({key: config[key] for key in ("seed", "release", "evaluation", "gripper",
                                                      "simulation", "split")})
    cli.main(["release", "--config", stage, "models",
              "--release", str(release / "checksums.sha256"), "--models", str(model), str(empty),
              "--arrays", *parts(pipeline, "npy"), "--indexes", *parts(pipeline, "parquet"),
              "--summary", str(pipeline / "evaluation_summary.csv"),
              "--closed-loop", str(pipeline / "closed_loop.csv"),
              "--index", str(release / "models" / "models.csv")])
    return release, model


def test_a_release_carries_its_models_with_cards_checksummed(pipeline, config, tmp_path):
    release, model = release_with_models(pipeline, config, tmp_path)
    copied = release / "models" / "forest-small_standoff0_fold0_seed0.model"
    assert copied.read_bytes() == model.read_bytes()
    assert sorted(p.name for p in (release / "models").iterdir()) == [
        copied.name, f"{copied.name}.md", "models.csv"]  # the empty model left out
    assert release_data.verify(release) == []
    manifest = release_data.read_manifest(release)
    assert [m["file"] for m in manifest["models"]] == [f"models/{copied.name}"]
    assert f"models/{copied.name}" in manifest["files"]
    listing = (release / "checksums.sha256").read_text()
    assert f"{release_data.sha256(copied)}  models/{copied.name}" in listing
    card = (release / "models" / f"{copied.name}.md").read_text()
    assert "topgrasp-tiny-1.0.0" in card and "0123456789ab" in card
    # The MLflow training run's digest of its data, and the release file's sha256.
    trained = [pipeline / "dataset" / f"small_train.{suffix}" for suffix in ("npy", "parquet")]
    digest = tracking.data_input("small_train", trained, "training")["digest"]
    assert f"small_train `{digest}`" in card
    assert release_data.sha256(release / "templates" / "small-train.npy") in card
    assert "0.625 [0.375, 0.750]" in card  # its Table 5 row, not cv_top1's
    # Closed loop: 1.0, 0.0, 0.5 over one object's three views: too few objects for an interval.
    assert "Closed-loop success" in card
    assert "0.500 (too few objects for an interval: 1 test objects" in card
    assert "8.5 cm opening" in card and "metres" in card and "## Licence" in card
    table = pd.read_csv(release / "models" / "models.csv")
    assert table[["top1", "closed_loop"]].iloc[0].tolist() == [0.625, 0.5]
    data = bytearray(copied.read_bytes())
    data[len(data) // 2] ^= 1
    copied.write_bytes(bytes(data))
    assert f"altered: models/{copied.name} (its checksum differs)" in release_data.verify(release)


def test_predict_loads_a_released_model(pipeline, config, tmp_path, capsys):
    release, model = release_with_models(pipeline, config, tmp_path)
    copied = release / "models" / "forest-small_standoff0_fold0_seed0.model"
    assert model_archive.load(copied)[1] == model_archive.load(model)[1]
    grid = np.linspace(-0.03, 0.03, 31)  # a flat 6 x 6 cm patch seen from 0.5 m above
    points = np.stack([*np.meshgrid(grid, grid), np.zeros((31, 31))], axis=-1).reshape(-1, 3)
    cloud = tmp_path / "patch.ply"
    o3d.io.write_point_cloud(str(cloud), o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(points)))
    capsys.readouterr()
    cli.main(["predict", "--model", str(copied), "--cloud", str(cloud),
              "--viewpoint", "0", "0", "0.5", "--contact-points", "4"])
    printed = json.loads(capsys.readouterr().out)
    assert printed["method"] == "forest" and printed["group"] == "small"
    assert np.linalg.norm(points - printed["grasp"]["contact"], axis=1).min() < 1e-9


def test_the_card_has_a_hugging_face_header_naming_the_splits_it_has(pipeline, config,
                                                                     tmp_path):
    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    card = (release / "README.md").read_text()
    header = release_meta.read_front_matter(card)
    assert header["license"] == "unknown" and header["task_categories"] == ["robotics"]
    assert header["size_categories"] == ["n<1K"] and "small" in header["tags"]
    assert header["configs"] == [{"config_name": "default", "data_files": [
        {"split": "train", "path": "hypotheses/*-train.parquet"},
        {"split": "test", "path": "hypotheses/*-test.parquet"}]}]
    assert card.split("\n---\n", 1)[1].lstrip().startswith("# topgrasp-tiny-1.0.0")


def test_a_split_without_shards_is_not_in_the_header(tmp_path, config):
    """Every object in train: no test shard, so no test split in the header."""
    results = hand_made_results(tmp_path / "results", {"ball": "train", "cube": "train"},
                                config)
    release = build(results, {**config, "release": {**config["release"], "license": "mit"}},
                    tmp_path / "topgrasp-tiny-1.0.0")
    header = release_meta.read_front_matter((release / "README.md").read_text())
    assert header["license"] == "mit"
    assert [f["split"] for f in header["configs"][0]["data_files"]] == ["train"]


@pytest.mark.parametrize(("rows", "bucket"), [(0, "n<1K"), (999, "n<1K"), (1000, "1K<n<10K"),
                                              (15_620, "10K<n<100K"), (6_200_000, "1M<n<10M")])
def test_size_categories_are_hugging_faces_buckets(rows, bucket):
    assert release_meta.size_category(rows) == bucket


def test_mlcroissant_validates_the_releases_croissant_file(pipeline, config, tmp_path):
    import mlcroissant as mlc

    release = build(pipeline, config, tmp_path / "topgrasp-tiny-1.0.0")
    path = release / "croissant.json"
    dataset = mlc.Dataset(jsonld=path)
    assert not dataset.metadata.ctx.issues.errors
    described = json.loads(path.read_text())
    files = {f["contentUrl"]: f for f in described["distribution"] if "contentUrl" in f}
    for name in ("hypotheses/small-train.parquet", "templates/small-test.npy", "catalog.csv",
                 "objects/ball/object.urdf"):
        assert files[name]["sha256"] == release_data.sha256(release / name)
    assert files["hypotheses/small-train.parquet"]["encodingFormat"] == "application/x-parquet"
    (record_set,) = described["recordSet"]
    fields = {f["name"]: f["dataType"] for f in record_set["field"]}
    columns = pd.read_parquet(release / "hypotheses" / "small-train.parquet").columns
    assert list(fields) == list(columns)
    assert fields["object"] == "sc:Text" and fields["p_0"] == "sc:Float"
    assert fields["view"] == "sc:Integer"
    records = list(dataset.records("hypotheses"))
    assert len(records) == release_data.read_manifest(release)["rows"]


@pytest.mark.slow
def test_release_models_on_the_smoke_run_releases_every_model_predict_loads(smoke_runs,
                                                                           tmp_path, capsys):
    """`snakemake release_models` on a copy of the finished smoke run (with its records):
    only the release and release_models jobs run; every trained model is in the release,
    verified, and predicts what its original predicts; croissant.json reads every row."""
    import mlcroissant as mlc

    run = tmp_path / "run"
    shutil.copytree(smoke_runs[0], run, symlinks=True)
    done = snakemake(run, "-j2", "release_models")
    assert re.search(r"^total\s+2$", done.stdout + done.stderr, re.MULTILINE)
    release = run / "results" / "release" / "topgrasp-smoke-1.0.0"
    assert release_data.verify(release) == []
    trained = sorted(p for p in (run / "results" / "models").glob("*/*.model")
                     if p.stat().st_size > 0)
    listed = pd.read_csv(release / "models" / "models.csv")
    assert sorted(listed["file"]) == sorted(f"models/{p.parent.name}-{p.name}" for p in trained)
    summary = pd.read_csv(run / "results" / "evaluation" / "summary.csv")
    row = listed.iloc[0]
    top1 = summary[(summary["method"] == row["method"]) & (summary["group"] == row["group"])
                   & (summary["standoff"] == row["standoff"]) & (summary["metric"] == "top1")]
    card = (release / row["card"]).read_text()
    value, low = top1["value"].iloc[0], top1["low"].iloc[0]
    assert (f"{value:.3f} [{low:.3f}" if pd.notna(low)
            else f"{value:.3f} (too few objects for an interval") in card
    # The released file predicts what the run's own does, on a view the pipeline rendered.
    split = pd.read_csv(run / "results" / "dataset" / "split.csv")
    seen = split.loc[split["group"] == row["group"], "object"].iloc[0]
    with np.load(run / "results" / "views" / f"{seen}.npz") as views:
        points = views["points"][views["view_offsets"][0]:views["view_offsets"][1]]
        eye = views["camera_poses"][0][:3, 3]
    cloud = tmp_path / "view.ply"
    o3d.io.write_point_cloud(str(cloud), o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(points.astype(np.float64))))
    printed = []
    for model in (release / row["file"],
                  run / "results" / "models" / row["method"] / row["file"].split("-", 1)[1]):
        capsys.readouterr()
        cli.main(["predict", "--model", str(model), "--cloud", str(cloud),
                  "--viewpoint", *map(str, eye)])
        printed.append(json.loads(capsys.readouterr().out))
    assert printed[0] == printed[1]
    header = release_meta.read_front_matter((release / "README.md").read_text())
    assert [f["split"] for f in header["configs"][0]["data_files"]] == ["train", "test"]
    records = mlc.Dataset(jsonld=release / "croissant.json").records("hypotheses")
    assert sum(1 for _ in records) == release_data.read_manifest(release)["rows"]
