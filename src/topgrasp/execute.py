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
an invalid trial is not a success.

Since a grasp's trials depend on nothing a method decides, each distinct grasp is tried once:
the jobs of a run share a store of outcome counts, one file per object
(`--store results/execution/trials`, TrialStore). A job tries only the grasps the store lacks,
so the methods and references that pick the same grasp cost one execution of it, and a
method whose training changed reruns its own execute job alone, trying only its new picks."""

import fcntl
import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd

from topgrasp import io
from topgrasp.evaluate import score_file_sets
from topgrasp.grasps import Grasp
from topgrasp.hand_urdf import hand_digest
from topgrasp.phases import Phases
from topgrasp.simulate import OUTCOMES, GraspSimulator, Outcome, perturb_pose, perturbations
from topgrasp.stage import HAND_FILES, Input, Output, Stage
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
    "hand": HAND_FILES,
    "out": Output("executions parquet"),
})


def add_arguments(parser) -> None:
    parser.add_argument("--store", type=Path,
                        help="the shared store of executed grasps' outcomes (TrialStore)")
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


def execute_picks(picks: pd.DataFrame, objects: dict, config: dict,
                  store: "TrialStore | None" = None, phases: Phases | None = None
                  ) -> pd.DataFrame:
    """Trial counts per pick (columns PICK_COLUMNS, trials, OUTCOMES..., success_rate), in
    the order of `picks`. `objects`: name -> (urdf, grasps table, seed). Each distinct grasp
    is tried once, with one simulator per object, unless `store` already has it. `phases`:
    the seconds of the store's look-ups (store) and of the trials are added to it."""
    phases = Phases() if phases is None else phases
    trials = int(config["execution"]["trials"])
    picks = picks.reset_index(drop=True)
    counts = np.zeros((len(picks), len(OUTCOMES)), dtype=np.int64)
    names = sorted(picks["object"].unique())
    for name in (store.in_turn(names) if store else names):
        urdf, grasps, seed = objects[name]
        rows = picks.index[picks["object"] == name]
        ids = picks.loc[rows, "grasp_id"].astype(int)
        with phases.timed("store"):
            context = store.context(urdf, grasps, seed, config) if store else ""
            known = store.read(name, context) if store else {}
        missing = sorted(set(ids) - set(known))
        if missing:
            by_id = grasps.set_index("grasp_id")
            with phases.timed("trials"), GraspSimulator(urdf, config) as sim:
                for grasp_id in missing:
                    rng = np.random.default_rng([int(seed), EXECUTION_STREAM, grasp_id])
                    outcomes = perturbed_trials(sim, Grasp.from_row(by_id.loc[grasp_id]), rng,
                                                trials, config)
                    known[grasp_id] = [outcomes.count(outcome) for outcome in OUTCOMES]
            if store:
                with phases.timed("store"):
                    store.write(name, context, known)
                store.tried += len(missing)
        counts[rows] = [known[grasp_id] for grasp_id in ids]
    out = picks[PICK_COLUMNS].assign(trials=trials, **dict(zip(OUTCOMES, counts.T, strict=True)))
    out["success_rate"] = out["success"] / trials
    return out


