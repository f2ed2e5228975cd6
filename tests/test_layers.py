"""The package's layers (docs/development.md): a module imports only from its own layer or
a lower one, lazy imports inside functions included, so that reading up from the bottom
never meets a name defined above."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "topgrasp"

# Bottom to top. `methods` stands for the registry and every built-in method's module.
LAYERS = {
    "base": ["io", "stage", "streams", "phases", "sources", "tracking", "summary", "figures",
             "geometry", "open3d_core", "collision", "hand_urdf", "hand", "bottles",
             "release_data"],
    "learning library": ["networks", "top1", "set_losses", "optimization", "tuning", "methods",
                         "model_archive", "decision", "intervals", "comparisons", "calibration",
                         "synthetic", "clouds", "antipodal"],
    "data stages": ["preprocess", "catalog", "render", "grasps", "simulate", "templates",
                    "dataset"],
    "deployment": ["predict", "planner", "served_planner"],
    "learning and evaluation stages": ["train", "evaluate", "tables", "execute", "report"],
    "compositions of stages": ["closed_loop", "transfer", "regimes", "release", "release_card",
                               "release_meta", "release_models"],
    "entry points": ["cli", "config"],
}
LAYER_OF = {module: rank for rank, modules in enumerate(LAYERS.values()) for module in modules}


def module_of(path: Path) -> str:
    """A file's layer key: its module name in the package, `methods` for the registry's."""
    parts = path.relative_to(PACKAGE).with_suffix("").parts
    return parts[0]


def imported(path: Path) -> set[str]:
    """The package's modules (layer keys) that `path` imports, anywhere in it."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module == "topgrasp":
            names |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("topgrasp."):
            names.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            names |= {a.name.split(".")[1] for a in node.names if a.name.startswith("topgrasp.")}
    return names


def package_files() -> list[Path]:
    return [p for p in sorted(PACKAGE.rglob("*.py")) if p.name != "__init__.py"
            or p.parent != PACKAGE]


def test_every_module_has_a_layer():
    unplaced = sorted({module_of(p) for p in package_files()} - set(LAYER_OF))
    assert not unplaced, f"place these modules in a layer of tests/test_layers.py: {unplaced}"


def test_no_module_imports_from_a_higher_layer():
    layer_names = list(LAYERS)
    upward = [f"{module_of(path)} ({layer_names[LAYER_OF[module_of(path)]]}) imports "
              f"{name} ({layer_names[LAYER_OF[name]]})"
              for path in package_files() for name in imported(path)
              if name in LAYER_OF and LAYER_OF[name] > LAYER_OF[module_of(path)]]
    assert not upward, "\n".join(upward)


def test_the_check_sees_a_lazy_import_from_above(tmp_path):
    path = tmp_path / "example.py"
    path.write_text("def f():\n    from topgrasp.planner import register\n"
                    "from topgrasp import io, dataset\nimport topgrasp.methods.cnn\n")
    assert imported(path) == {"planner", "io", "dataset", "methods"}


MODULE_LINES, CLASS_LINES = 400, 120  # issue 34's bounds: a module and a class read whole


def test_modules_and_classes_stay_readable_whole():
    too_long = []
    for path in package_files():
        text = path.read_text()
        lines = len(text.splitlines())
        if lines >= MODULE_LINES:
            too_long.append(f"{path.relative_to(PACKAGE)}: {lines} lines")
        too_long += [f"{path.relative_to(PACKAGE)}: class {node.name} "
                     f"{node.end_lineno - node.lineno + 1} lines"
                     for node in ast.walk(ast.parse(text)) if isinstance(node, ast.ClassDef)
                     and node.end_lineno - node.lineno + 1 > CLASS_LINES]
    assert not too_long, "\n".join(too_long)
