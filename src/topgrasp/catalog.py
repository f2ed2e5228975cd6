"""The catalog: every object's meta.json gathered into results/catalog.csv, one row each.

The command line (cli.py) asks rejected_reason whether a per-object stage should write its
empty outputs; pandas is imported only by the catalog job."""

from __future__ import annotations

from typing import TYPE_CHECKING

from topgrasp import io
from topgrasp.stage import Input, Output, Stage
from topgrasp.tracking import Logged

if TYPE_CHECKING:
    import pandas as pd

# Leading columns in this order; any others follow alphabetically.
FIRST = ["object", "source", "group", "status", "reason", "repairs", "scale", "max_extent",
         "extent_x", "extent_y", "extent_z", "watertight", "mass", "friction", "faces",
         "collision_pieces"]


STAGE = Stage({"meshes": Input("each object's folder from preprocess (its meta.json)", many=True),
               "out": Output("catalog CSV", artifact=True)})


def run(args) -> Logged:
    table = build_catalog([f"{folder}/meta.json" for folder in args.meshes])
    io.write_csv(args.out, table)
    counts = table.groupby(["group", "status"]).size()
    print(counts.to_string())
    for row in table[table["status"] == "rejected"].itertuples():
        print(f"rejected {row.object}: {row.reason}")
    return Logged(metrics={f"{group or 'ungrouped'}/{status}": n
                           for (group, status), n in counts.items()})


def build_catalog(meta_paths) -> pd.DataFrame:
    import pandas as pd

    table = pd.DataFrame([io.read_json(p) for p in meta_paths])
    rest = sorted(set(table.columns) - set(FIRST))
    table = table.reindex(columns=FIRST + rest)
    return table.sort_values("object", kind="stable").reset_index(drop=True)


def rejected_reason(meta_path) -> str | None:
    """Why preprocessing rejected the object whose meta.json is `meta_path`, or None when the
    object is usable."""
    meta = io.read_json(meta_path)
    return meta["reason"] if meta["status"] == "rejected" else None
