"""A versioned release of the generated data, for others to train on (docs/release.md).

`topgrasp release build` (the `release` rule, not part of `all`) writes
results/release/topgrasp-{name}-{version}/ from the pipeline's own files:

    README.md                          the dataset card (topgrasp.release_card)
    hypotheses/{group}-{split}.parquet one row per template of the hypothesis sets: object,
                                       group, split, set, view, contact, approach, roll, hand
                                       orientation, and per stand-off k the grasp id, stand-off,
                                       palm position, y, p and trial outcome counts (`_k`)
    templates/{group}-{split}.npy      N×3×H×W float16, row k = the shard's row k
    catalog.csv, split.csv, stats.csv  every object; train / test; sizes and data ratios
    config.yaml                        every setting that made the data
    croissant.json                     the MLCommons Croissant description (release_meta)
    objects/{object}/                  mesh.obj, collision.obj, object.urdf (accepted objects)
    manifest.json, checksums.sha256    schema version, files, rows; sha256 of every file

The rows are the sets stage's (results/dataset/{group}_{split}.*: the templates within
`sets.max_angle_deg` of the view), in its order, so training from a release gives the
pipeline's scores. `topgrasp release verify PATH` checks a release (topgrasp.release_data,
which is also its reader and needs nothing of the pipeline)."""

import json
import os
import shutil
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from topgrasp import io, release_card, release_data, release_meta, release_models
from topgrasp.dataset import parts
from topgrasp.stage import Input, Output, Stage
from topgrasp.summary import CONFIGFILES_ENV
from topgrasp.tracking import Logged, git_commit

# The config blocks that made the data; config.yaml and the card hold them (the rule passes
# them all, so that a change to any of them rebuilds the release).
DATA_BLOCKS = ("seed", "mesh_dir", "sources", "size_range", "mesh", "views", "camera", "noise",
               "grasps", "gripper", "simulation", "templates", "labels", "split", "sets")
# An accepted object's files that go into the release (meta.json's facts are the catalog's).
OBJECT_FILES = ("mesh.obj", "collision.obj", "object.urdf")
# A template row's columns that both stand-offs share, in the order a shard has them.
SHARED_COLUMNS = ["object", "group", "split", "set", "view", "point_id", "roll_id", "angle",
                  "surface_points", "pixel_row", "pixel_col", "contact_x", "contact_y",
                  "contact_z", "approach_x", "approach_y", "approach_z", "roll", "quat_x",
                  "quat_y", "quat_z", "quat_w"]

STEPS = {
    "build": Stage(help="write a release folder from the pipeline's files", files={
        "arrays": Input("the sets' template arrays (.npy), one per (group, split) of "
                        "dataset.parts(split.folds)", many=True),
        "indexes": Input("their indexes (Parquet), in the same order", many=True),
        # Per object, in the order of --objects:
        "meshes": Input("each object's folder from preprocess", many=True),
        "grasps": Input("each object's grasps (Parquet)", many=True),
        "robustness": Input("each object's robustness (Parquet)", many=True),
        "catalog": Input("results/catalog.csv"),
        "split": Input("results/dataset/split.csv"),
        "stats": Input("results/dataset/stats.csv"),
        # A file, not the folder: Snakemake would add its own marker to a directory output.
        "checksums": Output("the release's checksums.sha256, written last; its folder, "
                            "results/release/topgrasp-{name}-{version}/, is the release"),
    }),
    "verify": Stage(help="check a release's checksums and manifest; exit 1 on any problem"),
    "models": release_models.STEP,
}


def add_arguments(parser, step: str) -> None:
    if step == "build":
        parser.add_argument("--objects", nargs="+", required=True, help="object names")
        parser.add_argument("--config-hash", required=True,
                            help="the whole config's hash (as the MLflow parent run's tag)")
    elif step == "verify":
        parser.add_argument("path", help="a release folder")


def run(args) -> Logged | None:
    return {"build": build, "verify": verify, "models": release_models.add_models}[args.step](
        args)


def verify(args) -> None:
    problems = release_data.verify(args.path)
    for problem in problems:
        print(problem)
    if problems:
        raise SystemExit(f"{args.path}: {len(problems)} problem(s)")
    print(f"{args.path}: every file and row as the manifest and checksums say")


def grasp_table(objects, grasps_paths, robustness_paths) -> pd.DataFrame:
    """Every grasp of every object with its trial outcomes, indexed by (object, grasp_id)."""
    frames = []
    for name, grasps, robustness in zip(objects, grasps_paths, robustness_paths, strict=True):
        table = pd.read_parquet(grasps).merge(pd.read_parquet(robustness), on="grasp_id",
                                              validate="one_to_one")
        frames.append(table.assign(object=name))
    return pd.concat(frames, ignore_index=True).set_index(["object", "grasp_id"])


