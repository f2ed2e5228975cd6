"""The parallel-jaw hand in a pybullet client: load it, move it, close it, read its contacts.

topgrasp/data/gripper.urdf (docs/simulation.md): a palm and two fingers on prismatic joints,
coupled by a gear constraint like a real parallel jaw (q_right = q_left, as VGN's Panda hand).
The hand floats free and is moved, as in VGN (Breyer et al. 2020), through a fixed constraint
whose target pose is changed with a force limit. Poses are in the world (= object) frame,
quaternions in pybullet's (x, y, z, w) order. The trial protocol is topgrasp.simulate's."""

from importlib import resources

import pybullet as p

GRIPPER_URDF = resources.files("topgrasp") / "data" / "gripper.urdf"
FINGERS = (0, 1)  # joint (= link) indices of the right and left finger in gripper.urdf
PALM = -1  # the base link


class Hand:
    """The gripper loaded into pybullet client `client`, with the `gripper` config settings."""

    def __init__(self, client: int, gripper: dict):
        self.client = client
        self.finger_length = float(gripper["finger_length"])
        self.open_position = float(gripper["max_opening"]) / 2  # of each finger's joint
        self.hand_force = float(gripper["hand_force"])
        self.finger_force = float(gripper["finger_force"])
        self.closing_speed = float(gripper["closing_speed"])
        with resources.as_file(GRIPPER_URDF) as urdf:
            self.body = p.loadURDF(str(urdf), flags=p.URDF_USE_INERTIA_FROM_FILE,
                                   physicsClientId=client)
        self._check_urdf()
        c = client
        # Moved through this constraint (hold); the gear couples the fingers.
        self.constraint = p.createConstraint(self.body, -1, -1, -1, p.JOINT_FIXED, [0, 0, 0],
                                             [0, 0, 0], [0, 0, 0], physicsClientId=c)
        gear = p.createConstraint(self.body, FINGERS[0], self.body, FINGERS[1], p.JOINT_GEAR,
                                  [1, 0, 0], [0, 0, 0], [0, 0, 0], physicsClientId=c)
        p.changeConstraint(gear, gearRatio=-1, maxForce=10 * self.finger_force, erp=0.2,
                           physicsClientId=c)

    def _check_urdf(self) -> None:
        upper = p.getJointInfo(self.body, FINGERS[0], physicsClientId=self.client)[9]
        if self.open_position > upper + 1e-9:
            raise ValueError(f"max_opening {2 * self.open_position} exceeds the URDF's "
                             f"{2 * upper}")
        box = p.getCollisionShapeData(self.body, FINGERS[0], physicsClientId=self.client)[0][3]
        if abs(box[2] - self.finger_length) > 1e-6:
            raise ValueError(f"finger_length {self.finger_length} != the URDF's {box[2]}")

    def park(self) -> None:
        """Move the hand far away and run collision detection once, so that bullet drops the
        hand-object contact manifold: otherwise its cached points and impulses would carry
        over into the next trial and make each trial depend on the one before."""
        p.resetBasePositionAndOrientation(self.body, [0, 0, 100], [0, 0, 0, 1],
                                          physicsClientId=self.client)
        p.performCollisionDetection(physicsClientId=self.client)

    def open(self) -> None:
        """Fingers fully open, hand at rest."""
        for joint in FINGERS:
            p.resetJointState(self.body, joint, self.open_position, 0.0,
                              physicsClientId=self.client)
        p.resetBaseVelocity(self.body, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def place(self, position: list, quaternion: list) -> None:
        """Put the hand at a pose at once, without physics (a kinematic move)."""
        p.resetBasePositionAndOrientation(self.body, position, quaternion,
                                          physicsClientId=self.client)

    def hold(self, position: list, quaternion: list) -> None:
        """Drive the hand toward a pose, with at most hand_force, from the next step on."""
        p.changeConstraint(self.constraint, position, quaternion, maxForce=self.hand_force,
                           physicsClientId=self.client)

    def start_closing(self) -> None:
        """Drive both fingers closed at closing_speed, each with at most finger_force."""
        p.setJointMotorControlArray(self.body, FINGERS, p.VELOCITY_CONTROL,
                                    targetVelocities=[-self.closing_speed] * 2,
                                    forces=[self.finger_force] * 2, physicsClientId=self.client)

    def finger_motion(self) -> tuple[float, float]:
        """(the wider finger's joint position, the faster finger's speed)."""
        joints = p.getJointStates(self.body, FINGERS, physicsClientId=self.client)
        return max(j[0] for j in joints), max(abs(j[1]) for j in joints)

    def closest_points(self, body: int, distance: float) -> list[tuple[int, float]]:
        """(hand link, signed distance) of each point of `body` within `distance` of the
        hand, as bullet's collision detection reports them (negative: penetrating)."""
        points = p.getClosestPoints(self.body, body, distance, physicsClientId=self.client)
        return [(point[3], point[8]) for point in points]

    def fingers_touch(self, body: int) -> bool:
        """Whether both fingers touch `body`: contact points of the last step, which bullet
        reports only for touching (distance <= 0) pairs."""
        links = {point[3] for point in p.getContactPoints(self.body, body,
                                                          physicsClientId=self.client)}
        return FINGERS[0] in links and FINGERS[1] in links
