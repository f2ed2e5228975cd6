"""Draw `snakemake --rulegraph` (DOT on stdin) as a PNG, without Graphviz.

    snakemake --rulegraph --quiet all | python workflow/scripts/rulegraph.py docs/rulegraph.png

Rules are placed in columns by their longest path from the sources, data flowing left to
right; edges are arcs, so one passing a box stays apart from it. Also writes the edges beside
the picture (docs/rulegraph.dot, sorted), which a test compares with the workflow's, so the
picture cannot silently go stale."""

import re
import sys
from pathlib import Path


def parse(dot: str) -> tuple[dict, list]:
    """Node labels by id and the (source, target) label pairs of a rulegraph."""
    labels = dict(re.findall(r'^\s*(\d+)\[label = "([^"]+)"', dot, re.MULTILINE))
    edges = re.findall(r"^\s*(\d+) -> (\d+)", dot, re.MULTILINE)
    return labels, sorted((labels[a], labels[b]) for a, b in edges)


def draw(edges: list, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import networkx as nx

    graph = nx.DiGraph([(a, b) for a, b in edges if b != "all"])  # `all` only collects
    for node in nx.topological_sort(graph):
        preds = [graph.nodes[p]["layer"] for p in graph.predecessors(node)]
        graph.nodes[node]["layer"] = 1 + max(preds, default=-1)
    position = nx.multipartite_layout(graph, subset_key="layer")
    figure, ax = plt.subplots(figsize=(12, 4.5))
    nx.draw_networkx(graph, position, ax=ax, node_shape="s", node_size=2600,
                     node_color="#dbe8f6", edgecolors="#3d6fa8", font_size=9,
                     edge_color="grey", arrowsize=14, min_source_margin=22,
                     min_target_margin=26, connectionstyle="arc3,rad=0.25")
    ax.set_axis_off()
    ax.set_title("topgrasp rules (snakemake --rulegraph, without `all`): data flows left to right")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main() -> None:
    out = Path(sys.argv[1])
    _, edges = parse(sys.stdin.read())
    if not edges:
        sys.exit("rulegraph.py: no edges on stdin (pipe `snakemake --rulegraph` into it)")
    draw(edges, out)
    out.with_suffix(".dot").write_text("".join(f"{a} -> {b}\n" for a, b in edges))


if __name__ == "__main__":
    main()
