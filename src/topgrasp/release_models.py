"""The run's final models in its release (`topgrasp release models`, the `release_models`
rule; docs/release.md): each model file of results/models/ copied byte for byte into
{release}/models/, the file `topgrasp predict --model` loads, with a model card
({file}.md) written from files only: the release it was trained on and the digest of its
training arrays, its Table 5 row (results/evaluation/summary.csv) and closed-loop success
(results/closed_loop.csv) with their intervals, its intended use and limits, the licences.
models/models.csv lists them; manifest.json and checksums.sha256 are rewritten to cover them,
so `topgrasp release verify` checks them with the rest."""

import json
import os
import shutil
from pathlib import Path

import pandas as pd

from topgrasp import io, methods, model_archive, release_data, release_meta, tracking
from topgrasp.comparisons import TOO_FEW
from topgrasp.dataset import fold_parts, parts
from topgrasp.stage import Input, Output, Stage
from topgrasp.tables import execution_summary

STEP = Stage(help="add the run's final models, each with a model card, to a release", files={
    "release": Input("the release's checksums.sha256 (the `release` rule's): its folder "
                     "gets models/"),
    "models": Input("the final model files, results/models/{method}/{group}_standoff{k}"
                    "_fold{f}_seed{s}.model", many=True),
    "arrays": Input("the sets' template arrays, as the `release` rule's (the training "
                    "data's digest)", many=True),
    "indexes": Input("their indexes, in the same order", many=True),
    "summary": Input("results/evaluation/summary.csv (Table 5's rows)"),
    "closed_loop": Input("results/closed_loop.csv (every closed-loop execution)"),
    "index": Output("{release}/models/models.csv: one row per model with its numbers"),
})
CARD_METRICS = (("top1", "summary", "Top-1 (Table 5: the top-ranked hypothesis holds, "
                 "labels)"),
                ("success_rate", "closed_loop", "Closed-loop success (`topgrasp predict` on "
                 "unseen views, the pick executed in physics)"))


def interval(found: dict, key: tuple, confidence: float) -> str:
    row = found.get(key)
    if row is None:
        return "n/a (not in the run's results)"
    counted = (f"{row.objects} test objects; {row.sets} sets, {row.seeds} seed(s), "
               f"{row.folds} fold(s)")
    if pd.isna(row.low):  # below the objects an interval needs (topgrasp.comparisons)
        return f"{row.value:.3f} ({TOO_FEW}: {counted})"
    return (f"{row.value:.3f} [{row.low:.3f}, {row.high:.3f}] ({confidence:.0%} interval "
            f"over {counted})")


def training_data(info: dict, args, release: dict, checksums: dict) -> list[dict]:
    """The parts a model trained on: the release's shard files with their sha256
    (`checksums`: file -> sha256), and the digest its MLflow training run logged as a dataset
    input (tracking.data_input)."""
    folds = args.config["split"]["folds"]
    train, _ = fold_parts(int(info["fold"]), folds)
    files = {part: (array, index) for part, array, index in
             zip(parts(folds), args.arrays, args.indexes, strict=True)}
    found = []
    for part in train:
        array, index = files[(info["group"], part)]
        shard = next((s for s in release["shards"]
                      if (s["group"], s["split"]) == (info["group"], part)), None)
        logged = tracking.data_input(Path(index).stem, [array, index], "training")
        found.append({"part": part, "digest": logged["digest"], "name": logged["name"],
                      "shard": shard, "sha256": shard and {
                          key: checksums[shard[key]] for key in ("hypotheses", "templates")}})
    return found


