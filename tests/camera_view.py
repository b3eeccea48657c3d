"""What a pinhole camera sees of the robot (shared by the camera tests)."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np

from a1studio.ui.scene import StudioScene


def robot_points_m(scene: StudioScene) -> np.ndarray:
    """The robot as last drawn by `scene`: its four feet and the eight corners of its trunk box, world [m] (12, 3)."""
    model, data = scene.model, scene.data
    trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "trunk_visual")
    half = model.geom_size[trunk]
    corners = np.array([np.array(signs) * half for signs in itertools.product((-1, 1), repeat=3)])
    box = data.geom_xpos[trunk] + corners @ data.geom_xmat[trunk].reshape(3, 3).T
    feet = np.array([data.site_xpos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_foot")]
                     for leg in ("FR", "FL", "RR", "RL")])
    return np.vstack([feet, box])


def image_coords(position_m, look_at_m, up, points_m: np.ndarray) -> np.ndarray:
    """(x right, y up) of each point on the image plane at unit depth of a camera at `position_m` looking at
    `look_at_m`; raises if a point is behind the camera."""
    forward = np.asarray(look_at_m, float) - np.asarray(position_m, float)
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, np.asarray(up, float))
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    rel = np.asarray(points_m, float) - np.asarray(position_m, float)
    depth = rel @ forward
    assert np.all(depth > 0.0), f"points behind the camera: {depth}"
    return np.stack([rel @ right / depth, rel @ true_up / depth], axis=1)


def view_height_fraction(position_m, look_at_m, up, fov_rad: float, points_m: np.ndarray) -> float:
    """The share of the view's height the points span (lowest to highest in the image) for a vertical fov."""
    y = image_coords(position_m, look_at_m, up, points_m)[:, 1]
    return float((y.max() - y.min()) / (2.0 * np.tan(0.5 * fov_rad)))


def inside_view(position_m, look_at_m, up, fov_rad: float, aspect: float, points_m: np.ndarray) -> bool:
    """Every point lies inside the view (vertical fov `fov_rad`, width / height `aspect`)."""
    xy = image_coords(position_m, look_at_m, up, points_m)
    half = np.tan(0.5 * fov_rad)
    return bool(np.all(np.abs(xy[:, 1]) <= half) and np.all(np.abs(xy[:, 0]) <= half * aspect))
