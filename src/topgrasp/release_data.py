"""Reading and checking a topgrasp release (docs/release.md) with nothing of the pipeline:
NumPy, pandas (with pyarrow) and, for `TemplateDataset` only, torch.

A release folder holds hypotheses/{group}-{split}.parquet (one row per template) beside
templates/{group}-{split}.npy (N×3×H×W float16, row k = the shard's row k), the catalog, the
split, each accepted object's mesh and URDF, the dataset card README.md, manifest.json and
checksums.sha256. This module is the whole of what a reader needs: copy it beside a release
and `load(path)`; `verify(path)` is `topgrasp release verify PATH`."""

import functools
import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd

SCHEMA_VERSION = 1
MANIFEST = "manifest.json"
CHECKSUMS = "checksums.sha256"
# The columns a template row has once per stand-off k, as `{column}_{k}` (k = 0, 1).
STANDOFF_COLUMNS = ["grasp_id", "standoff", "pos_x", "pos_y", "pos_z", "y", "p", "trials",
                    "valid", "collision", "no_contact", "slipped", "success", "invalid"]


def read_manifest(path) -> dict:
    return json.loads((Path(path) / MANIFEST).read_text())


def load(path, split: str | None = None, group: str | None = None, mmap: bool = False):
    """(hypotheses, templates) of a release: one DataFrame of every shard's rows (or only
    those of `split` / `group`) and the N×3×H×W float16 array aligned with it row for row.
    `mmap`: with a single shard, its templates memory-mapped rather than read."""
    root = Path(path)
    shards = [s for s in read_manifest(root)["shards"]
              if split in (None, s["split"]) and group in (None, s["group"])]
    if not shards:
        raise ValueError(f"{root}: no shard of split {split!r} and group {group!r}")
    tables = [pd.read_parquet(root / s["hypotheses"]) for s in shards]
    arrays = [np.load(root / s["templates"], mmap_mode="r" if mmap else None) for s in shards]
    table = pd.concat(tables, ignore_index=True)
    return table, arrays[0] if len(arrays) == 1 else np.concatenate(arrays)


def standoff_rows(table: pd.DataFrame, standoff: int) -> pd.DataFrame:
    """The rows as hypotheses of one stand-off: the shared columns, and the stand-off's own
    without their suffix (grasp_id, y, p, the outcome counts, ...)."""
    own = {f"{name}_{standoff}": name for name in STANDOFF_COLUMNS}
    others = [f"{name}_{k}" for name in STANDOFF_COLUMNS for k in (0, 1)]
    shared = [column for column in table.columns if column not in others]
    return table[shared + list(own)].rename(columns=own)


@functools.cache
def _template_dataset_class():
    import torch  # only for the Dataset: reading a release needs NumPy and pandas alone

    class TemplateDataset(torch.utils.data.Dataset):
        """A release's templates as a torch Dataset: item i is (template as float32 tensor
        3×H×W, label ±1 of `standoff`). `rows` is the shard rows of that stand-off
        (standoff_rows): set, object, p, ... for ranking or grouping by set."""

        def __init__(self, path, split: str | None = "train", group: str | None = None,
                     standoff: int = 0):
            table, self.templates = load(path, split, group)
            self.rows = standoff_rows(table, standoff)
            self.labels = torch.as_tensor(self.rows["y"].to_numpy(np.int64))

        def __len__(self) -> int:
            return len(self.rows)

        def __getitem__(self, i):
            return torch.from_numpy(self.templates[i].astype(np.float32)), self.labels[i]

    return TemplateDataset


def __getattr__(name):  # `TemplateDataset`, imported on first use (it needs torch)
    if name == "TemplateDataset":
        return _template_dataset_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def sha256(path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def files_in(root) -> list[str]:
    """Every file under `root` but the checksums, as sorted POSIX paths relative to it."""
    root = Path(root)
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*")
                  if p.is_file() and p.name != CHECKSUMS)


def write_checksums(root) -> None:
    """checksums.sha256 over every other file, in `sha256sum -c` format."""
    root = Path(root)
    lines = [f"{sha256(root / name)}  {name}\n" for name in files_in(root)]
    (root / CHECKSUMS).write_text("".join(lines))


def verify(path) -> list[str]:
    """What is wrong with the release at `path`, one line per problem (none: it is whole):
    files missing, extra or altered against checksums.sha256, and a manifest whose schema,
    files, sizes or rows disagree with the folder."""
    root = Path(path)
    if not (root / CHECKSUMS).is_file():
        return [f"missing: {CHECKSUMS} (cannot check the files)"]
    listed = {}
    for line in (root / CHECKSUMS).read_text().splitlines():
        digest, _, name = line.partition("  ")
        listed[name] = digest
    problems = []
    for name, digest in listed.items():
        if not (root / name).is_file():
            problems.append(f"missing: {name}")
        elif sha256(root / name) != digest:
            problems.append(f"altered: {name} (its checksum differs)")
    problems += [f"extra: {name} (not in {CHECKSUMS})" for name in files_in(root)
                 if name not in listed]
    if (root / MANIFEST).is_file():
        problems += _manifest_problems(root, listed)
    return problems


def _manifest_problems(root: Path, listed: dict) -> list[str]:
    try:
        manifest = read_manifest(root)
    except ValueError as error:
        return [f"unreadable: {MANIFEST} ({error})"]
    problems = []
    if manifest.get("schema_version") != SCHEMA_VERSION:
        problems.append(f"{MANIFEST}: schema version {manifest.get('schema_version')!r}, "
                        f"this reader knows {SCHEMA_VERSION}")
    files = manifest.get("files", {})
    problems += [f"{MANIFEST}: lists {name}, which {CHECKSUMS} does not" for name in files
                 if name not in listed]
    problems += [f"{MANIFEST}: does not list {name}" for name in listed
                 if name not in files and name != MANIFEST]
    problems += [f"altered: {name} ({(root / name).stat().st_size} bytes, the manifest "
                 f"says {entry['bytes']})" for name, entry in files.items()
                 if (root / name).is_file() and (root / name).stat().st_size != entry["bytes"]]
    for shard in manifest.get("shards", []):
        for key, count in (("hypotheses", _parquet_rows), ("templates", _array_rows)):
            name = shard[key]
            if not (root / name).is_file():
                continue  # named as missing above
            try:
                rows = count(root / name)
            except Exception as error:  # any unreadable file is a problem to name, not a crash
                problems.append(f"unreadable: {name} ({error})")
                continue
            if rows != shard["rows"]:
                problems.append(f"rows: {name} has {rows} rows, the manifest says "
                                f"{shard['rows']}")
    return problems


def _parquet_rows(path) -> int:
    import pyarrow.parquet as pq

    return pq.ParquetFile(path).metadata.num_rows


def _array_rows(path) -> int:
    return np.load(path, mmap_mode="r").shape[0]
