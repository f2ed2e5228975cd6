"""The `topgrasp` command: one subcommand per pipeline stage, each a thin call into its module.

Stage settings arrive as one JSON object (`--config`), the slice of the validated Snakemake
config that the stage uses, so a rule passes exactly the keys that should rerun it. Every
file a stage reads or writes arrives as an argument from its rule.

This is the one place where jobs meet MLflow and rejected objects: the rule passes its name
and wildcards (`--rule`, `--wildcards`), this opens the job's child run and logs what the
stage's `run(args)` returns (a `tracking.Logged`). A per-object stage (one whose module has
`write_empty`) also gets the object's `--object-meta`: when preprocessing rejected the object,
`write_empty(args)` writes the stage's empty outputs instead of `run(args)`."""

import argparse
import importlib
import json
import sys

# subcommand -> module in topgrasp; each module defines add_arguments(parser) and run(args).
STAGES = {
    "preprocess": "preprocess",
    "catalog": "catalog",
    "render": "render",
    "grasps": "grasps",
    "simulate": "simulate",
    "templates": "templates",
    "dataset": "dataset",
    "train": "train",
    "evaluate": "evaluate",
    "execute": "execute",
    "closed-loop": "closed_loop",
    "report": "report",
    "predict": "predict",
}
# Rules whose runs are logged while the job runs; the short per-object data jobs and the
# small dataset steps spool theirs instead (tracking's module doc says why).
LIVE_RULES = {"sets", "train", "evaluate", "report"}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in STAGES:
        print(f"usage: topgrasp {{{','.join(STAGES)}}} [options]   (topgrasp STAGE --help)")
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    # Import only the chosen stage: each job pays for its own dependencies, not all of them.
    module = importlib.import_module(f"topgrasp.{STAGES[argv[0]]}")
    parser = argparse.ArgumentParser(prog=f"topgrasp {argv[0]}", description=module.__doc__)
    parser.add_argument("--config", type=json.loads, default={}, help="stage settings as JSON")
    parser.add_argument("--rule", help="the job's rule: log the job as an MLflow child run")
    parser.add_argument("--wildcards", type=json.loads, default={},
                        help="the job's wildcards as JSON, for its MLflow run")
    if hasattr(module, "write_empty"):
        parser.add_argument("--object-meta", help="the object's meta.json from preprocess")
    module.add_arguments(parser)
    run_stage(module, parser.parse_args(argv[1:]))
    return 0


def run_stage(module, args) -> None:
    from topgrasp import tracking
    from topgrasp.catalog import rejected_reason

    reason = rejected_reason(args.object_meta) if getattr(args, "object_meta", None) else None
    if reason:
        print(f"object rejected in preprocessing ({reason}): writing empty outputs")
    stage = module.write_empty if reason else module.run
    if args.rule is None:  # run by hand: nothing to log
        stage(args)
        return
    with tracking.job_run(args.rule, args.wildcards, args.config,
                          deferred=args.rule not in LIVE_RULES) as job:
        logged = stage(args)
        if job and logged:
            tracking.log(job, logged)


if __name__ == "__main__":
    sys.exit(main())