class TrialStore:
    """The outcome counts of the grasps a run has executed: `folder/{object}.parquet`, a row
    per grasp (context, grasp_id, OUTCOMES...), shared by a run's execute jobs.

    A row counts only under its context: the digest of everything the trials depend on (the
    object's mesh folder, its grasps, its seed, the config's gripper, simulation and
    execution blocks, and the package's code), so a store never answers for a changed hand,
    mesh, setting or simulator. Each object's file is read and written under a lock
    (`{object}.lock`, flock), so two jobs never try one grasp twice, even at once."""

    def __init__(self, folder: Path):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.tried = 0  # the grasps this process executed (the others came from the store)

    def in_turn(self, names: list):
        """Each name of `names` with its object's lock held while the caller works on it; an
        object another job holds is taken later, so two jobs work on different objects
        where they can, and wait only when nothing else is left."""
        pending, wait = list(names), False
        while pending:
            taken = False
            for name in list(pending):
                with open(self.folder / f"{name}.lock", "a") as lock:
                    try:
                        fcntl.flock(lock, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
                    except BlockingIOError:
                        continue
                    try:
                        yield name
                    finally:
                        fcntl.flock(lock, fcntl.LOCK_UN)
                pending.remove(name)
                taken, wait = True, False
            wait = not taken

    @staticmethod
    def context(urdf, grasps: pd.DataFrame, seed: int, config: dict) -> str:
        digest = hashlib.sha256()
        folder = Path(urdf).parent
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                digest.update(path.relative_to(folder).as_posix().encode())
                digest.update(path.read_bytes())
        digest.update(pd.util.hash_pandas_object(grasps, index=False).to_numpy().tobytes())
        blocks = {key: config[key] for key in ("gripper", "simulation", "execution")}
        digest.update(json.dumps([int(seed), blocks], sort_keys=True).encode())
        digest.update(hand_digest(config["gripper"]).encode())
        digest.update(code_digest().encode())
        return digest.hexdigest()

    def read(self, name: str, context: str) -> dict:
        """{grasp id: [count per OUTCOMES]} of `name` under `context`."""
        path = self.folder / f"{name}.parquet"
        if not path.exists():
            return {}
        rows = pd.read_parquet(path)
        rows = rows[rows["context"] == context]
        return dict(zip(rows["grasp_id"].tolist(), rows[list(OUTCOMES)].to_numpy().tolist(),
                        strict=True))

    def write(self, name: str, context: str, known: dict) -> None:
        """`known` as the object's rows (rows of other contexts are dropped: stale)."""
        ids = sorted(known)
        table = pd.DataFrame([known[grasp_id] for grasp_id in ids], columns=list(OUTCOMES),
                             dtype=np.int64)
        table.insert(0, "grasp_id", np.asarray(ids, dtype=np.int64))
        table.insert(0, "context", context)
        io.write_parquet(self.folder / f"{name}.parquet", table)


def code_digest() -> str:
    """The digest of the package's source: a changed simulator invalidates every store."""
    digest = hashlib.sha256()
    package = Path(__file__).parent
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def perturbed_trials(sim: GraspSimulator, grasp: Grasp, rng: np.random.Generator, trials: int,
                     config: dict) -> list[Outcome]:
    """The outcomes of `trials` attempts at the hand pose `grasp`, each perturbed by
    simulate's noise drawn from `rng`."""
    offsets, rotvecs, friction = (d[0] for d in perturbations(1, config, rng, per_grasp=trials))
    return [sim.trial(perturb_pose(grasp, offset, rotvec), float(scale))[0]
            for offset, rotvec, scale in zip(offsets, rotvecs, friction, strict=True)]


def executions(picks: pd.DataFrame, objects: dict, config: dict, store=None, phases=None,
               **keys) -> pd.DataFrame:
    """execute_picks of `picks`, with the job's keys (method, group, standoff, fold, seed) as
    columns (COLUMNS)."""
    return execute_picks(picks, objects, config, store, phases).assign(**keys)[COLUMNS]


def read_objects(args) -> dict:
    """name -> (urdf, grasps table, seed) of the objects on the command line (each named by
    its mesh folder)."""
    listed = zip(args.meshes, args.grasps, args.seeds, strict=True)
    return {Path(mesh).name: (f"{mesh}/object.urdf", pd.read_parquet(grasps), seed)
            for mesh, grasps, seed in listed}


def run(args) -> Logged:
    if (args.scores is None) == (args.test_index is None):
        raise SystemExit("topgrasp execute: give one of --scores and --test-index")
    phases = Phases()
    with phases.timed("objects"):
        objects = read_objects(args)
    store = TrialStore(args.store) if args.store else None
    keys = {"group": args.group, "standoff": args.standoff, "fold": args.fold}
    if args.scores:
        table = executions(method_picks(pd.read_parquet(args.scores)), objects, args.config,
                           store, phases, method=args.method, seed=args.seed, **keys)
    else:
        index = pd.read_parquet(args.test_index)
        seeds = {name: seed for name, (_, _, seed) in objects.items()}
        table = pd.concat([executions(picks, objects, args.config, store, phases, method=name,
                                      seed=-1, **keys)
                           for name, picks in reference_picks(index, args.standoff,
                                                              seeds).items()],
                          ignore_index=True)
    io.write_parquet(args.out, table)
    tried = {}
    if store:
        tried = {"tried": store.tried}
        print(f"{len(table)} picks, {store.tried} grasps executed here, the others stored")
    print(phases.line())  # where the job's time went: benchmarks/scale_model.py reads it
    return Logged(metrics={"picks": len(table), **tried, **success_metrics(table, args)})


def success_metrics(table: pd.DataFrame, args) -> dict:
    """Trials and each method's mean success rate, printed and as a job's metrics."""
    metrics = {"trials": int(table["trials"].sum())}
    for method, mine in table.groupby("method", sort=True):
        metrics[f"success_rate/{method}"] = mine["success_rate"].mean()
        print(f"{method} {args.group} stand-off {args.standoff}: {len(mine)} picks, "
              f"success rate {mine['success_rate'].mean():.3f}")
    return metrics
