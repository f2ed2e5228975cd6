"""Which objects a config asks for: names, sources and groups, decided before any job runs.

Sources (config `sources`, or `mesh_dir` alone when it is set):
- random_urdfs: objects picked by seed from pybullet_data/random_urdfs (about 1000 blobs);
- named: pybullet_data's named objects (duck, teddy, bunny, mug, ...);
- bottles: procedurally generated bottles (topgrasp.bottles), always the bottles group;
- mesh_dir: a user's folder of OBJ/STL/PLY/OFF meshes; groups from its groups.csv, else by size;
- transfer.mesh_dir: such a folder of objects never trained on (transfer_objects).
Non-bottle objects are spread over the small, medium and large groups by a seeded shuffle and
later scaled so their largest extent falls in the group's range."""

from __future__ import annotations

import re
import zlib
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pybullet_data

if TYPE_CHECKING:
    import pandas as pd

GROUPS = ("bottles", "small", "medium", "large")
SIZE_GROUPS = ("small", "medium", "large")
MESH_SUFFIXES = (".obj", ".stl", ".ply", ".off")

# pybullet_data's named objects that are single rigid shapes, by the file that holds the mesh.
NAMED_OBJECTS = {
    "duck": "duck.obj",
    "teddy": "teddy2_VHACD_CHs.obj",
    "bunny": "bunny.obj",
    "mug": "objects/mug.obj",
    "soccerball": "soccerball.obj",
    "torus": "torus/torus_textured.obj",
    "sphere": "sphere_smooth.obj",
    "cube": "cube.obj",
    "concave_box": "toys/concave_box.obj",
    "cylinder": "toys/cylinder.obj",
    "prism": "toys/prism.obj",
    "shape_sorter": "toys/shape_sorter.obj",
    "lego": "lego/lego.obj",
    "jenga": "jenga/jenga.obj",
    "domino": "domino/domino.obj",
}

COLUMNS = ["object", "source", "path", "group", "target_extent", "seed"]


class ConfigError(ValueError):
    """A config that cannot give a meaningful run; the message names the key."""


def object_seed(seed: int, name: str) -> int:
    """A per-object seed: stable across runs and independent of which other objects exist."""
    return (int(seed) * 1_000_003 + zlib.crc32(name.encode())) % 2**32


def _safe_name(stem: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "_", stem).strip("_") or "mesh"


def _user_objects(mesh_dir: Path, key: str = "mesh_dir", prefix: str = "") -> list[dict]:
    if not mesh_dir.is_dir():
        raise ConfigError(f"{key}: {mesh_dir} is not a folder")
    files = sorted(f for f in mesh_dir.iterdir() if f.suffix.lower() in MESH_SUFFIXES)
    groups = {}
    groups_csv = mesh_dir / "groups.csv"
    if groups_csv.exists():
        import pandas as pd  # here and in list_objects: preprocess imports SIZE_GROUPS only

        table = pd.read_csv(groups_csv)
        if not {"file", "group"} <= set(table.columns):
            raise ConfigError(f"{key}: {groups_csv} needs the columns file,group")
        bad = sorted(set(table["group"]) - set(GROUPS))
        if bad:
            raise ConfigError(f"{key}: {groups_csv} names unknown groups {bad}; use {GROUPS}")
        groups = dict(zip(table["file"], table["group"], strict=True))
    names: dict[str, int] = {}
    rows = []
    for f in files:
        name = prefix + _safe_name(f.stem)
        if name in names:  # a.obj and a.stl: keep both, told apart by suffix
            name = f"{name}_{f.suffix[1:].lower()}"
        names[name] = 1
        # group "" = decided by the mesh's own size in preprocessing
        rows.append({"object": name, "source": "mesh_dir", "path": str(f.resolve()),
                     "group": groups.get(f.name, "")})
    return rows


def _builtin_objects(sources: dict, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    data = Path(pybullet_data.getDataPath())
    rows = []
    random_dir = data / "random_urdfs"
    available = sorted(p.name for p in random_dir.iterdir() if (p / f"{p.name}.obj").exists())
    count = sources["random_urdfs"]
    if count > len(available):
        raise ConfigError(
            f"sources.random_urdfs: {count} asked for, pybullet_data has {len(available)}"
        )
    for i in sorted(rng.choice(len(available), size=count, replace=False)):
        stem = available[i]
        rows.append({"object": f"random_{stem}", "source": "random_urdfs",
                     "path": str(random_dir / stem / f"{stem}.obj")})
    for name in sources["named"]:
        if name not in NAMED_OBJECTS:
            raise ConfigError(
                f"sources.named: unknown object {name!r}; known: {sorted(NAMED_OBJECTS)}"
            )
        rows.append({"object": name, "source": "named", "path": str(data / NAMED_OBJECTS[name])})
    # Seeded shuffle, then round robin: the size groups get (nearly) equal counts.
    order = np.random.default_rng(seed + 1).permutation(len(rows))
    for rank, i in enumerate(order):
        rows[i]["group"] = SIZE_GROUPS[rank % len(SIZE_GROUPS)]
    for k in range(sources["bottles"]):
        rows.append({"object": f"bottle_{k:03d}", "source": "bottles", "path": "",
                     "group": "bottles"})
    return rows


def list_objects(config: dict) -> pd.DataFrame:
    """The objects of a validated config, one row each: object, source, path, group,
    target_extent (largest extent after scaling; NaN = keep the mesh's own size) and seed."""
    seed = config["seed"]
    mesh_dir = config.get("mesh_dir")
    rows = _user_objects(Path(mesh_dir)) if mesh_dir else _builtin_objects(config["sources"], seed)
    if not rows:
        where = f"mesh_dir {mesh_dir}" if mesh_dir else "sources"
        raise ConfigError(f"{where}: the config yields no objects")
    return _table(rows, config)


def transfer_objects(config: dict, trained: pd.DataFrame | None = None) -> pd.DataFrame:
    """The transfer set's objects (config `transfer`), as list_objects gives them (source
    "transfer", names `{transfer.name}_{file stem}`); none without `transfer.mesh_dir`.
    Raises ConfigError where the folder holds no mesh or a name is one of `trained`'s."""
    settings = config["transfer"]
    if not settings["mesh_dir"]:
        import pandas as pd

        return pd.DataFrame(columns=COLUMNS)
    rows = _user_objects(Path(settings["mesh_dir"]), "transfer.mesh_dir",
                         f"{settings['name']}_")
    if not rows:
        raise ConfigError(f"transfer.mesh_dir {settings['mesh_dir']}: no OBJ/STL/PLY/OFF mesh")
    for row in rows:
        row["source"] = "transfer"
    table = _table(rows, config)
    clash = sorted(set(table["object"]) & set(() if trained is None else trained["object"]))
    if clash:
        raise ConfigError(f"transfer.name: the objects {clash} are also the run's own; give "
                          "transfer.name another value")
    return table


def _table(rows: list[dict], config: dict) -> pd.DataFrame:
    """Object rows with their seeds and target extents, sorted by name (COLUMNS)."""
    seed = config["seed"]
    for row in rows:
        row["seed"] = object_seed(seed, row["object"])
        group = row["group"]
        if row["source"] in ("mesh_dir", "transfer"):
            row["target_extent"] = float("nan")  # user meshes keep their size unless out of range
        else:
            low, high = config["size_range"][group]
            row["target_extent"] = float(np.random.default_rng(row["seed"]).uniform(low, high))
    import pandas as pd

    table = pd.DataFrame(rows).reindex(columns=COLUMNS)
    return table.sort_values("object", kind="stable").reset_index(drop=True)
