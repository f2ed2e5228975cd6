"""The hand's URDF: the project's parallel jaw, or a hand cut from any URDF (`gripper.urdf`).

`gripper.urdf` null is src/topgrasp/data/gripper.urdf, loaded as it is. Any other URDF (a path,
or `pybullet_data:<path>` for one that ships with pybullet_data) is cut to the links under
`gripper.base_link` (a robot's hand link; the URDF's root when null) and given a new root link
at topgrasp's hand frame, placed by `gripper.hand_frame` (xyz, rpy of the hand frame in
base_link's frame; docs/simulation.md, "Your own gripper"), so that the rest of the project
moves and reads every hand the same way. The cut URDF is written to a temporary folder with its
meshes' paths made absolute: `HandUrdf` is a context manager giving that file's path.

What a URDF must provide is checked here (the joints, by name) and in topgrasp.hand (the
geometry, once loaded); each error names the setting and the URDF."""

import functools
import hashlib
import json
import tempfile
import xml.etree.ElementTree as ElementTree
from importlib import resources
from pathlib import Path

BUILT_IN = resources.files("topgrasp") / "data" / "gripper.urdf"
PYBULLET_DATA = "pybullet_data:"
ROOT = "topgrasp_hand_frame"  # the cut URDF's new root link: its frame is the hand frame


class HandError(ValueError):
    """A gripper setting or URDF the hand cannot be built from."""


def urdf_path(gripper: dict) -> Path:
    """The file `gripper.urdf` names (the built-in hand's when null)."""
    name = gripper.get("urdf")
    if name is None:
        return Path(str(BUILT_IN))
    if name.startswith(PYBULLET_DATA):
        import pybullet_data
        path = Path(pybullet_data.getDataPath()) / name[len(PYBULLET_DATA):]
    else:
        path = Path(name).expanduser().resolve()
    if not path.is_file():
        raise HandError(f"gripper.urdf {name!r}: no such file ({path})")
    return path


def hand_files(gripper: dict) -> list[Path]:
    """The files the hand is made of (its URDF and the meshes of the links it keeps), for the
    stages whose outputs depend on their bytes."""
    path = urdf_path(gripper)
    if gripper.get("urdf") is None:
        return [path]
    robot = _parse(path)
    links = _hand_links(robot, gripper, path)
    return [path] + sorted({mesh for link in robot.findall("link") if link.get("name") in links
                            for mesh in _meshes(link, path)})


def check_templates(config: dict) -> None:
    """A template must show where both jaws close: templates.extent at least the opening."""
    extent, opening = config["templates"]["extent"], config["gripper"]["max_opening"]
    if extent < opening:
        raise HandError(f"templates.extent {extent} is narrower than gripper.max_opening "
                        f"{opening}: a template would not show where the jaws close (make it "
                        f"about twice the opening)")


def hand_digest(gripper: dict) -> str:
    """sha256 of the hand's files (names and bytes): the hand's part of what a trial's outcome
    depends on, beside the gripper settings. Read once a process (an execute job asks per
    object)."""
    return _files_digest(json.dumps(gripper, sort_keys=True))


@functools.cache
def _files_digest(gripper_json: str) -> str:
    digest = hashlib.sha256()
    for path in hand_files(json.loads(gripper_json)):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


class HandUrdf:
    """`with HandUrdf(gripper) as path:` the URDF file to load (valid inside the block)."""

    def __init__(self, gripper: dict):
        self.gripper = gripper
        self._folder = None

    def __enter__(self) -> Path:
        path = urdf_path(self.gripper)
        if self.gripper.get("urdf") is None:
            return path
        self._folder = tempfile.TemporaryDirectory(prefix="topgrasp_hand_")
        cut = Path(self._folder.name) / "hand.urdf"
        cut.write_bytes(ElementTree.tostring(cut_hand(path, self.gripper)))
        return cut

    def __exit__(self, *exc):
        if self._folder is not None:
            self._folder.cleanup()
            self._folder = None