def hypothesis_rows(index: pd.DataFrame, grasps: pd.DataFrame, group: str,
                    split: str) -> pd.DataFrame:
    """A sets index (one row per template) as a release shard: the template's own columns,
    its contact, approach, roll and orientation (the same for both stand-offs), then each
    stand-off's grasp, label y (the sets' own), robustness p and outcome counts."""
    rows = index.rename(columns={"row": "pixel_row", "col": "pixel_col"})
    rows = rows.assign(group=group, split=split)
    first = grasps.loc[list(zip(rows["object"], rows["grasp_id_0"], strict=True))]
    for axis in "xyz":
        rows[f"contact_{axis}"] = first[f"contact_{axis}"].to_numpy()
        rows[f"approach_{axis}"] = -first[f"normal_{axis}"].to_numpy()
    for column in ("roll", "quat_x", "quat_y", "quat_z", "quat_w"):
        rows[column] = first[column].to_numpy()
    for k in (0, 1):  # grasp_id_k is the index's own
        own = grasps.loc[list(zip(rows["object"], rows[f"grasp_id_{k}"], strict=True))]
        for column in release_data.STANDOFF_COLUMNS[1:]:
            values = index[f"y{k}"] if column == "y" else own[column]
            rows[f"{column}_{k}"] = values.to_numpy()
    own_columns = [f"{name}_{k}" for k in (0, 1) for name in release_data.STANDOFF_COLUMNS]
    return rows[SHARED_COLUMNS + own_columns].reset_index(drop=True)


def write_shards(folder: Path, args, grasps: pd.DataFrame) -> list[dict]:
    """hypotheses/ and templates/, one shard per (group, split) with rows (the split a fold's
    name with split.folds > 1); the manifest's entry of each."""
    shards = []
    for (group, split), array_path, index_path in zip(parts(args.config["split"]["folds"]),
                                                      args.arrays, args.indexes, strict=True):
        index = pd.read_parquet(index_path)
        if index.empty:  # a group without objects in this split: no shard
            continue
        stem = f"{group}-{split}"
        shard = {"group": group, "split": split, "rows": len(index),
                 "hypotheses": f"hypotheses/{stem}.parquet", "templates": f"templates/{stem}.npy"}
        hypothesis_rows(index, grasps, group, split).to_parquet(folder / shard["hypotheses"],
                                                                index=False)
        shutil.copyfile(array_path, folder / shard["templates"])  # the sets' array as it is
        shards.append(shard)
    return shards


def copy_objects(folder: Path, catalog: pd.DataFrame, objects, meshes) -> list[str]:
    """objects/{object}/ for every accepted object; their names."""
    accepted = set(catalog.loc[catalog["status"] == "ok", "object"])
    copied = []
    for name, mesh_folder in zip(objects, meshes, strict=True):
        if name in accepted:
            (folder / "objects" / name).mkdir(parents=True)
            for file in OBJECT_FILES:
                shutil.copyfile(Path(mesh_folder) / file, folder / "objects" / name / file)
            copied.append(name)
    return copied


def package_versions() -> dict:
    """The versions of the packages that made the data (physics, meshes, sensor)."""
    from importlib.metadata import PackageNotFoundError, version

    versions = {}
    for package in ("pybullet", "open3d", "trimesh", "numpy"):
        try:
            versions[package] = version(package)
        except PackageNotFoundError:
            versions[package] = "not installed"
    return versions


def build(args) -> Logged:
    if Path(args.checksums).name != release_data.CHECKSUMS:
        raise SystemExit(f"--checksums must name a {release_data.CHECKSUMS}: {args.checksums}")
    out = Path(args.checksums).parent
    folder = out.with_name(out.name + ".partial")  # renamed once whole
    shutil.rmtree(folder, ignore_errors=True)
    for sub in ("hypotheses", "templates", "objects"):
        (folder / sub).mkdir(parents=True)
    data_config = {key: args.config[key] for key in DATA_BLOCKS}
    catalog = io.read_csv(args.catalog)
    grasps = grasp_table(args.objects, args.grasps, args.robustness)
    shards = write_shards(folder, args, grasps)
    objects = copy_objects(folder, catalog, args.objects, args.meshes)
    for source, name in ((args.catalog, "catalog.csv"), (args.split, "split.csv"),
                         (args.stats, "stats.csv")):
        shutil.copyfile(source, folder / name)
    (folder / "config.yaml").write_text(yaml.safe_dump(json.loads(json.dumps(data_config)),
                                                       sort_keys=False))
    facts = {
        "name": out.name, "version": args.config["release"]["version"],
        "config_hash": args.config_hash, "commit": git_commit(),
        "config_files": os.environ.get(CONFIGFILES_ENV, "n/a"),
        "created": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "packages": package_versions(), "rows": sum(s["rows"] for s in shards),
    }
    first = np.load(folder / shards[0]["templates"], mmap_mode="r") if shards else None
    template_shape = list(first.shape[1:]) if shards else []
    licence = release_meta.data_licence(args.config["release"]["license"])
    text = release_card.card(facts, data_config, shards, template_shape, catalog,
                             pd.read_csv(args.stats), objects, folder, licence)
    io.write_text(folder / "README.md", text)
    release_meta.write_croissant(folder, facts, shards, licence, release_card.intro(
        facts, data_config, facts["rows"], template_shape, objects))
    manifest = {"schema_version": release_data.SCHEMA_VERSION, **facts,
                "template_shape": template_shape, "objects": objects, "shards": shards,
                "files": {name: {"bytes": (folder / name).stat().st_size}
                          for name in release_data.files_in(folder)}}
    (folder / release_data.MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
    release_data.write_checksums(folder)
    shutil.rmtree(out, ignore_errors=True)
    os.replace(folder, out)
    size = sum(path.stat().st_size for path in out.rglob("*") if path.is_file())
    print(f"{out}: {manifest['rows']} templates, {len(objects)} objects, {size / 1e6:.2f} MB")
    return Logged(params={"release": out.name},
                  metrics={"rows": manifest["rows"], "objects": len(objects), "bytes": size})
