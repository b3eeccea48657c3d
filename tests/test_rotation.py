"""Rotation helpers against known rotations."""

import numpy as np
import pytest

from a1studio.control.rotation import cross, exp_so3, log_so3, quat_to_rot, rot_z, rpy_from_rot


@pytest.mark.parametrize(
    "axis, angle",
    [((1, 0, 0), 0.3), ((0, 1, 0), -1.2), ((0, 0, 1), 2.5), ((1, 1, 0), 0.7), ((1, -2, 3), 3.0), ((0, 0, 1), 1e-8)],
)
def test_log_of_axis_angle(axis, angle):
    axis = np.array(axis, float) / np.linalg.norm(axis)
    c, s = np.cos(angle), np.sin(angle)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    r = np.eye(3) + s * k + (1 - c) * k @ k  # Rodrigues written out independently
    np.testing.assert_allclose(log_so3(r), angle * axis, atol=1e-9)


def test_log_near_pi_and_exp_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(100):
        phi = rng.normal(size=3)
        phi *= rng.uniform(0, np.pi - 1e-3) / np.linalg.norm(phi)
        np.testing.assert_allclose(log_so3(exp_so3(phi)), phi, atol=1e-7)
    r = rot_z(np.pi)
    np.testing.assert_allclose(np.abs(log_so3(r)), [0, 0, np.pi], atol=1e-9)


def test_quaternion_and_rpy():
    half = 0.4 / 2
    q = np.array([np.cos(half), np.sin(half), 0, 0])  # 0.4 rad about x
    np.testing.assert_allclose(rpy_from_rot(quat_to_rot(q)), [0.4, 0, 0], atol=1e-12)
    np.testing.assert_allclose(rpy_from_rot(rot_z(-1.1)), [0, 0, -1.1], atol=1e-12)


def test_cross_matches_numpy():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(7, 3)), rng.normal(size=(7, 3))
    np.testing.assert_allclose(cross(a, b), np.cross(a, b))
