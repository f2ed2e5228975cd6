#!/usr/bin/env bash
# Household meshes from a source topgrasp does not train on, for the transfer set (config
# transfer.mesh_dir): robosuite's objects (robosuite 1.4.1, MIT licence, from PyPI; the wheel
# alone, none of its dependencies), unpacked as OBJ files into DEST.
#   bash workflow/scripts/robosuite_meshes.sh data/robosuite
set -euo pipefail
dest=${1:?usage: robosuite_meshes.sh DEST}
cd "$(dirname "$0")/../.."
python=${PYTHON:-.venv/bin/python}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
"$python" -m pip download -q --no-deps robosuite==1.4.1 -d "$scratch"
mkdir -p "$dest"
# The shapes of robosuite/models/assets/objects/meshes (the primitives cube, cylinder and
# sphere8 left out: pybullet_data has their like).
"$python" - "$scratch"/robosuite-1.4.1-*.whl "$dest" <<'PY'
import sys
import zipfile
from pathlib import Path

wheel, dest = sys.argv[1], Path(sys.argv[2])
folder = "robosuite/models/assets/objects/meshes/"
keep = ("bottle", "bread", "can", "cereal", "handles", "lemon", "milk")
with zipfile.ZipFile(wheel) as archive:
    for name in keep:
        (dest / f"{name}.obj").write_bytes(archive.read(f"{folder}{name}.obj"))
    (dest / "LICENSE.robosuite").write_bytes(archive.read("robosuite-1.4.1.dist-info/LICENSE"))
print(f"{len(keep)} meshes in {dest}")
PY
