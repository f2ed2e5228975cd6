import numpy as np

from topgrasp.geometry import (
    fibonacci_sphere,
    hand_rotation,
    look_at,
    matrix_to_quaternion,
    tangent_basis,
)


def test_hand_rotation_is_orthonormal_with_z_along_approach(rng):
    approach = rng.normal(size=(50, 3))
    approach[0] = [1.0, 0.0, 0.0]  # the degenerate reference case
    roll = rng.uniform(0, np.pi, 50)
    r = hand_rotation(approach, roll)
    np.testing.assert_allclose(r @ r.transpose(0, 2, 1), np.broadcast_to(np.eye(3), r.shape),
                               atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(r), 1.0)
    unit = approach / np.linalg.norm(approach, axis=1, keepdims=True)
    np.testing.assert_allclose(r[:, :, 2], unit, atol=1e-12)


def test_roll_turns_the_closing_axis_about_the_approach():
    z = np.array([[0.0, 0.0, 1.0]])
    x0, _ = tangent_basis(z)
    r = hand_rotation(z, np.pi / 2)
    np.testing.assert_allclose(x0, [[1.0, 0.0, 0.0]])
    np.testing.assert_allclose(r[0, :, 0], [0.0, 1.0, 0.0], atol=1e-12)


def test_quaternion_matches_pybullet(rng):
    import pybullet

    r = hand_rotation(rng.normal(size=(20, 3)), rng.uniform(0, np.pi, 20))
    for matrix, q in zip(r, matrix_to_quaternion(r), strict=True):
        back = np.array(pybullet.getMatrixFromQuaternion(q)).reshape(3, 3)
        np.testing.assert_allclose(back, matrix, atol=1e-9)


def test_cameras_look_at_the_target():
    eyes = fibonacci_sphere(12, 0.6)
    np.testing.assert_allclose(np.linalg.norm(eyes, axis=1), 0.6)
    poses = look_at(eyes, np.zeros(3))
    forward = poses[:, :3, 2]
    np.testing.assert_allclose(forward, -eyes / 0.6, atol=1e-12)
    np.testing.assert_allclose(np.linalg.det(poses[:, :3, :3]), 1.0)


def test_fibonacci_points_are_spread_evenly():
    points = fibonacci_sphere(200, 1.0)
    distance = np.linalg.norm(points[:, None] - points[None], axis=2)
    np.fill_diagonal(distance, np.inf)
    nearest = distance.min(axis=1)
    assert nearest.max() / nearest.min() < 2.0
    np.testing.assert_allclose(points.mean(axis=0), 0.0, atol=0.02)
