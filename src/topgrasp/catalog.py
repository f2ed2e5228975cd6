"""The catalog: every object's meta.json gathered into results/catalog.csv, one row each.

Later stages import rejected_reason from here; pandas is imported only by the catalog job."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from topgrasp import io, tracking

if TYPE_CHECKING:
    import pandas as pd

# Leading columns in this order; any others follow alphabetically.
FIRST = ["object", "source", "group", "status", "reason", "repairs", "scale", "max_extent",
         "extent_x", "extent_y", "extent_z", "watertight", "mass", "friction", "faces",
         "collision_pieces"]


def add_arguments(parser) -> None:
    parser.add_argument("--meta", nargs="+", required=True, help="meta.json of each object")
    parser.add_argument("--out", required=True, help="catalog CSV")


def run(args) -> None:
    with tracking.job_run("catalog", deferred=True) as job:
        table = build_catalog(args.meta)
        io.write_csv(args.out, table)
        counts = table.groupby(["group", "status"]).size()
        if job:
            job.metrics({f"{group or 'ungrouped'}/{status}": n
                         for (group, status), n in counts.items()})
            job.artifact(args.out)
    print(counts.to_string())
    for row in table[table["status"] == "rejected"].itertuples():
        print(f"rejected {row.object}: {row.reason}")


def build_catalog(meta_paths) -> pd.DataFrame:
    import pandas as pd

    table = pd.DataFrame([io.read_json(p) for p in meta_paths])
    rest = sorted(set(table.columns) - set(FIRST))
    table = table.reindex(columns=FIRST + rest)
    return table.sort_values("object", kind="stable").reset_index(drop=True)


def rejected_reason(mesh_dir) -> str | None:
    """Why preprocessing rejected the object in `mesh_dir`, or None when it is usable.

    Later stages call this first and write an empty output for a rejected object. Outside
    the pipeline (no meta.json beside the mesh) every mesh counts as usable."""
    path = Path(mesh_dir) / "meta.json"
    if not path.exists():
        return None
    meta = io.read_json(path)
    return meta["reason"] if meta["status"] == "rejected" else None
