"""Physics labels: each grasp tried K times with a free-floating parallel-jaw hand in pybullet.

The hand (topgrasp/data/gripper.urdf) is moved, as in VGN (Breyer et al. 2020), through a fixed
constraint whose target pose is changed with a force limit. One trial, in the object frame with
the object floating free at the origin and gravity off:

1. the open hand is placed on the approach axis with its fingertips `pregrasp_clearance` outside
   the grasp's contact point; if it intersects the object there: "collision";
2. it is swept kinematically along the approach to the grasp pose (conservative advancement with
   getClosestPoints, no physics steps); a finger touching the object on the way is a
   "collision", the palm touching it stops the sweep there;
3. the fingers close with a force limit; unless both touch the object: "no_contact";
4. gravity is turned on, the hand is lifted and shaken; the object must end between both
   fingers ("success"), else "slipped";
5. a non-finite pose or a runaway object speed at any check is "invalid", never a success.

K trials per grasp: the first at the grasp pose, the others with the pose perturbed and the
object's friction scaled at random. p = successes / valid trials (NaN when none is valid).
The random stream comes from the object's own seed (topgrasp.sources.object_seed), so an
object's labels do not depend on which other objects are in the run."""

import math
import sys
import tempfile
import xml.etree.ElementTree as ElementTree
from importlib import resources
from pathlib import Path

import numpy as np
import pandas as pd
import pybullet as p
from tqdm import tqdm

from topgrasp import io
from topgrasp.stage import MESH_FOLDER, Input, Output, Stage
from topgrasp.tracking import Logged

OUTCOMES = ("collision", "no_contact", "slipped", "success", "invalid")
LABEL_COLUMNS = ("grasp_id", "trials", "valid", *OUTCOMES, "p")

GRIPPER_URDF = resources.files("topgrasp") / "data" / "gripper.urdf"
FINGERS = (0, 1)  # joint (= link) indices of the right and left finger in gripper.urdf
MAX_SWEEPS = 50  # getClosestPoints queries per approach sweep


STAGE = Stage({"mesh": MESH_FOLDER, "grasps": Input("grasps parquet"),
               "out": Output("robustness parquet")})


def add_arguments(parser) -> None:
    parser.add_argument("--object", required=True, help="object name (for the log)")
    parser.add_argument("--seed", type=int, required=True, help="the object's own seed")


def run(args) -> Logged:
    return _simulate(args, pd.read_parquet(args.grasps))


def write_empty(args) -> Logged:
    """No grasp, so no trial: the simulator (and the URDF a rejected object lacks) is never
    touched."""
    return _simulate(args, pd.read_parquet(args.grasps).iloc[:0])


def _simulate(args, grasps: pd.DataFrame) -> Logged:
    labels = simulate_grasps(f"{args.mesh}/object.urdf", grasps, args.config,
                             np.random.default_rng(args.seed), args.object)
    io.write_parquet(args.out, labels)
    print(f"{args.object}: {len(labels)} grasps, {int(labels['success'].sum())} successful "
          f"trials of {int(labels['trials'].sum())}, mean p {labels['p'].mean():.3f}")
    return Logged(metrics={"grasps": len(labels), "mean_p": labels["p"].mean(),
                           **{key: labels[key].sum() for key in ("trials", *OUTCOMES)}})


def perturbations(n_grasps: int, config: dict, rng: np.random.Generator,
                  per_grasp: int | None = None):
    """Random draws for trials 1..K-1 of each grasp (or `per_grasp` perturbed trials):
    position offsets (N,K-1,3), rotation vectors (N,K-1,3) and friction factors (N,K-1). All
    drawn up front, so they depend only on the seed and the number of grasps, never on trial
    outcomes."""
    sim = config["simulation"]
    shape = (n_grasps, sim["trials"] - 1 if per_grasp is None else per_grasp)
    offsets = rng.normal(0.0, sim["position_noise"], (*shape, 3))
    rotvecs = rng.normal(0.0, np.radians(sim["angle_noise_deg"]), (*shape, 3))
    low, high = sim["friction_scale"]
    friction = rng.uniform(low, high, shape)
    return offsets, rotvecs, friction


