"""The training methods, as plug-ins: one module per method, each defining `METHOD`.

A `Method` says everything the pipeline needs of it: its name (the `{method}` wildcard and
file names), its row label in the tables, the blocks of `config["training"]` it reads (its
jobs rerun exactly when one of them changes), `fit`, its `ModelKind`: how its models are
stored in a model file, scored, and logged to MLflow, and optionally `settings`: a config
block of its own, `training.<name>`, which topgrasp.config merges into the schema. The
Snakefile's wildcards, the train jobs, the tables, model files, `topgrasp predict` and
MLflow's model logging all read this registry; nothing else names a method.

Methods come from the modules in BUILTIN and from any installed package that declares an
entry point in the group `topgrasp.methods` (in its pyproject.toml:
`[project.entry-points."topgrasp.methods"] mine = "my_package.my_method"`, the module
defining METHOD). Which of them run is `training.methods` (default: all)."""

import functools
import importlib
import re
from collections.abc import Callable
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any

BUILTIN = ("forest", "cnn", "ranking", "listnet", "lambdarank", "topn", "antipodal", "binomial",
           "soft_ranking", "ranking_bce")
ENTRY_POINT_GROUP = "topgrasp.methods"
# Names a method's files may not take: folders beside the methods' own in results/execution/.
RESERVED = {"references": "the oracle and random picks' executions",
            "trials": "the store of executed grasps (results/execution/trials)"}
# Table 5's rows (paper Sec. VI): OURS against the better of its baselines.
OURS, BASELINES = "ranking", ("forest", "cnn")


@dataclass(frozen=True)
class ModelKind:
    """How a family of models is stored, scored and logged.

    save(model) -> bytes and load(bytes, info) -> model: the payload of a model file (no
    pickle: loading runs no code of the file); score(model, x, device) -> scores (N,) for
    templates x (N,3,H,W); log(model, example): the model into the active MLflow run."""

    name: str
    save: Callable[[Any], bytes]
    load: Callable[[bytes, dict], Any]
    score: Callable[[Any, Any, Any], Any]
    log: Callable[[Any, Any], None]


@dataclass(frozen=True)
class Method:
    """One training method. `fit(data, training, seed, device, log) -> (model, history)`:
    train on `data` (a train.Split) with the validated `config["training"]`; `log(step,
    metrics)` takes the live training curve; history maps names to per-step lists
    (written to results/metrics/...npz). `natural_threshold`: the cut its score has without
    cross-validation (a classifier's probability 0.5), or None; only the protocols table
    uses it (docs/learning.md), every result's τ comes from cross-validation.

    `settings`: the method's own block `training.<name>` as a JSON-schema fragment, its
    "description" and "properties" (each key with its type, default and description), e.g.
    `{"description": "...", "properties": {"channel": {"type": "integer", "default": 0,
    "description": "..."}}}`. It is an object (unknown keys are errors, default {}) unless the
    fragment says otherwise, and it joins `config`, so `fit` gets it and its jobs rerun when
    it changes. The built-in methods have none: their blocks, some shared (cnn, ranking),
    are written in workflow/schemas/config.schema.yaml.

    `reads_cloud`: the method scores hypotheses from the view's cloud, not from templates:
    its `fit` gets the same train.Split, whose `cloud_batch()` it may read, and its kind's
    `score` gets topgrasp.clouds.CloudHypotheses (each hypothesis's view cloud and normals,
    camera, hand pose, and the config's gripper and mesh blocks) where every other
    method's gets templates, in training, evaluation and `topgrasp predict` alike.

    `reads_trials`: the method learns from each training hypothesis's trials, not only its
    label: its training job reads the group's robustness files (successes out of valid
    trials per grasp), which its `fit` gets as `data.trials()`; it scores templates."""

    name: str
    label: str
    config: tuple[str, ...]
    fit: Callable
    kind: ModelKind
    natural_threshold: float | None = None
    settings: dict | None = None
    reads_cloud: bool = False
    reads_trials: bool = False

    def __post_init__(self):
        if self.settings is not None and self.name not in self.config:
            object.__setattr__(self, "config", (*self.config, self.name))

    def settings_schema(self) -> dict:
        """The schema node of `training.<name>` (settings must not be None)."""
        return {"type": "object", "additionalProperties": False, "default": {}, **self.settings}


class MethodError(ValueError):
    """A method module that cannot be registered, with the reason."""


@functools.cache
def registry() -> dict[str, Method]:
    """Every installed method by name: the built-in ones first, then the entry points'."""
    modules = [importlib.import_module(f"topgrasp.methods.{name}") for name in BUILTIN]
    modules += [point.load() for point in entry_points(group=ENTRY_POINT_GROUP)]
    methods = {}
    for module in modules:
        method = getattr(module, "METHOD", None)
        if not isinstance(method, Method):
            raise MethodError(f"method module {module.__name__} defines no METHOD (a Method)")
        if not re.fullmatch(r"[a-z][a-z0-9_]*", method.name):
            raise MethodError(f"method name {method.name!r} (module {module.__name__}) must be "
                              "lower-case letters, digits and _")
        if method.name in RESERVED:
            raise MethodError(f"method name {method.name!r} (module {module.__name__}) is taken: "
                              f"{RESERVED[method.name]}")
        if method.name in methods:
            raise MethodError(f"two modules define the method {method.name!r}")
        methods[method.name] = method
    return methods


def configured(training: dict) -> list[str]:
    """The methods a run trains: `training.methods`, or every installed one when it is null.
    Raises MethodError for a name that is not an installed method."""
    installed = registry()
    names = training["methods"] or list(installed)
    unknown = sorted(set(names) - set(installed))
    if unknown:
        raise MethodError(f"training.methods names {unknown}, which are not installed methods "
                          f"({', '.join(installed)})")
    return names


def get(name: str) -> Method:
    methods = registry()
    if name not in methods:
        raise MethodError(f"unknown method {name!r}: installed are {', '.join(methods)}")
    return methods[name]
