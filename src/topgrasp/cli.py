"""The `topgrasp` command: one subcommand per pipeline stage, each a thin call into its module.

Stage settings arrive as one JSON object (`--config`), the slice of the validated Snakemake
config that the stage uses, so a rule passes exactly the keys that should rerun it."""

import argparse
import importlib
import json
import sys

# subcommand -> module in topgrasp; each module defines add_arguments(parser) and run(args).
STAGES = {
    "preprocess": "preprocess",
    "catalog": "catalog",
    "render": "views",
    "grasps": "grasps",
    "simulate": "simulate",
    "templates": "templates",
    "dataset": "dataset",
    "train": "train",
    "evaluate": "evaluate",
    "report": "report",
    "predict": "predict",
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in STAGES:
        print(f"usage: topgrasp {{{','.join(STAGES)}}} [options]   (topgrasp STAGE --help)")
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    # Import only the chosen stage: each job pays for its own dependencies, not all of them.
    module = importlib.import_module(f"topgrasp.{STAGES[argv[0]]}")
    parser = argparse.ArgumentParser(prog=f"topgrasp {argv[0]}", description=module.__doc__)
    parser.add_argument("--config", type=json.loads, default={}, help="stage settings as JSON")
    module.add_arguments(parser)
    module.run(parser.parse_args(argv[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