def perturb_pose(pos: np.ndarray, quat: np.ndarray, offset: np.ndarray, rotvec: np.ndarray):
    """(pos + offset, rotation(rotvec) * quat): the rotation turns the hand about its palm
    origin, in the object frame. Quaternions in pybullet's (x, y, z, w) order."""
    angle = np.linalg.norm(rotvec)
    axis = rotvec / angle if angle > 0 else np.zeros(3)
    a = np.append(np.sin(angle / 2) * axis, np.cos(angle / 2))
    b = np.asarray(quat, dtype=float)
    av, aw, bv, bw = a[:3], a[3], b[:3], b[3]
    product = np.append(aw * bv + bw * av + np.cross(av, bv), aw * bw - av @ bv)
    return np.asarray(pos, dtype=float) + offset, product


def trial_poses(pos, quat, offsets, rotvecs, friction):
    """The K trials of one grasp as (pos, quat, friction_scale): the grasp itself, then one
    per row of its perturbations."""
    yield np.asarray(pos, dtype=float), np.asarray(quat, dtype=float), 1.0
    for offset, rotvec, scale in zip(offsets, rotvecs, friction, strict=True):
        yield *perturb_pose(pos, quat, offset, rotvec), float(scale)


def read_pieces(obj_path) -> list[np.ndarray]:
    """The vertices (N,3) of each piece (`o` group) of a V-HACD collision OBJ."""
    pieces = []
    for line in Path(obj_path).read_text().splitlines():
        if line.startswith("o ") or (line.startswith("v ") and not pieces):
            pieces.append([])
        if line.startswith("v "):
            pieces[-1].append(line.split()[1:4])
    return [np.array(piece, dtype=float) for piece in pieces if piece]


def merge_pieces(pieces: list[np.ndarray], limit: int) -> list[np.ndarray]:
    """At most `limit` convex pieces covering `pieces`: while there are more, the two whose
    joint convex hull adds the least volume to theirs are replaced by that hull (its
    vertices). Pieces only grow, so the shape covers the original one."""
    from scipy.spatial import ConvexHull  # only for an object over the limit

    def hull(points):
        h = ConvexHull(points, qhull_options="QJ")  # joggled: flat pieces have a hull too
        return points[np.unique(h.vertices)], h.volume

    pieces = [hull(piece) for piece in pieces]
    added = {}  # (i, j) -> volume the merge of pieces i and j adds, for live pieces
    live = list(range(len(pieces)))

    def merged(i, j):
        return hull(np.concatenate([pieces[i][0], pieces[j][0]]))

    for a, i in enumerate(live):
        for j in live[a + 1:]:
            added[i, j] = merged(i, j)[1] - pieces[i][1] - pieces[j][1]
    while len(live) > limit:
        i, j = min(added, key=added.get)
        pieces.append(merged(i, j))
        live = [k for k in live if k not in (i, j)]
        added = {pair: v for pair, v in added.items() if i not in pair and j not in pair}
        new = len(pieces) - 1
        for k in live:
            added[k, new] = merged(k, new)[1] - pieces[k][1] - pieces[new][1]
        live.append(new)
    return [pieces[k][0] for k in live]


def write_pieces(path, pieces: list[np.ndarray]) -> None:
    """A collision OBJ of convex pieces, one `o` group each (faces: each piece's hull)."""
    from scipy.spatial import ConvexHull

    lines, first = [], 1
    for k, piece in enumerate(pieces):
        lines.append(f"o convex_{k}")
        lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in piece]
        lines += ["f {} {} {}".format(*(face + first))
                  for face in ConvexHull(piece, qhull_options="QJ").simplices]
        first += len(piece)
    Path(path).write_text("\n".join(lines) + "\n")


def bounded_collision(object_urdf, limit: int, folder) -> str:
    """`object_urdf`, or when its collision mesh has more than `limit` convex pieces, a copy
    in `folder` whose collision mesh is merged down to `limit` (merge_pieces). limit 0: no
    bound. Mass, inertia, friction and the visual mesh are the URDF's own."""
    urdf = Path(object_urdf).resolve()
    tree = ElementTree.parse(urdf)
    meshes = tree.findall(".//collision/geometry/mesh")
    if limit <= 0 or len(meshes) != 1:
        return str(urdf)
    source = urdf.parent / meshes[0].get("filename")
    pieces = read_pieces(source)
    if len(pieces) <= limit:
        return str(urdf)
    merged = Path(folder) / f"{source.stem}_{limit}.obj"
    write_pieces(merged, merge_pieces(pieces, limit))
    meshes[0].set("filename", str(merged))
    for mesh in tree.findall(".//visual/geometry/mesh"):
        mesh.set("filename", str(urdf.parent / mesh.get("filename")))
    bounded = Path(folder) / urdf.name
    tree.write(bounded)
    return str(bounded)


