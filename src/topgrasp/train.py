"""Training and top-1 evaluation of one (method, group, stand-off, seed).

Methods: `forest` (probe forest, topgrasp.forest), `cnn` (the paper's CNN baseline trained
for classification with binary cross-entropy) and `ranking` (the same CNN trained with the
top-1 ranking loss, Eq. 7, and its sampler, topgrasp.ranking). Every method gets its
threshold τ the same way: cross-validation by object on the training objects only (each fold's
held-out scores come from a model trained on the other folds, τ maximizes their top-1). Then
the model is trained on all training objects and evaluated on the test objects."""

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from topgrasp import io, model_file, tracking
from topgrasp.evaluate import choose_threshold, object_folds, top1_accuracy

METHODS = ("forest", "cnn", "ranking")


class Split:
    """One (group, split) of the training input for one stand-off: templates (memory-mapped
    float16), set ids 0..S-1, labels ±1 and objects, row for row."""

    def __init__(self, data_dir: Path, group: str, split: str, standoff: int):
        self.x = np.load(data_dir / f"{group}_{split}.npy", mmap_mode="r")
        index = pd.read_parquet(data_dir / f"{group}_{split}.parquet")
        self.objects = index["object"].to_numpy() if len(index) else np.zeros(0, object)
        self.set_id = pd.factorize(index["set"])[0] if len(index) else np.zeros(0, int)
        self.y = index[f"y{standoff}"].to_numpy().astype(np.int64) if len(index) else np.zeros(0)

    def __len__(self) -> int:
        return len(self.y)

    def subset(self, rows: np.ndarray) -> "Split":
        """The hypotheses `rows` (in order), their templates read into memory."""
        part = object.__new__(Split)
        rows = np.sort(rows)
        part.x = self.x[rows]
        part.objects, part.y = self.objects[rows], self.y[rows]
        part.set_id = pd.factorize(self.set_id[rows])[0]
        return part


def fit(method: str, data: Split, config: dict, seed: int, device, log=None):
    """Train `method` on `data`; returns (model, score function x -> scores, history)."""
    training = config["training"]
    if method == "forest":
        from topgrasp.forest import ProbeForest

        settings = training["forest"]
        forest = ProbeForest(data.x.shape[-1], settings["probes"], settings["trees"],
                             settings["max_depth"], settings["min_samples_leaf"], seed)
        forest.fit(np.asarray(data.x), data.y)
        return forest, forest.score, {}
    import torch

    from topgrasp import models, ranking

    torch.manual_seed(seed)  # the initial weights are part of what the seed fixes
    net = models.GraspCNN(size=data.x.shape[-1], **training["cnn"])
    if method == "cnn":
        settings = training["classifier"]
        history = ranking.train_classifier(
            net, data.x, data.y, steps=settings["steps"], batch_size=settings["batch_size"],
            lr=settings["lr"], weight_decay=settings["weight_decay"], seed=seed, device=device,
            log=log)
    else:
        settings = training["ranking"]
        history = ranking.train_ranking(
            net, data.x, data.set_id, data.y, steps=settings["steps"],
            batch_size=settings["batch_size"], lr=settings["lr"],
            weight_decay=settings["weight_decay"], offset=settings["offset"],
            rate=settings["rate"], seed=seed, device=device, sampler=settings["sampler"],
            log=log)
    return net, lambda x: ranking.predict(net, x, device), history


def cross_validated_threshold(method, data: Split, config, seed, device) -> tuple[float, float]:
    """τ from out-of-fold scores (folds by object), and the top-1 those scores reach at τ."""
    folds = min(config["training"]["cv_folds"], len(np.unique(data.objects)))
    if folds < 2:  # one training object: τ from its own (in-sample) scores
        _, score, _ = fit(method, data, config, seed, device)
        scores = score(data.x)
    else:
        fold = object_folds(data.objects, folds, seed)
        scores = np.zeros(len(data))
        for k in range(folds):
            held_out = np.flatnonzero(fold == k)
            _, score, _ = fit(method, data.subset(np.flatnonzero(fold != k)), config, seed,
                              device)
            scores[held_out] = score(np.asarray(data.x[held_out]))
    tau = choose_threshold(scores, data.set_id, data.y)
    return tau, top1_accuracy(scores, data.set_id, data.y, tau)


