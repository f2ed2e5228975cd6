"""The execute stage: the grasp a method picks in each test set, tried again in physics.

The paper scores a pick by its label; a robot needs the executed grasp to hold. For one
training job, every test set's top-ranked grasp (as the evaluate stage ranks it, with the
job's τ saying whether the method was confident, `predicted`) is tried `execution.trials`
times with simulate's hand, protocol and outcome codes. The references of a (group, stand-off)
run the same way: the set's best grasp by label (`oracle`: highest p, the first on ties) and a
uniformly random grasp of the set (`random`).

Every execution trial is a fresh, perturbed one (position, orientation and friction drawn as
in simulate). The draws come from SeedSequence([object seed, EXECUTION_STREAM, grasp id]),
never from the labels' stream (the object seed alone): so the same grasp meets the same
trials whichever method picks it, and differences between methods are paired (common random
numbers; topgrasp.streams lists every stream). Success rate of a pick = successes / trials;
an invalid trial is not a success."""

from pathlib import Path

import numpy as np
import pandas as pd

from topgrasp import io
from topgrasp.evaluate import score_file_sets
from topgrasp.grasps import Grasp
from topgrasp.simulate import OUTCOMES, GraspSimulator, Outcome, perturb_pose, perturbations
from topgrasp.stage import Input, Output, Stage
from topgrasp.streams import EXECUTION_STREAM, RANDOM_PICK_STREAM
from topgrasp.tracking import Logged

REFERENCES = ("oracle", "random")
PICK_COLUMNS = ["set", "object", "grasp_id", "predicted"]
COLUMNS = ["method", "group", "standoff", "fold", "seed", "set", "object", "grasp_id",
           "predicted", "trials", *OUTCOMES, "success_rate"]


# Either --scores (the execute rule) or --test-index (execute_references).
STAGE = Stage({
    "scores": Input("one training job's kept scores: execute its picks", optional=True),
    "test_index": Input("a group's test index (of the fold): execute the references",
                        optional=True),
    "meshes": Input("the mesh folders (results/meshes/{object}) of the group's objects",
                    many=True, optional=True),
    "grasps": Input("their grasps parquet files", many=True, optional=True),
    "out": Output("executions parquet"),
})


def add_arguments(parser) -> None:
    parser.add_argument("--method", help="the job's method (with --scores)")
    parser.add_argument("--seed", type=int, default=-1, help="the job's seed (with --scores)")
    parser.add_argument("--group", required=True)
    parser.add_argument("--standoff", type=int, choices=(0, 1), required=True)
    parser.add_argument("--fold", type=int, default=0, help="the fold of split.folds")
    parser.add_argument("--seeds", type=int, nargs="*", default=[], help="their own seeds")


def method_picks(scores: pd.DataFrame) -> pd.DataFrame:
    """Each test set's top-ranked grasp of one job's kept scores and whether its score
    exceeds the job's τ (columns PICK_COLUMNS)."""
    sets = score_file_sets(scores, max_k=1)
    if len(sets) == 0:
        return pd.DataFrame(columns=PICK_COLUMNS)
    test = sets[sets["split"] == "test"]
    return pd.DataFrame({"set": test["set"], "object": test["object"],
                         "grasp_id": test["top_grasp"],
                         "predicted": test["predicted_positive"]})[PICK_COLUMNS]


def reference_picks(index: pd.DataFrame, standoff: int, seeds: dict) -> dict:
    """{"oracle": picks, "random": picks} of a group's test index at one stand-off. The oracle
    takes the set's highest p (NaN counts as 0, the first row on ties); the random pick is
    drawn from the object's seed and the set's view, so it does not depend on other sets."""
    if len(index) == 0:  # a group without test objects (its index lacks the grasp ids)
        return {name: pd.DataFrame(columns=PICK_COLUMNS) for name in REFERENCES}
    rows = index.rename(columns={f"grasp_id_{standoff}": "grasp_id", f"p{standoff}": "p"})
    rows = rows.assign(p=rows["p"].fillna(0.0), order=np.arange(len(rows)))
    picks = {}
    best = rows.sort_values(["set", "p", "order"], ascending=[True, False, True], kind="stable")
    picks["oracle"] = best.drop_duplicates("set")
    chosen = []
    for _, members in rows.groupby("set", sort=True):
        first = members.iloc[0]
        rng = np.random.default_rng([seeds[first["object"]], RANDOM_PICK_STREAM, first["view"]])
        chosen.append(members.iloc[rng.integers(len(members))])
    picks["random"] = pd.DataFrame(chosen, columns=rows.columns)
    return {name: pick.assign(predicted=np.nan)[PICK_COLUMNS].sort_values("set")
            for name, pick in picks.items()}