def cut_hand(path: Path, gripper: dict) -> ElementTree.Element:
    """The URDF of `path` cut to the hand's links, rooted at the hand frame."""
    robot = _parse(path)
    links = _hand_links(robot, gripper, path)
    cut = ElementTree.Element("robot", name=f"topgrasp_hand_{robot.get('name', 'hand')}")
    for material in robot.findall("material"):
        cut.append(material)
    root = ElementTree.SubElement(cut, "link", name=ROOT)
    # A base of small mass, its inertial frame the hand frame: pybullet places a base by its
    # inertial frame, so the hand is placed and moved by the hand frame itself.
    inertial = ElementTree.SubElement(root, "inertial")
    ElementTree.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
    ElementTree.SubElement(inertial, "mass", value="0.01")
    ElementTree.SubElement(inertial, "inertia", ixx="1e-6", ixy="0", ixz="0", iyy="1e-6",
                           iyz="0", izz="1e-6")
    for link in robot.findall("link"):
        if link.get("name") in links:
            for mesh in link.iter("mesh"):
                mesh.set("filename", str(_mesh_file(mesh.get("filename"), path, link)))
            cut.append(link)
    fixed = ElementTree.SubElement(cut, "joint", name=f"{ROOT}_joint", type="fixed")
    ElementTree.SubElement(fixed, "parent", link=ROOT)
    ElementTree.SubElement(fixed, "child", link=links[0])
    xyz, rpy = _inverse(gripper["hand_frame"]["xyz"], gripper["hand_frame"]["rpy"])
    ElementTree.SubElement(fixed, "origin", xyz=" ".join(map(repr, xyz)),
                           rpy=" ".join(map(repr, rpy)))
    for joint in robot.findall("joint"):
        if joint.find("child").get("link") in links[1:]:
            cut.append(joint)
    return cut


def _parse(path: Path) -> ElementTree.Element:
    try:
        robot = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as error:
        raise HandError(f"gripper.urdf {path}: not XML ({error})") from None
    if robot.tag != "robot":
        raise HandError(f"gripper.urdf {path}: its root element is <{robot.tag}>, not <robot>")
    return robot


def _hand_links(robot: ElementTree.Element, gripper: dict, path: Path) -> list[str]:
    """The links under gripper.base_link (it first), after checking the finger joints."""
    names = [link.get("name") for link in robot.findall("link")]
    children = {}  # parent link -> child links
    for joint in robot.findall("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(
            joint.find("child").get("link"))
    base = gripper.get("base_link")
    if base is None:
        child_links = {c for links in children.values() for c in links}
        roots = [name for name in names if name not in child_links]
        base = roots[0] if roots else None
    if base not in names:
        raise HandError(f"gripper.base_link {base!r} is not a link of {path} "
                        f"(its links: {', '.join(names)})")
    links, queue = [], [base]
    while queue:
        links.append(queue.pop(0))
        queue.extend(children.get(links[-1], []))
    joints = {j.get("name"): j for j in robot.findall("joint")
              if j.find("child").get("link") in links}
    for name in gripper["finger_joints"]:
        joint = joints.get(name)
        if joint is None:
            raise HandError(f"gripper.finger_joints: {name!r} is not a joint of the hand "
                            f"under {base!r} in {path} (its joints: {', '.join(joints)})")
        if joint.get("type") != "prismatic":
            raise HandError(f"gripper.finger_joints: {name!r} in {path} is "
                            f"{joint.get('type')}; topgrasp closes prismatic fingers")
    return links


def _meshes(link: ElementTree.Element, path: Path) -> list[Path]:
    return [_mesh_file(mesh.get("filename"), path, link) for mesh in link.iter("mesh")]


def _mesh_file(name: str, path: Path, link: ElementTree.Element) -> Path:
    """A mesh's file: `package://x` and relative names are taken from the URDF's folder."""
    relative = name[len("package://"):] if name.startswith("package://") else name
    mesh = (path.parent / relative).resolve()
    if not mesh.is_file():
        raise HandError(f"gripper.urdf {path}: link {link.get('name')!r} names the mesh "
                        f"{name!r}, which is not a file ({mesh})")
    return mesh


def _inverse(xyz, rpy) -> tuple[list[float], list[float]]:
    """(xyz, rpy) of the inverse of the transform (xyz, rpy): pybullet's Euler angles are
    URDF's roll, pitch, yaw about the fixed axes."""
    import pybullet as p

    position, quaternion = p.invertTransform(list(xyz), p.getQuaternionFromEuler(list(rpy)))
    return list(position), list(p.getEulerFromQuaternion(quaternion))