class GraspSimulator:
    """One pybullet DIRECT client holding the hand and one object, reused for all its trials.

    The object's collision shape is bounded to `simulation.max_collision_pieces` convex
    pieces (bounded_collision): the solver's work per step grows with the contacts, and an
    object of many small pieces (pybullet_data's lego: 42) touches the fingers with many."""

    def __init__(self, object_urdf, config: dict):
        grip, sim = config["gripper"], config["simulation"]
        self.config = config
        self.dt = float(sim["timestep"])
        self.check = max(int(sim["check_interval"]), 1)
        self.finger_length = float(grip["finger_length"])
        self.open_q = float(grip["max_opening"]) / 2
        self.hand_force = float(grip["hand_force"])
        self.finger_force = float(grip["finger_force"])
        self.closing_speed = float(grip["closing_speed"])
        self.clearance = float(sim["pregrasp_clearance"])
        self.tolerance = float(sim["contact_tolerance"])
        self.close_steps = max(round(sim["close_time"] / self.dt), 1)
        self.settle_speed = float(sim["settle_speed"])
        self.max_speed = float(sim["max_speed"])
        self.gravity = float(sim["gravity"])
        self.gravity_along_approach = sim["gravity_direction"] == "approach"
        self.lift_profile = _lift_profile(sim, self.dt)

        self.client = p.connect(p.DIRECT)
        try:
            self._load(object_urdf, sim)
        except BaseException:
            self.close()  # no client left behind by a bad URDF or setting
            raise

    def _load(self, object_urdf, sim: dict) -> None:
        c = self.client
        p.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=0,
                                    numSolverIterations=int(sim["solver_iterations"]),
                                    deterministicOverlappingPairs=1, physicsClientId=c)
        p.setGravity(0, 0, 0, physicsClientId=c)
        with resources.as_file(GRIPPER_URDF) as urdf:
            self.hand = p.loadURDF(str(urdf), flags=p.URDF_USE_INERTIA_FROM_FILE,
                                   physicsClientId=c)
        self._check_gripper()
        with tempfile.TemporaryDirectory(prefix="topgrasp-collision-") as folder:
            # pybullet reads the meshes while loading: the folder may go afterwards.
            urdf = bounded_collision(object_urdf, int(sim["max_collision_pieces"]), folder)
            self.object = p.loadURDF(urdf, flags=p.URDF_USE_INERTIA_FROM_FILE,
                                     physicsClientId=c)
        # pybullet places a base by its inertial frame: keep the pose it loaded at (URDF frame
        # at the origin) and put it back there before each trial.
        self.object_pose = p.getBasePositionAndOrientation(self.object, physicsClientId=c)
        self.object_links = range(-1, p.getNumJoints(self.object, physicsClientId=c))
        self.friction = [p.getDynamicsInfo(self.object, link, physicsClientId=c)[1]
                         for link in self.object_links]
        self.friction_scale = 1.0
        self.constraint = p.createConstraint(self.hand, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0],
                                             [0, 0, 0], [0, 0, 0], physicsClientId=c)
        # Couple the fingers like a real parallel jaw (q_right = q_left), as VGN's Panda hand.
        gear = p.createConstraint(self.hand, FINGERS[0], self.hand, FINGERS[1], p.JOINT_GEAR,
                                  [1, 0, 0], [0, 0, 0], [0, 0, 0], physicsClientId=c)
        p.changeConstraint(gear, gearRatio=-1, maxForce=10 * self.finger_force, erp=0.2,
                           physicsClientId=c)

    def _check_gripper(self) -> None:
        c = self.client
        upper = p.getJointInfo(self.hand, FINGERS[0], physicsClientId=c)[9]
        if self.open_q > upper + 1e-9:
            raise ValueError(f"max_opening {2 * self.open_q} exceeds the URDF's {2 * upper}")
        box = p.getCollisionShapeData(self.hand, FINGERS[0], physicsClientId=c)[0][3]
        if abs(box[2] - self.finger_length) > 1e-6:
            raise ValueError(f"finger_length {self.finger_length} != the URDF's {box[2]}")

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # -- trial ----------------------------------------------------------------------------

    def trial(self, pos, quat, friction_scale: float = 1.0) -> tuple[str, int]:
        """One grasp attempt at palm pose (pos, quat) in the object frame (quaternion in
        pybullet's x, y, z, w order), the object's friction scaled by `friction_scale`.

        Returns (outcome, physics steps taken); outcome is one of OUTCOMES."""
        pos = np.asarray(pos, dtype=float)
        quat = np.asarray(quat, dtype=float)
        norm = np.linalg.norm(quat)
        if not (np.all(np.isfinite(pos)) and np.isfinite(norm) and norm > 1e-9
                and np.isfinite(friction_scale)):
            return "invalid", 0
        quat = (quat / norm).tolist()
        rot = p.getMatrixFromQuaternion(quat)
        approach = np.array(rot[2::3])  # third column: the hand's z axis
        self._reset(friction_scale)

        # 1-2. Pre-grasp, then sweep along the approach toward the grasp pose.
        travel = self.finger_length + self.clearance
        at, touched = self._sweep(pos - travel * approach, approach, travel, quat)
        if touched == "collision":
            return "collision", 0
        p.changeConstraint(self.constraint, at.tolist(), quat, maxForce=self.hand_force,
                           physicsClientId=self.client)  # pin the hand where it stopped

        # 3. Close the fingers, gravity still off.
        c, hand, step = self.client, self.hand, p.stepSimulation
        p.setJointMotorControlArray(hand, FINGERS, p.VELOCITY_CONTROL,
                                    targetVelocities=[-self.closing_speed] * 2,
                                    forces=[self.finger_force] * 2, physicsClientId=c)
        steps = 0
        while True:
            for _ in range(self.check):
                step(physicsClientId=c)
            steps += self.check
            if not self._sane():
                return "invalid", steps
            both = self._both_fingers_touch()
            joints = p.getJointStates(hand, FINGERS, physicsClientId=c)
            if both and max(abs(j[1]) for j in joints) < self.settle_speed:
                break
            if not both and max(j[0] for j in joints) < 1e-4:
                return "no_contact", steps  # closed on nothing
            if steps >= self.close_steps:
                if both:
                    break
                return "no_contact", steps

        # 4. Gravity on; lift against it and shake, watching the fingers' contacts.
        down = approach if self.gravity_along_approach else np.array([0.0, 0.0, -1.0])
        p.setGravity(*(self.gravity * down), physicsClientId=c)
        path = (at[None, :] - self.lift_profile[:, None] * down[None, :]).tolist()
        change = p.changeConstraint
        for i, target in enumerate(path, 1):
            change(self.constraint, target, quat, maxForce=self.hand_force, physicsClientId=c)
            step(physicsClientId=c)
            if i % self.check == 0 or i == len(path):
                if not self._sane():
                    return "invalid", steps + i
                if not self._both_fingers_touch():
                    return "slipped", steps + i
        return "success", steps + len(path)

    def _reset(self, friction_scale: float) -> None:
        c, obj = self.client, self.object
        p.setGravity(0, 0, 0, physicsClientId=c)
        # Park the hand far away and run collision detection once, so that bullet drops the
        # hand-object contact manifold: otherwise its cached points and impulses would carry
        # over into the next trial and make each trial depend on the one before.
        p.resetBasePositionAndOrientation(self.hand, [0, 0, 100], [0, 0, 0, 1],
                                          physicsClientId=c)
        p.performCollisionDetection(physicsClientId=c)
        p.resetBasePositionAndOrientation(obj, *self.object_pose, physicsClientId=c)
        p.resetBaseVelocity(obj, [0, 0, 0], [0, 0, 0], physicsClientId=c)
        if friction_scale != self.friction_scale:
            for link, mu in zip(self.object_links, self.friction, strict=True):
                p.changeDynamics(obj, link, lateralFriction=mu * friction_scale,
                                 physicsClientId=c)
            self.friction_scale = friction_scale
        for joint in FINGERS:
            p.resetJointState(self.hand, joint, self.open_q, 0.0, physicsClientId=c)
        p.resetBaseVelocity(self.hand, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def _sweep(self, start: np.ndarray, approach: np.ndarray, travel: float, quat: list):
        """Move the hand from `start` along `approach` by up to `travel` without stepping.

        Conservative advancement: moving by less than the hand-object distance cannot make
        them touch, so each getClosestPoints query allows a jump. Returns (final position,
        None | "palm" | "collision")."""
        c, hand, obj = self.client, self.hand, self.object
        moved = 0.0
        for i in range(MAX_SWEEPS):
            at = start + moved * approach
            p.resetBasePositionAndOrientation(hand, at.tolist(), quat, physicsClientId=c)
            left = travel - moved
            points = p.getClosestPoints(hand, obj, left + self.tolerance, physicsClientId=c)
            if not points:  # nothing within reach: go straight to the grasp pose
                at = start + travel * approach
                p.resetBasePositionAndOrientation(hand, at.tolist(), quat, physicsClientId=c)
                return at, None
            distance = min(point[8] for point in points)
            if i == 0 and distance < 0:
                return at, "collision"  # the pre-grasp pose already intersects the object
            if distance <= self.tolerance or i == MAX_SWEEPS - 1:
                # Still apart after MAX_SWEEPS jumps (a grazing approach): touching too.
                reach = max(distance, self.tolerance)
                near = {point[3] for point in points if point[8] <= reach}
                return at, "palm" if near == {-1} else "collision"
            moved += min(distance - self.tolerance / 2, left)

    def _both_fingers_touch(self) -> bool:
        # Contact points of the last step; bullet reports only touching (distance <= 0) ones.
        links = {point[3] for point in p.getContactPoints(self.hand, self.object,
                                                          physicsClientId=self.client)}
        return FINGERS[0] in links and FINGERS[1] in links

    def _sane(self) -> bool:
        """Finite object pose and speed within max_speed (plain Python: this runs often)."""
        c = self.client
        position, orientation = p.getBasePositionAndOrientation(self.object, physicsClientId=c)
        vx, vy, vz = p.getBaseVelocity(self.object, physicsClientId=c)[0]
        # A NaN speed fails the comparison too.
        return (all(map(math.isfinite, position + orientation))
                and vx * vx + vy * vy + vz * vz <= self.max_speed**2)


def _lift_profile(sim: dict, dt: float) -> np.ndarray:
    """Hand travel against gravity at each step of the lift and shake: a smooth (1 - cos)
    ramp up to lift_height, then shake_cycles of (1 - cos) oscillation above it."""
    n_lift = max(round(sim["lift_time"] / dt), 1)
    s = np.arange(1, n_lift + 1) / n_lift
    lift = sim["lift_height"] * (1 - np.cos(np.pi * s)) / 2
    n_shake = round(sim["shake_cycles"] / sim["shake_frequency"] / dt)
    t = np.arange(1, n_shake + 1) * dt
    shake = sim["lift_height"] + sim["shake_amplitude"] * (
        1 - np.cos(2 * np.pi * sim["shake_frequency"] * t)) / 2
    return np.concatenate([lift, shake])


def simulate_grasps(urdf_path, grasps: pd.DataFrame, config: dict, rng: np.random.Generator,
                    object_name: str = "", progress: bool = True) -> pd.DataFrame:
    """Labels (columns LABEL_COLUMNS, one row per grasp in order) for one object's grasps.

    config: the validated config (keys gripper, simulation); rng: seeded with the object's
    own seed, so its labels do not depend on which other objects are in the run."""
    k = config["simulation"]["trials"]
    n = len(grasps)
    counts = {outcome: np.zeros(n, dtype=np.int64) for outcome in OUTCOMES}
    if n:
        positions = grasps[["pos_x", "pos_y", "pos_z"]].to_numpy(dtype=float)
        quats = grasps[["quat_x", "quat_y", "quat_z", "quat_w"]].to_numpy(dtype=float)
        offsets, rotvecs, friction = perturbations(n, config, rng)
        with GraspSimulator(urdf_path, config) as sim:
            for g in tqdm(range(n), desc=object_name, unit="grasp", file=sys.stderr,
                          disable=not progress):
                for pose in trial_poses(positions[g], quats[g], offsets[g], rotvecs[g],
                                        friction[g]):
                    outcome, _ = sim.trial(*pose)
                    counts[outcome][g] += 1
    valid = k - counts["invalid"]
    with np.errstate(invalid="ignore", divide="ignore"):
        p_success = np.where(valid > 0, counts["success"] / valid, np.nan)
    grasp_id = grasps["grasp_id"].to_numpy(dtype=np.int64) if n else np.zeros(0, np.int64)
    return pd.DataFrame({"grasp_id": grasp_id, "trials": np.full(n, k, dtype=np.int64),
                         "valid": valid.astype(np.int64), **counts,
                         "p": p_success.astype(np.float64)}, columns=list(LABEL_COLUMNS))
