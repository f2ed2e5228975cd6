"""`topgrasp predict` on a cloud the pipeline rendered, with the models the smoke run trained;
model files are read without pickle."""

import json
import subprocess
import sys

import numpy as np
import open3d as o3d
import pandas as pd
import pytest
import torch

from topgrasp import model_archive
from topgrasp.geometry import look_at
from topgrasp.predict import depth_image, hypotheses, read_cloud, top_grasp

MODEL = "models/{method}/{group}_standoff0_fold0_seed0.model"


@pytest.fixture(scope="module")
def scene(smoke_runs, tmp_path_factory):
    """A test object's first view from the smoke run as a PLY cloud, with its group."""
    results = smoke_runs[0] / "results"
    split = pd.read_csv(results / "dataset" / "split.csv")
    catalog = pd.read_csv(results / "catalog.csv").set_index("object")
    def trained(group):
        return all((results / MODEL.format(method=m, group=group)).stat().st_size > 0
                   for m in ("ranking", "cnn", "forest"))

    test = next(row for row in split[split["split"] == "test"].itertuples() if trained(row.group))
    test = {"object": test.object, "group": test.group}
    with np.load(results / "views" / f"{test['object']}.npz") as views:
        points = views["points"][views["view_offsets"][0]:views["view_offsets"][1]]
        pose, depth = views["camera_poses"][0], views["depth"][0]
    cloud = tmp_path_factory.mktemp("cloud") / "object.ply"
    o3d.io.write_point_cloud(str(cloud), o3d.geometry.PointCloud(
        o3d.utility.Vector3dVector(points.astype(np.float64))))
    assert catalog.loc[test["object"], "group"] == test["group"]
    return {"results": results, "group": test["group"], "cloud": cloud, "pose": pose,
            "depth": depth, "points": points}


def test_given_normals_frame_the_hypotheses_instead_of_estimated_ones(config):
    # A flat 5 x 5 cm patch seen from above: estimated normals point up; given ones are kept.
    grid = np.linspace(-0.025, 0.025, 21)
    points = np.stack([*np.meshgrid(grid, grid), np.zeros((21, 21))], axis=-1).reshape(-1, 3)
    pose = look_at(np.array([[0.0, 0.0, 0.5]]), np.zeros(3))[0]
    tilted = np.tile([0.0, np.sin(0.3), np.cos(0.3)], (len(points), 1))
    for normals, expected in ((None, [0.0, 0.0, 1.0]), (tilted, tilted[0])):
        table, view = hypotheses(points, pose, config, contact_points=5, normals=normals)
        found = table[["normal_x", "normal_y", "normal_z"]].to_numpy()
        np.testing.assert_allclose(found, np.tile(expected, (len(table), 1)), atol=1e-6)
        np.testing.assert_allclose(view["normals"][:3], np.tile(expected, (3, 1)), atol=1e-6)


@pytest.mark.slow
def test_the_cloud_projects_back_onto_the_depth_image_it_came_from(scene, config):
    from topgrasp.render import intrinsics

    camera = config["camera"]
    points = read_cloud(scene["cloud"])
    depth = depth_image(points, scene["pose"], intrinsics(camera), camera["height"],
                        camera["width"])
    np.testing.assert_allclose(depth, scene["depth"], atol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("method", ["ranking", "cnn", "forest"])
def test_each_model_picks_one_of_the_clouds_hypotheses(scene, method):
    model, info = model_archive.load(scene["results"] / MODEL.format(method=method,
                                                                  group=scene["group"]))
    assert info["method"] == method and info["standoff"] == 0
    points = read_cloud(scene["cloud"])
    result = top_grasp(model, info, points, scene["pose"])
    grasp = result["grasp"]
    distance = np.linalg.norm(points - np.array(grasp["contact"]), axis=1).min()
    assert distance < 1e-6  # a contact point on the cloud
    assert np.linalg.norm(grasp["quaternion_xyzw"]) == pytest.approx(1.0)
    assert np.dot(grasp["approach"], scene["pose"][:3, 2]) > 0  # away from the camera
    assert result["hypotheses"] > 0 and np.isfinite(result["score"])
    assert result["predicted_success"] == (result["score"] >= info["tau"])


@pytest.mark.slow
def test_cli_prints_the_top_grasp_and_draws_it(scene, tmp_path):
    model = scene["results"] / MODEL.format(method="ranking", group=scene["group"])
    image = tmp_path / "grasp.png"
    eye = scene["pose"][:3, 3]
    out = subprocess.run([sys.executable, "-m", "topgrasp.cli", "predict", "--model",
                          str(model), "--cloud", str(scene["cloud"]), "--viewpoint",
                          *map(str, eye), "--target", "0", "0", "0", "--image", str(image)],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    np.testing.assert_allclose(look_at(eye, np.zeros(3))[0], scene["pose"], atol=1e-12)
    model_, info = model_archive.load(model)
    expected = top_grasp(model_, info, read_cloud(scene["cloud"]), scene["pose"])
    assert result == expected
    assert image.stat().st_size > 10_000


def test_cnn_model_file_round_trips_with_the_same_bytes(tmp_path):
    from topgrasp.networks import GraspCNN

    torch.manual_seed(0)
    net = GraspCNN()
    info = {"method": "cnn", "template_shape": [32, 32], "settings": {"cnn": {}}, "tau": 0.5}
    model_archive.save(net, tmp_path / "a.model", info)
    model_archive.save(net, tmp_path / "b.model", info)  # another (temporary) file name
    assert (tmp_path / "a.model").read_bytes() == (tmp_path / "b.model").read_bytes()
    loaded, loaded_info = model_archive.load(tmp_path / "b.model")
    assert loaded_info == info
    for key, value in net.state_dict().items():
        assert torch.equal(loaded.state_dict()[key], value), key


class Payload:
    def __reduce__(self):
        return (open, ("PWNED", "w"))


def test_a_pickle_posing_as_a_model_is_refused_without_running(tmp_path, monkeypatch):
    import io
    import zipfile

    monkeypatch.chdir(tmp_path)
    pickled = io.BytesIO()
    torch.save({"weight": Payload()}, pickled)
    bare = tmp_path / "bare.model"  # a torch file, not a model file
    bare.write_bytes(pickled.getvalue())
    wrapped = tmp_path / "wrapped.model"  # a model file whose CNN payload is a pickle
    with zipfile.ZipFile(wrapped, "w") as archive:
        archive.writestr(model_archive.HEADER, json.dumps({
            "format": model_archive.FORMAT, "kind": "cnn",
            "info": {"method": "cnn", "template_shape": [32, 32], "settings": {"cnn": {}}}}))
        archive.writestr(model_archive.PAYLOAD, pickled.getvalue())
    for bad in (bare, wrapped):
        with pytest.raises(model_archive.ModelFileError, match="not a topgrasp model file"):
            model_archive.load(bad)
    assert not (tmp_path / "PWNED").exists()
    empty = tmp_path / "empty.model"
    empty.write_bytes(b"")
    with pytest.raises(model_archive.ModelFileError, match="no training data"):
        model_archive.load(empty)


def test_bad_clouds_are_named(tmp_path):
    with pytest.raises(ValueError, match="must be a .ply or .pcd"):
        read_cloud(tmp_path / "cloud.xyz")
    nan = tmp_path / "nan.ply"
    nan.write_text("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                   "property float y\nproperty float z\nend_header\nnan nan nan\n")
    with pytest.raises(ValueError, match="nan.ply: holds no"):
        read_cloud(nan)
    with pytest.raises(ValueError, match="no such file"):
        read_cloud(tmp_path / "missing.pcd")
