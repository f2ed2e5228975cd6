"""What a stage declares, once, so that its rule and `topgrasp STAGE` cannot drift apart.

A stage module declares its files by the names its rule gives them, and whether its job logs
to MLflow live:

    STAGE = Stage({"grasps": Input("grasps parquet"),
                   "out": Output("robustness parquet"),
                   "figure": Output("a picture (PNG)", artifact=True)})

From that, `topgrasp STAGE` has a flag per file (`--grasps`, `--out`, `--figure`: the name
with `-` for `_`), the stage reads `args.grasps`, and the job's MLflow run gets the outputs
marked `artifact`. The rule names each file once, as a named input or output, and hands them
all over with common.smk's `stage_files` (`--name path...` for every named input and output),
so adding an output is one edit in the rule and one here; tests/test_stage.py parses every
job's command of a dry run with the stage's parser, so the two cannot disagree. A stage with
steps (`topgrasp dataset binarize|split|sets`) declares `STEPS = {step: Stage(...)}`.

Each stage also gets its rule's slice of the config as a `StageConfig`: reading a block its
rule did not pass (`stage_config(...)` in common.smk) fails, naming the stage and the block."""

from dataclasses import dataclass, field


@dataclass(frozen=True)
class File:
    help: str
    many: bool = False  # a list of paths (one or more; none at all if also optional)
    optional: bool = False  # may be left out: None, or [] if `many`


@dataclass(frozen=True)
class Input(File):
    pass


@dataclass(frozen=True)
class Output(File):
    artifact: bool = False  # also logged as an artifact of the job's MLflow run


@dataclass(frozen=True)
class Stage:
    files: dict = field(default_factory=dict)  # name -> Input or Output
    # Log the job's MLflow run while it runs; the short per-object data jobs and the small
    # dataset steps spool theirs instead (tracking's module doc says why).
    live: bool = False
    help: str = ""  # a step's one line in `topgrasp STAGE --help`


# A per-object stage (one with `write_empty`) takes its object's folder as `mesh`: cli.py
# reads the folder's meta.json to see whether preprocessing rejected the object.
MESH_FOLDER = Input("the object's folder from preprocess, results/meshes/{object}")
# Read by the hand itself (topgrasp.hand_urdf), named so that Snakemake reruns on a change.
HAND_FILES = Input("the hand's URDF and meshes (gripper.urdf; none for the built-in hand)",
                   many=True, optional=True)


def flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_files(parser, files: dict) -> None:
    """A flag per declared file; the stage reads each as `args.<name>`."""
    for name, file in files.items():
        nargs = ("*" if file.optional else "+") if file.many else None
        default = ([] if file.many else None) if file.optional else None
        kind = "written" if isinstance(file, Output) else "read"
        parser.add_argument(flag(name), dest=name, nargs=nargs, default=default,
                            required=not file.optional, metavar="PATH",
                            help=f"{file.help} ({kind})")


def artifacts(files: dict, args) -> list:
    """The paths of the outputs declared as artifacts, in the order declared."""
    paths = []
    for name, file in files.items():
        if isinstance(file, Output) and file.artifact:
            value = getattr(args, name)
            paths += value if file.many else [value]
    return paths


class MissingConfigBlock(KeyError):
    def __str__(self) -> str:
        return self.args[0]


class StageConfig(dict):
    """The config blocks a stage's rule passed (`--config`). Reading any other block fails:
    the rule's `stage_config(...)` would not rerun the stage when that block changes."""

    def __init__(self, stage: str, blocks: dict):
        super().__init__(blocks)
        self.stage = stage

    def __missing__(self, key):
        raise MissingConfigBlock(
            f"stage {self.stage} read config block {key!r}, which its rule did not pass "
            f"(it passed: {', '.join(sorted(self)) or 'nothing'}); add it to the rule's "
            f"stage_config(...) in workflow/rules/")

    def __reduce__(self):  # picklable for worker processes
        return StageConfig, (self.stage, dict(self))
