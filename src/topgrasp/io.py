"""Atomic file writing: every output goes to a temporary name in its folder, then is renamed,
so an interrupted job never leaves a half-written file that looks finished.

pandas is imported only where a table is read: a job that writes no table (render) does not
pay its half second of start-up."""

from __future__ import annotations

import glob
import json
import os
import tempfile
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pandas as pd

_UMASK = os.umask(0)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | os.PathLike):
    """Yield a temporary path beside `path`; rename it onto `path` when the block succeeds.

    Temporary files of an earlier write of `path` that was killed (SIGKILL, power loss: no
    `finally` ran) are removed first: one job writes a given output, so they are stale."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # mkstemp's names: prefix, 8 random characters, suffix.
    for stale in path.parent.glob(glob.escape(f".{path.name}.") + "?" * 8
                                  + glob.escape(path.suffix)):
        stale.unlink(missing_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes files private; outputs are for everyone
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def _write(path, writer: Callable[[Path], None]) -> None:
    with atomic_path(path) as tmp:
        writer(tmp)


def write_json(path, obj) -> None:
    _write(path, lambda t: t.write_text(json.dumps(obj, indent=2, sort_keys=True) + "\n"))


def write_text(path, text: str) -> None:
    _write(path, lambda t: t.write_text(text))


def write_parquet(path, df: pd.DataFrame) -> None:
    # No pandas index and no creation timestamp: the same data gives the same bytes.
    _write(path, lambda t: df.to_parquet(t, index=False, engine="pyarrow", compression="zstd"))


def read_csv(path) -> pd.DataFrame:
    """A CSV this package wrote. Only empty fields are missing: an object named "nan", "NA"
    or "null" (a user's nan.obj) stays a name."""
    import pandas as pd

    return pd.read_csv(path, keep_default_na=False, na_values=[""])


def write_csv(path, df: pd.DataFrame) -> None:
    _write(path, lambda t: df.to_csv(t, index=False))


def write_npz(path, **arrays) -> None:
    def writer(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)

    _write(path, writer)


def read_json(path):
    return json.loads(Path(path).read_text())


def read_obj(path) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (V,3 float64) and triangles (F,3 int64, from 0) of an OBJ file whose faces are
    triangles: the `v` and `f` lines (texture and normal indices after a "/" are skipped), as
    trimesh.load(path, process=False) reads them, without importing trimesh (a second).
    Raises ValueError for a face that is not a triangle."""
    vertices, faces = [], []
    for line in Path(path).read_text().splitlines():
        if line.startswith("v "):
            vertices.extend(line.split()[1:4])  # x y z (a colour may follow)
        elif line.startswith("f "):
            corners = line[2:].split()
            if len(corners) != 3:
                raise ValueError(f"{path}: a face of {len(corners)} corners, not a triangle")
            faces.extend(corner.split("/", 1)[0] for corner in corners)
    return (np.array(vertices, dtype=np.float64).reshape(-1, 3),
            np.array(faces, dtype=np.int64).reshape(-1, 3) - 1)
