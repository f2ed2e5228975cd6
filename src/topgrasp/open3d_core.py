"""open3d's compute core without its visualization package.

`import open3d` also imports open3d.visualization, which imports plotly and dash: half a
second of a render job's start-up for nothing it uses. open3d_core() loads the compiled
module open3d.pybind (geometry, t.geometry, core, utility, ...) on its own and leaves no
trace behind: a later `import open3d` (topgrasp predict, a test) runs the package's own
__init__ as usual and reuses the module loaded here."""

import importlib
import importlib.util
import os
import sys
import types


def open3d_core():
    """The module open3d.pybind: the same classes as open3d.geometry, open3d.t, ..."""
    if "open3d.pybind" in sys.modules:
        return sys.modules["open3d.pybind"]
    if "open3d" in sys.modules:  # a full import is under way or done
        return importlib.import_module("open3d.pybind")
    spec = importlib.util.find_spec("open3d")
    package = types.ModuleType("open3d")
    package.__path__ = list(spec.submodule_search_locations)
    sys.modules["open3d"] = package  # a bare package: its __init__ is not run
    os.environ["TCM_ENABLE"] = "1"  # as open3d/__init__ sets it before loading the module
    try:
        return importlib.import_module("open3d.pybind")
    finally:
        del sys.modules["open3d"]
