"""What data hubs read of a release (topgrasp.release, docs/release.md): the dataset card's
Hugging Face YAML header and croissant.json, the MLCommons Croissant description made and
validated with `mlcroissant`, both written from the release's own files and the config; and
the licences a release and its model cards state."""

import json
from importlib.metadata import PackageNotFoundError, metadata
from pathlib import Path

import pandas as pd
import yaml

from topgrasp import release_data

CROISSANT = "croissant.json"
# Hugging Face's size buckets (size_categories): the upper bound of each, then the last.
SIZE_BUCKETS = [(1_000, "n<1K"), (10_000, "1K<n<10K"), (100_000, "10K<n<100K"),
                (1_000_000, "100K<n<1M"), (10_000_000, "1M<n<10M"),
                (100_000_000, "10M<n<100M"), (1_000_000_000, "100M<n<1B"),
                (10_000_000_000, "1B<n<10B"), (100_000_000_000, "10B<n<100B"),
                (1_000_000_000_000, "100B<n<1T")]
TAGS = ["grasping", "grasp-planning", "robot-grasping", "point-cloud", "simulation",
        "pybullet", "parallel-jaw"]
# Encoding formats of a release's files by suffix (croissant.json's FileObjects).
FORMATS = {".parquet": "application/x-parquet", ".npy": "application/x-npy",
           ".csv": "text/csv", ".yaml": "application/yaml", ".json": "application/json",
           ".md": "text/markdown", ".obj": "model/obj", ".urdf": "application/xml",
           ".model": "application/zip"}
# Parquet (pandas) dtype kinds as Croissant data types (mlcroissant.DataType's names).
DATA_TYPES = {"i": "INTEGER", "u": "INTEGER", "f": "FLOAT", "b": "BOOL"}
# What croissant.json describes: the data, not the card, the checks or itself.
NOT_DESCRIBED = {"README.md", release_data.MANIFEST, CROISSANT}


def data_licence(config_licence: str | None) -> str:
    """The data's licence as a hub reads it: the config's `release.license`, else unknown."""
    return config_licence or "unknown"


def project_licence() -> str | None:
    """The topgrasp package's own licence, as its metadata states it (pyproject.toml's
    `license`); None where it states none."""
    try:
        found = metadata("topgrasp")
    except PackageNotFoundError:
        return None
    return found.get("License-Expression") or found.get("License") or None


def size_category(rows: int) -> str:
    return next((name for bound, name in SIZE_BUCKETS if rows < bound), "n>1T")


def splits(shards: list) -> list[str]:
    """The splits the shards have, in their first appearance's order."""
    return list(dict.fromkeys(shard["split"] for shard in shards))


def front_matter(name: str, shards: list, licence: str, groups: list) -> str:
    """The card's Hugging Face header (between `---` lines): licence, name, task, tags, size
    and one data-files config whose splits are exactly the shards' splits."""
    rows = sum(shard["rows"] for shard in shards)
    header = {
        "license": licence,
        "pretty_name": f"{name}: grasp hypotheses with physics labels",
        "task_categories": ["robotics"],
        "tags": [*TAGS, *groups],
        "size_categories": [size_category(rows)],
        "configs": [{"config_name": "default", "data_files": [
            {"split": split, "path": f"hypotheses/*-{split}.parquet"}
            for split in splits(shards)]}],
    }
    return "---\n" + yaml.safe_dump(header, sort_keys=False) + "---"


def read_front_matter(card: str) -> dict:
    """The YAML header of a card's Markdown; ValueError if it has none."""
    if not card.startswith("---\n") or "\n---" not in card[4:]:
        raise ValueError("the card has no YAML header (a first line ---, a closing ---)")
    return yaml.safe_load(card[4:card.index("\n---", 4)])


def column_type(dtype):
    """A column's Croissant data type (sc:Integer, sc:Float, sc:Boolean; else sc:Text)."""
    import mlcroissant as mlc

    return getattr(mlc.DataType, DATA_TYPES.get(getattr(dtype, "kind", "O"), "TEXT"))


def croissant(folder: Path, facts: dict, shards: list, licence: str, description: str):
    """The release as an mlcroissant Metadata: a FileObject (contentUrl, sha256,
    encodingFormat) of every data file, a FileSet of hypotheses/*.parquet and a RecordSet
    `hypotheses` whose fields are the shards' columns with their data types."""
    import mlcroissant as mlc

    files = [name for name in release_data.files_in(folder) if name not in NOT_DESCRIBED]
    distribution = [mlc.FileObject(
        id=name, name=name, content_url=name, sha256=release_data.sha256(folder / name),
        content_size=f"{(folder / name).stat().st_size} B",
        encoding_formats=[FORMATS.get(Path(name).suffix, "application/octet-stream")])
        for name in files]
    distribution.append(mlc.FileSet(
        id="hypotheses-parquet", name="hypotheses-parquet",
        description="every shard of hypotheses/, one row per template",
        encoding_formats=[FORMATS[".parquet"]], includes=["hypotheses/*.parquet"]))
    columns = (pd.read_parquet(folder / shards[0]["hypotheses"]).dtypes.items() if shards
               else [])
    fields = [mlc.Field(
        id=f"hypotheses/{column}", name=column, data_types=[column_type(dtype)],
        source=mlc.Source(file_set="hypotheses-parquet", extract=mlc.Extract(column=column)))
        for column, dtype in columns]
    return mlc.Metadata(
        name=facts["name"], description=description, license=[licence],
        url=None, version=facts["version"], date_published=None,
        cite_as=("Kappler, Schaal, Bohg: Optimizing for what matters: the top grasp "
                 "hypothesis, ICRA 2016 (the task; this data was made by topgrasp)"),
        keywords=TAGS, distribution=distribution,
        record_sets=[mlc.RecordSet(
            id="hypotheses", name="hypotheses", fields=fields,
            description="one row per grasp hypothesis (template) of every shard; row k of "
                        "a shard is row k of its templates/{group}-{split}.npy")])


def write_croissant(folder: Path, facts: dict, shards: list, licence: str,
                    description: str) -> None:
    """croissant.json of the release at `folder`; ValueError naming mlcroissant's errors
    (its own validation of the metadata it made) if there are any."""
    made = croissant(folder, facts, shards, licence, description)
    errors = list(made.ctx.issues.errors)
    if errors:
        raise ValueError(f"{folder / CROISSANT}: mlcroissant finds errors: {errors}")
    (folder / CROISSANT).write_text(json.dumps(made.to_json(), indent=2, default=str) + "\n")
