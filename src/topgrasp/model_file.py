"""Trained model files (results/models/{method}/...model): self-describing, never pickled.

A file holds the model and `info`: method, group, stand-off, seed, the threshold τ chosen by
cross-validation, and the settings that made its training data (templates, grasps, sets,
camera, views, cnn), so `topgrasp predict` extracts templates exactly as training did.

- CNN (`cnn`, `ranking`): torch.save of {"format", "state_dict", "info"}, read back with
  torch.load(weights_only=True): tensors and plain values only, no code runs on loading.
- Forest: skops.io of {"format", "cells", "forest", "info"}; loading trusts exactly one type
  beyond skops' defaults (scikit-learn's tree node storage) and refuses any other.
- A group without training data gives an empty file."""

import zipfile
from io import BytesIO
from pathlib import Path

from topgrasp import io

CNN_FORMAT, FOREST_FORMAT = "topgrasp-cnn-1", "topgrasp-forest-1"
TRUSTED_FOREST_TYPES = ["sklearn.tree._tree.Tree"]


class ModelFileError(ValueError):
    """A model file that cannot be used, with the reason."""


def save(model, path, info: dict) -> None:
    with io.atomic_path(path) as tmp:
        if model is None:
            tmp.write_bytes(b"")
        elif hasattr(model, "state_dict"):
            import torch

            # Through memory: torch names the archive's folder after a file's name, which
            # would put the random temporary name into the model file's bytes.
            buffer = BytesIO()
            torch.save({"format": CNN_FORMAT, "state_dict": model.state_dict(), "info": info},
                       buffer)
            tmp.write_bytes(buffer.getvalue())
        else:
            import skops.io

            skops.io.dump({"format": FOREST_FORMAT, "cells": model.cells,
                           "forest": model.forest, "info": info}, tmp)


def load(path):
    """(model, info) from a model file: a GraspCNN (eval mode, CPU) or a ProbeForest."""
    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {path} does not exist")
    if path.stat().st_size == 0:
        raise ModelFileError(f"model file {path} holds no model: its group had no training data")
    if not zipfile.is_zipfile(path):  # both formats are zip archives
        raise ModelFileError(f"{path} is not a topgrasp model file")
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
    loader = (_load_forest if "schema.json" in names
              else _load_cnn if any(n.endswith("/data.pkl") for n in names) else None)
    if loader is None:
        raise ModelFileError(f"{path} is not a topgrasp model file")
    try:
        return loader(path)
    except ModelFileError:
        raise
    except Exception as error:  # e.g. weights_only refusing a pickled object
        raise ModelFileError(f"{path} is not a topgrasp model file ({error})") from error


def _load_cnn(path: Path):
    import torch

    from topgrasp.models import GraspCNN

    content = torch.load(path, map_location="cpu", weights_only=True)
    if not isinstance(content, dict) or content.get("format") != CNN_FORMAT:
        raise ModelFileError(f"{path} is a torch file but not a topgrasp CNN")
    info = content["info"]
    net = GraspCNN(size=info["template_shape"][-1], **info["settings"]["cnn"])
    net.load_state_dict(content["state_dict"])
    return net.eval(), info


def _load_forest(path: Path):
    import skops.io

    from topgrasp.forest import ProbeForest

    untrusted = set(skops.io.get_untrusted_types(file=path)) - set(TRUSTED_FOREST_TYPES)
    if untrusted:
        raise ModelFileError(f"{path} holds types we do not load: {sorted(untrusted)}")
    content = skops.io.load(path, trusted=TRUSTED_FOREST_TYPES)
    if not isinstance(content, dict) or content.get("format") != FOREST_FORMAT:
        raise ModelFileError(f"{path} is a skops file but not a topgrasp forest")
    return ProbeForest.from_parts(content["cells"], content["forest"]), content["info"]
