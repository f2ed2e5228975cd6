"""Trained model files (results/models/{method}/...model): self-describing, never pickled.

A model file is a zip archive of two members:
- `topgrasp.json`: the format, and `info`: method, group, stand-off, seed, the threshold τ
  chosen by cross-validation, the template shape, and the settings that made its training
  data (templates, grasps, sets, camera, views) and the method's own config blocks, so
  `topgrasp predict` extracts templates exactly as training did and can rebuild the model;
- `model`: the method's payload, written and read by its ModelKind (topgrasp.methods), which
  runs no code of the file on loading.
A group without training data gives an empty file."""

import json
import zipfile
from io import BytesIO
from pathlib import Path

from topgrasp import io, methods

FORMAT = "topgrasp-model-2"
HEADER, PAYLOAD = "topgrasp.json", "model"


class ModelFileError(ValueError):
    """A model file that cannot be used, with the reason."""


def _member(archive: zipfile.ZipFile, name: str, data: bytes) -> None:
    # A fixed date: the same model gives the same bytes, whenever it is written.
    archive.writestr(zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0)), data,
                     compress_type=zipfile.ZIP_DEFLATED)


def save(model, path, info: dict) -> None:
    """Write `model` (None: no training data) of the method info["method"] with its info."""
    with io.atomic_path(path) as tmp:
        if model is None:
            tmp.write_bytes(b"")
            return
        kind = methods.get(info["method"]).kind
        buffer = BytesIO()
        with zipfile.ZipFile(buffer, "w") as archive:
            header = {"format": FORMAT, "kind": kind.name, "info": info}
            _member(archive, HEADER, json.dumps(header, sort_keys=True).encode())
            _member(archive, PAYLOAD, kind.save(model))
        tmp.write_bytes(buffer.getvalue())


def load(path):
    """(model, info) from a model file; the model as its method's ModelKind loads it."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {path} does not exist")
    if path.stat().st_size == 0:
        raise ModelFileError(f"model file {path} holds no model: its group had no training data")
    try:
        with zipfile.ZipFile(path) as archive:
            header = json.loads(archive.read(HEADER))
            payload = archive.read(PAYLOAD)
    except (zipfile.BadZipFile, KeyError, ValueError) as error:
        raise ModelFileError(f"{path} is not a topgrasp model file ({error})") from error
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ModelFileError(f"{path} is not a topgrasp model file (format "
                             f"{header.get('format') if isinstance(header, dict) else None!r})")
    info = header["info"]
    try:
        kind = methods.get(info["method"]).kind
    except methods.MethodError as error:
        raise ModelFileError(f"{path}: {error}") from error
    if kind.name != header.get("kind"):
        raise ModelFileError(f"{path} holds a {header.get('kind')} model, but the method "
                             f"{info['method']!r} makes {kind.name} models")
    try:
        return kind.load(payload, info), info
    except Exception as error:  # e.g. weights_only refusing a pickled object
        raise ModelFileError(f"{path} is not a topgrasp model file ({error})") from error