def execute_picks(picks: pd.DataFrame, objects: dict, config: dict) -> pd.DataFrame:
    """Trial counts per pick (columns PICK_COLUMNS, trials, OUTCOMES..., success_rate), in
    the order of `picks`. `objects`: name -> (urdf, grasps table, seed);
    one simulator per object, for all its picks."""
    trials = int(config["execution"]["trials"])
    picks = picks.reset_index(drop=True)
    counts = {outcome: np.zeros(len(picks), dtype=np.int64) for outcome in OUTCOMES}
    for name, mine in picks.groupby("object", sort=True):
        urdf, grasps, seed = objects[name]
        by_id = grasps.set_index("grasp_id")
        with GraspSimulator(urdf, config) as sim:
            for row, grasp_id in zip(mine.index, mine["grasp_id"], strict=True):
                grasp = by_id.loc[int(grasp_id)]
                rng = np.random.default_rng([int(seed), EXECUTION_STREAM, int(grasp_id)])
                for outcome in perturbed_trials(sim, Grasp.from_row(grasp), rng, trials,
                                                config):
                    counts[outcome][row] += 1
    out = picks[PICK_COLUMNS].assign(trials=trials, **counts)
    out["success_rate"] = out["success"] / trials
    return out


def perturbed_trials(sim: GraspSimulator, grasp: Grasp, rng: np.random.Generator, trials: int,
                     config: dict) -> list[Outcome]:
    """The outcomes of `trials` attempts at the hand pose `grasp`, each perturbed by
    simulate's noise drawn from `rng`."""
    offsets, rotvecs, friction = (d[0] for d in perturbations(1, config, rng, per_grasp=trials))
    return [sim.trial(perturb_pose(grasp, offset, rotvec), float(scale))[0]
            for offset, rotvec, scale in zip(offsets, rotvecs, friction, strict=True)]


def executions(picks: pd.DataFrame, objects: dict, config: dict, **keys) -> pd.DataFrame:
    """execute_picks of `picks`, with the job's keys (method, group, standoff, fold, seed) as
    columns (COLUMNS)."""
    return execute_picks(picks, objects, config).assign(**keys)[COLUMNS]


def read_objects(args) -> dict:
    """name -> (urdf, grasps table, seed) of the objects on the command line (each named by
    its mesh folder)."""
    listed = zip(args.meshes, args.grasps, args.seeds, strict=True)
    return {Path(mesh).name: (f"{mesh}/object.urdf", pd.read_parquet(grasps), seed)
            for mesh, grasps, seed in listed}


def run(args) -> Logged:
    if (args.scores is None) == (args.test_index is None):
        raise SystemExit("topgrasp execute: give one of --scores and --test-index")
    objects = read_objects(args)
    keys = {"group": args.group, "standoff": args.standoff, "fold": args.fold}
    if args.scores:
        table = executions(method_picks(pd.read_parquet(args.scores)), objects, args.config,
                           method=args.method, seed=args.seed, **keys)
    else:
        index = pd.read_parquet(args.test_index)
        seeds = {name: seed for name, (_, _, seed) in objects.items()}
        table = pd.concat([executions(picks, objects, args.config, method=name, seed=-1,
                                      **keys)
                           for name, picks in reference_picks(index, args.standoff,
                                                              seeds).items()],
                          ignore_index=True)
    io.write_parquet(args.out, table)
    return Logged(metrics={"picks": len(table), **success_metrics(table, args)})


def success_metrics(table: pd.DataFrame, args) -> dict:
    """Trials and each method's mean success rate, printed and as a job's metrics."""
    metrics = {"trials": int(table["trials"].sum())}
    for method, mine in table.groupby("method", sort=True):
        metrics[f"success_rate/{method}"] = mine["success_rate"].mean()
        print(f"{method} {args.group} stand-off {args.standoff}: {len(mine)} picks, "
              f"success rate {mine['success_rate'].mean():.3f}")
    return metrics
