"""Rules and stages agree (topgrasp.stage): every job of the DAG parses with its stage's own
parser, the files its stage declares and nothing else; a stage that reads a config block its
rule did not pass fails, naming both."""

import contextlib
import io
import json
import shlex

import pytest
import yaml
from helpers import ROOT, snakemake, write_box, write_config

from topgrasp import cli
from topgrasp.stage import MissingConfigBlock, artifacts


@pytest.fixture(scope="module")
def jobs(tmp_path_factory):
    """(rule, stage module, parsed args) of every job of a dry run: the smoke config, both
    stand-offs, a user mesh folder, so that preprocess also gets a mesh file (--path), and a
    transfer set."""
    tmp = tmp_path_factory.mktemp("dag")
    for folder, name in (("meshes", "brick.obj"), ("elsewhere", "tile.obj")):
        (tmp / folder).mkdir()
        write_box(tmp / folder / name, [0.05, 0.1, 0.04])
    training = yaml.safe_load((ROOT / "config" / "smoke.yaml").read_text())["training"]
    config = write_config(tmp / "config.yaml", mesh_dir=str(tmp / "meshes"),
                          training={**training, "standoffs": [0, 1]},
                          transfer={"mesh_dir": str(tmp / "elsewhere")})
    out = snakemake(tmp / "run", "-n", "--printshellcmds", configfile=config).stdout
    parsed = []
    for line in out.splitlines():
        if line.startswith("Shell command: topgrasp "):
            argv = shlex.split(line.removeprefix("Shell command: topgrasp "))
            argv = argv[:argv.index(">")]  # the log's redirection
            error = io.StringIO()
            try:
                with contextlib.redirect_stderr(error):
                    module, args = cli.parse(argv)
            except SystemExit:
                rule = argv[argv.index("--rule") + 1]
                why = error.getvalue().splitlines()[-1]  # argparse's last line
                pytest.fail(f"rule {rule} and its stage disagree: {why}")
            parsed.append((args.rule, module, args))
    return parsed


def test_every_job_names_exactly_its_stage_files(jobs):
    rules = {rule for rule, _, _ in jobs}
    assert rules == {"preprocess", "catalog", "render", "grasps", "simulate", "templates",
                     "binarize", "split", "sets", "train", "evaluate", "execute",
                     "execute_references", "closed_loop", "report", "transfer_catalog",
                     "transfer_binarize", "transfer_dataset", "transfer_scores",
                     "transfer_execute", "transfer_closed_loop", "transfer_report"}
    assert any(args.path for rule, _, args in jobs if rule == "preprocess")


def test_live_logging_is_the_stages_own(jobs):
    live = {rule for rule, module, args in jobs if cli.declared(module, args).live}
    assert live == {"sets", "train", "evaluate", "report"}


def test_the_report_logs_its_tables_and_figures(jobs):
    (args,) = [args for rule, _, args in jobs if rule == "report"]
    module = cli.importlib.import_module("topgrasp.report")
    logged = {path.removeprefix("results/") for path in artifacts(module.STAGE.files, args)}
    assert logged == {
        *(f"{table}.{ext}" for table in ("table5", "table5_standoff1")
          for ext in ("csv", "md", "png")),
        "table5_intervals.png", "metrics_table.csv", "metrics_table.md", "methods_table.csv",
        "methods_table.md", "protocols.csv", "protocols.md", "fig6.png",
        "execution_table.csv", "execution_table.md", "execution_intervals.png",
        "closed_loop_table.csv", "closed_loop_table.md", "peers.csv", "peers.md", "summary.md"}


def test_a_config_block_the_rule_did_not_pass_names_stage_and_block(tmp_path, config):
    folder = tmp_path / "ball"
    write_box(tmp_path / "ball.obj", [0.04, 0.04, 0.04])
    folder.mkdir()
    (tmp_path / "ball.obj").rename(folder / "mesh.obj")
    passed = {"seed": 0, "mesh": config["mesh"]}  # not `grasps`, which the stage reads
    with pytest.raises(MissingConfigBlock) as error:
        cli.main(["grasps", "--config", json.dumps(passed), "--mesh", str(folder), "--seed",
                  "3", "--out", str(tmp_path / "grasps.parquet")])
    assert str(error.value) == (
        "stage grasps read config block 'grasps', which its rule did not pass (it passed: "
        "mesh, seed); add it to the rule's stage_config(...) in workflow/rules/")
    _, args = cli.parse(["dataset", "split", "--catalog", "c.csv", "--labels", "l.parquet",
                         "--out", "s.csv"])
    with pytest.raises(MissingConfigBlock, match="stage dataset split read config block "
                                                 "'split'.*it passed: nothing"):
        args.config["split"]
