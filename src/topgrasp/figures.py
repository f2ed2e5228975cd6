"""Pictures a person looks at to check the data (matplotlib, no screen needed)."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from topgrasp import io  # noqa: E402

CHANNELS = ("surface", "occlusion", "free")


def plot_templates(path: Path, name: str, views: dict, templates, index, count: int = 4):
    """A few templates (three channels each) beside the depth image they come from, like the
    paper's Fig. 4: one row per template, picked spread over the accepted ones."""
    rows = max(1, min(count, len(templates)))
    figure, axes = plt.subplots(rows, 4, figsize=(10, 2.6 * rows), squeeze=False)
    if len(templates) == 0:
        axes[0, 0].text(0.5, 0.5, f"{name}: no templates", ha="center", va="center")
        for ax in axes.ravel():
            ax.axis("off")
    picks = np.linspace(0, len(templates) - 1, rows).round().astype(int) if len(templates) else []
    for r, k in enumerate(picks):
        row = index.iloc[k]
        depth = views["depth"][row["view"]]
        rows_hit, cols_hit = np.nonzero(depth > 0)
        top, left = max(rows_hit.min() - 20, 0), max(cols_hit.min() - 20, 0)
        crop = depth[top:rows_hit.max() + 20, left:cols_hit.max() + 20]
        axes[r, 0].imshow(np.where(crop > 0, crop, np.nan), cmap="viridis")
        axes[r, 0].plot(row["col"] - left, row["row"] - top, "rx", markersize=8)
        axes[r, 0].set_title(f"view {row['view']}, depth (x: contact)", fontsize=8)
        for c, channel in enumerate(CHANNELS):
            axes[r, c + 1].imshow(templates[k, c].astype(np.float32), vmin=0, vmax=1,
                                  cmap="gray", origin="lower")
            axes[r, c + 1].set_title(
                f"{channel} (point {row['point_id']}, roll {row['roll_id']})", fontsize=8)
        for ax in axes[r]:
            ax.set_xticks([])
            ax.set_yticks([])
    figure.suptitle(f"Local shape templates of {name}")
    figure.tight_layout()
    with io.atomic_path(path) as tmp:
        figure.savefig(tmp, format="png", dpi=80, metadata={"Software": None})
    plt.close(figure)