def card(file: str, info: dict, trained: list, release: dict, evaluated: dict,
         args) -> str:
    """A model card's Markdown, from the model file's info and the run's files."""
    method = methods.registry().get(info["method"])
    label = method.label if method else info["method"]
    shape = " × ".join(map(str, [3, *info["template_shape"]]))
    confidence = args.config["evaluation"]["confidence"]
    key = (info["group"], int(info["standoff"]), info["method"])
    rows = [(f"`{p['shard']['templates']}`, `{p['shard']['hypotheses']}`",
             p["shard"]["rows"], f"`{p['sha256']['templates']}`, `{p['sha256']['hypotheses']}`",
             f"{p['name']} `{p['digest']}`") if p["shard"] else
            (f"{info['group']} {p['part']} (no shard: no rows)", 0, "", "")
            for p in trained]
    data_rows = "\n".join("| " + " | ".join(map(str, row)) + " |" for row in rows)
    results = "\n".join(f"- **{text}**: {interval(evaluated[source], (*key, metric), confidence)}"
                        for metric, source, text in CARD_METRICS)
    project = release_meta.project_licence()
    gripper, trials = args.config["gripper"], args.config["simulation"]["trials"]
    opening, fingers = gripper["max_opening"] * 100, gripper["finger_length"] * 100
    return f"""# {label}: {info['group']} objects, stand-off {info['standoff']}

`models/{file}` of the release {release['name']} (version {release['version']},
config hash {release['config_hash']}): a grasp-ranking model trained by topgrasp (a
reproduction of Kappler, Schaal, Bohg, ICRA 2016) with the method `{info['method']}`, fold
{info['fold']}, seed {info['seed']}. It scores the local shape templates ({shape}) of a
parallel-jaw grasp's hypotheses; the best-scoring one is the grasp, predicted to hold where
its score passes τ = {info['tau']:.4g}.

```bash
topgrasp predict --model models/{file} --cloud object.ply --viewpoint X Y Z
```

## Trained on

The {info['group']} objects of the release's training part(s), the templates of stand-off
{info['standoff']}; the digest is the one the training run logged in MLflow as its dataset
input (sha256 of the array's and index's bytes, its first 16 digits):

| release files | rows | sha256 | MLflow dataset input |
|---|---|---|---|
{data_rows}

## Results of the run

{results}

The Table 5 row is the method's on the group and stand-off (results/evaluation/summary.csv);
the closed-loop success is results/closed_loop.csv's, summarised as the run's closed-loop
table. Both are means over the run's seeds and folds, not this file's alone.

## Intended use and limits

Ranking grasps of one object seen by a depth camera: input a segmented point cloud of the
object alone, in metres, with the camera position in the cloud's frame (`topgrasp
predict`). Its labels were simulated (pybullet, {trials} trials a grasp), not measured on
a robot; its hand is the config's parallel jaw ({opening:.1f} cm opening, {fingers:.1f} cm
fingers): another hand, a cloud in millimetres, several objects in one cloud or objects
unlike the {info['group']} group's (the release's catalog.csv) are outside what it was
trained and tested on. The results above are over few test objects: read the intervals.

## Licence

The code that made and loads it (topgrasp): {project or 'the package states no licence'}.
The data it was trained on: {release_meta.data_licence(args.config['release']['license'])}
(the release's README.md, "Licences", names the licence of each mesh source).
"""


def add_models(args) -> tracking.Logged:
    checksums = Path(args.release)
    folder = checksums.parent
    if checksums.name != release_data.CHECKSUMS or not (folder / release_data.MANIFEST).is_file():
        raise SystemExit(f"--release must name a release's {release_data.CHECKSUMS} "
                         f"beside its {release_data.MANIFEST}: {args.release}")
    if Path(args.index) != folder / "models" / "models.csv":
        raise SystemExit(f"--index must be the release's models/models.csv "
                         f"({folder / 'models' / 'models.csv'}): {args.index}")
    release = release_data.read_manifest(folder)
    sums = dict(line.split("  ", 1)[::-1] for line in checksums.read_text().splitlines())
    settings = args.config["evaluation"]
    closed = execution_summary(pd.read_csv(args.closed_loop), settings, args.config["seed"])
    evaluated = {source: {(r.group, r.standoff, r.method, r.metric): r for r in table.itertuples()}
                 for source, table in (("summary", io.read_csv(args.summary)),
                                       ("closed_loop", closed))}
    # Written beside the release, then moved in: a failed job leaves the release as it was.
    out = folder.with_name(f".{folder.name}.models.partial")
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir()
    listed = []
    for path in map(Path, args.models):
        if path.stat().st_size == 0:  # its group had no training data: no model
            print(f"{path}: no model (its group had no training data), left out")
            continue
        _, info = model_archive.load(path)
        file = f"{info['method']}-{path.name}"
        shutil.copyfile(path, out / file)
        trained = training_data(info, args, release, sums)
        io.write_text(out / f"{file}.md", card(file, info, trained, release, evaluated, args))
        own = evaluated["summary"].get((info["group"], int(info["standoff"]), info["method"],
                                        "top1"))
        success = evaluated["closed_loop"].get((info["group"], int(info["standoff"]),
                                                info["method"], "success_rate"))
        listed.append({"file": f"models/{file}", "card": f"models/{file}.md",
                       **{k: info[k] for k in ("method", "group", "standoff", "fold", "seed")},
                       "tau": info["tau"],
                       "top1": own.value if own else None, "top1_low": own.low if own else None,
                       "top1_high": own.high if own else None,
                       "closed_loop": success.value if success else None,
                       "closed_loop_low": success.low if success else None,
                       "closed_loop_high": success.high if success else None,
                       "trained_on": ";".join(p["digest"] for p in trained)})
    pd.DataFrame(listed).to_csv(out / "models.csv", index=False)
    shutil.rmtree(folder / "models", ignore_errors=True)
    os.replace(out, folder / "models")
    manifest = {**release, "models": [{k: m[k] for k in ("file", "card", "method", "group",
                                                         "standoff", "fold", "seed")}
                                      for m in listed]}
    manifest["files"] = {name: {"bytes": (folder / name).stat().st_size}
                         for name in release_data.files_in(folder) if name != release_data.MANIFEST}
    (folder / release_data.MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
    release_data.write_checksums(folder)
    # models.csv is the rule's output and checksums.sha256 its input: written after it, the
    # output would look older than its input to Snakemake's mtime check (a rerun each time).
    os.utime(args.index)
    print(f"{folder}: {len(listed)} model(s) with their cards")
    return tracking.Logged(params={"release": folder.name}, metrics={"models": len(listed)})