def evaluate(method, group, standoff, seed, data_dir: Path, config, device, run=None) -> dict:
    """Everything one training job reports: τ, top-1 on test (and train), sizes, timings."""
    train, test = (Split(data_dir, group, s, standoff) for s in ("train", "test"))
    result = {"method": method, "group": group, "standoff": standoff, "seed": seed,
              "train_hypotheses": len(train), "test_hypotheses": len(test),
              "train_sets": int(len(np.unique(train.set_id))),
              "test_sets": int(len(np.unique(test.set_id))),
              "test_data_ratio": float(np.mean(test.y > 0)) if len(test) else float("nan"),
              "template_shape": list(train.x.shape[2:])}
    if len(train) == 0 or len(test) == 0 or not (train.y > 0).any():
        return {**result, "tau": float("nan"), "top1": float("nan"), "cv_top1": float("nan"),
                "train_top1": float("nan"), "model": None, "history": {}}
    start = time.perf_counter()
    tau, cv_top1 = cross_validated_threshold(method, train, config, seed, device)

    def log(step, metrics):
        if run:
            run.metrics(metrics, step=step)

    model, score, history = fit(method, train, config, seed, device, log=log)
    return {**result, "tau": tau, "cv_top1": cv_top1,
            "top1": top1_accuracy(score(np.asarray(test.x)), test.set_id, test.y, tau),
            "train_top1": top1_accuracy(score(np.asarray(train.x)), train.set_id, train.y, tau),
            "seconds": time.perf_counter() - start, "model": model, "history": history}


def add_arguments(parser) -> None:
    parser.add_argument("--method", choices=METHODS, required=True)
    parser.add_argument("--group", required=True)
    parser.add_argument("--standoff", type=int, choices=(0, 1), required=True)
    parser.add_argument("--seed", type=int, required=True)
    parser.add_argument("--data", required=True, help="results/dataset")
    parser.add_argument("--model", required=True, help="model file to write")
    parser.add_argument("--metrics", required=True, help="metrics JSON to write")
    parser.add_argument("--threads", type=int, default=1)


# Settings that made a model's training data: topgrasp predict extracts templates with them.
DATA_SETTINGS = ("camera", "views", "grasps", "templates", "sets")


def model_info(result: dict, config: dict) -> dict:
    """What a model file says about its model (topgrasp.model_file)."""
    keys = ("method", "group", "standoff", "seed", "tau", "template_shape")
    return {**{key: result[key] for key in keys},
            "settings": {**{key: config[key] for key in DATA_SETTINGS},
                         "cnn": config["training"].get("cnn")}}  # None for the forest


def run(args) -> None:
    device = None
    if args.method != "forest":
        import torch

        from topgrasp import models

        torch.set_num_threads(args.threads)  # the rule's `threads`: jobs share the machine
        device = models.pick_device(args.config["training"]["device"])
    wildcards = {"method": args.method, "group": args.group, "standoff": args.standoff,
                 "seed": args.seed}
    with tracking.job_run("train", wildcards, args.config) as run:
        if run:
            run.params({**wildcards, "device": str(device),
                        "settings": json.dumps(args.config["training"], sort_keys=True)})
        result = evaluate(args.method, args.group, args.standoff, args.seed, Path(args.data),
                          args.config, device, run)
        model, history = result.pop("model"), result.pop("history")
        model_file.save(model, args.model, model_info(result, args.config))
        io.write_npz(Path(args.metrics).with_suffix(".npz"),
                     **{k: np.asarray(v) for k, v in history.items()})
        io.write_json(args.metrics, result)
        if run:
            run.metrics({k: v for k, v in result.items()
                         if isinstance(v, float | int) and not isinstance(v, bool)
                         and np.isfinite(v)})
            run.artifact(args.metrics)
            if model is not None:
                example = np.zeros((1, 3, *result["template_shape"]), np.float32)
                tracking.log_model(run, model, example)
    print(json.dumps(result, indent=2))
