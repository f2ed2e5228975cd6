"""A real `mlflow server` on 127.0.0.1 over the store a smoke run wrote: what the README's
`mlflow ui` shows is there, through the REST API."""

import json
import subprocess
import sys
import urllib.parse
import urllib.request
from pathlib import Path

import pytest
from helpers import free_port, wait_until_up


@pytest.fixture(scope="module")
def server(smoke_runs, tmp_path_factory):
    results = smoke_runs[0] / "results"
    port = free_port()
    log = (tmp_path_factory.mktemp("server") / "server.log").open("w")
    process = subprocess.Popen(
        [sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", str(port),
         "--backend-store-uri", f"sqlite:///{results / 'mlflow.db'}", "--workers", "1"],
        stdout=log, stderr=subprocess.STDOUT, cwd=smoke_runs[0])
    url = f"http://127.0.0.1:{port}"
    wait_until_up(f"{url}/health", process, Path(log.name), seconds=120)
    yield url
    process.terminate()
    process.wait(timeout=30)
    log.close()


def get(url, path, **query):
    with urllib.request.urlopen(f"{url}/api/2.0/mlflow/{path}?{urllib.parse.urlencode(query)}",
                                timeout=30) as response:
        return json.load(response)


def post(url, path, body):
    request = urllib.request.Request(f"{url}/api/2.0/mlflow/{path}",
                                     data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(request, timeout=30) as response:
        return json.load(response)


@pytest.mark.slow
def test_runs_metrics_and_artifacts_are_served(server):
    experiment = get(server, "experiments/get-by-name", experiment_name="topgrasp")["experiment"]
    runs = post(server, "runs/search", {"experiment_ids": [experiment["experiment_id"]],
                                        "max_results": 1000})["runs"]

    def tags(run):
        return {t["key"]: t["value"] for t in run["data"].get("tags", [])}

    parents = [r for r in runs if "mlflow.parentRunId" not in tags(r)]
    assert len(parents) == 1 and parents[0]["info"]["status"] == "FINISHED"
    children = {r["info"]["run_name"]: r for r in runs if r is not parents[0]}
    assert {tags(r)["rule"] for r in children.values()} >= {
        "preprocess", "render", "grasps", "simulate", "templates", "catalog", "binarize",
        "split", "sets", "train", "evaluate", "report"}

    ranking = children["train/ranking/small/0/0/0"]  # a group with training data
    metrics = {m["key"] for m in ranking["data"]["metrics"]}
    assert {"cv_top1", "tau", "loss"} <= metrics
    history = get(server, "metrics/get-history", run_id=ranking["info"]["run_id"],
                  metric_key="loss")["metrics"]
    assert len(history) > 1  # the per-step loss curve

    report = children["report"]
    files = get(server, "artifacts/list", run_id=report["info"]["run_id"])["files"]
    assert {"fig6.png", "table5.md"} <= {f["path"] for f in files}
    templates = children["templates/duck"]
    files = get(server, "artifacts/list", run_id=templates["info"]["run_id"])["files"]
    assert [f["path"] for f in files] == ["templates_duck.png"]
