"""The camera frames the robot: the framing distance, the view on connect, follow and the re-frame after a reset."""

from __future__ import annotations

import numpy as np
import pytest
from camera_view import inside_view, robot_points_m, view_height_fraction
from studio_fixture import running_studio, wait_until

from a1studio.ui.camera import ROBOT_HEIGHT_M, VIEW_FRACTION, framed_pose, framing_distance_m, yaw_rad
from a1studio.ui.drive import KEYS, VISER_CAMERA_KEYS
from a1studio.ui.headless import HeadlessClient

HEADLESS_ASPECT = 1280 / 720  # the headless client's reported image size


@pytest.mark.parametrize("fov_deg", [40.0, 57.3, 75.0, 100.0])
@pytest.mark.parametrize("heading_rad", [0.0, 2.0])
def test_the_framed_view_makes_the_robot_height_span_the_asked_share_of_the_view(fov_deg, heading_rad):
    """A vertical segment of the robot's height centred on the target spans exactly VIEW_FRACTION (>= 25 %) of
    the view's height from the framed pose, whatever the field of view and heading."""
    fov = np.deg2rad(fov_deg)
    target = np.array([1.0, -2.0, 0.17])
    pose = framed_pose(target, heading_rad, fov)
    segment = np.array([target - [0, 0, ROBOT_HEIGHT_M / 2], target + [0, 0, ROBOT_HEIGHT_M / 2]])
    share = view_height_fraction(pose.position_m, pose.look_at_m, pose.up, fov, segment)
    assert share == pytest.approx(VIEW_FRACTION, abs=1e-9)
    assert share >= 0.25
    assert np.linalg.norm(pose.position_m - target) == pytest.approx(framing_distance_m(fov))
    # a three-quarter view: from behind the robot's heading and from one side, above the horizon
    away = pose.position_m - target
    heading = np.array([np.cos(heading_rad), np.sin(heading_rad), 0.0])
    side = np.array([-heading[1], heading[0], 0.0])
    assert away @ heading < -0.2 * np.linalg.norm(away) and abs(away @ side) > 0.2 * np.linalg.norm(away)
    assert away[2] > 0.2 * np.linalg.norm(away)


def test_no_drive_key_is_one_of_viser_camera_keys():
    assert not {key for _label, key, _axis, _sign in KEYS} & VISER_CAMERA_KEYS


def _camera_of(studio):
    clients = list(studio.server.get_clients().values())
    assert len(clients) == 1
    return clients[0].camera


def _share(studio) -> float:
    camera = _camera_of(studio)
    return view_height_fraction(camera.position, camera.look_at, camera.up_direction, camera.fov,
                                robot_points_m(studio.scene))


def test_a_browser_that_connects_sees_the_robot_framed_and_a_reset_reframes_a_following_camera():
    with running_studio() as studio:
        client = HeadlessClient(studio.url)
        try:
            wait_until(lambda: studio.session.clients == 1, timeout_s=30.0, what="the client")
            # on connect: the camera looks at the robot, feet to trunk top span >= 25 % of the view's height, all of
            # the robot inside the view
            wait_until(lambda: np.linalg.norm(_camera_of(studio).look_at - studio.scene.target_m()) < 0.01,
                       timeout_s=30.0, what="the camera to look at the robot")
            assert _share(studio) >= 0.25
            camera = _camera_of(studio)
            points = robot_points_m(studio.scene)
            assert inside_view(camera.position, camera.look_at, camera.up_direction, camera.fov, HEADLESS_ASPECT,
                               points)
            assert _share(studio) < 0.8
            offset = camera.position - camera.look_at

            # walking: the following camera keeps its offset and looks at the robot
            session = studio.session
            session.update_params({"command.gait": "walk", "command.vx_mps": 0.2, "command.wz_radps": 0.3}, "test")
            start_xy = studio.scene.trunk_position_m()[:2]
            wait_until(lambda: np.linalg.norm(studio.scene.trunk_position_m()[:2] - start_xy) > 0.15,
                       timeout_s=60.0, what="the robot to walk 15 cm")
            session.update_params({"command.vx_mps": 0.0, "command.wz_radps": 0.0}, "test")
            wait_until(lambda: np.linalg.norm(_camera_of(studio).look_at - studio.scene.target_m()) < 0.01,
                       timeout_s=30.0, what="the camera to look at the robot")
            assert np.allclose(_camera_of(studio).position - _camera_of(studio).look_at, offset, atol=1e-6)

            # moving camera and look-at point together (as viser's W/A/S/D/Q/E do) is undone by the follow
            camera.position = camera.position + np.array([0.6, 0.3, -0.4])
            wait_until(lambda: np.linalg.norm(_camera_of(studio).look_at - studio.scene.target_m()) < 0.01,
                       timeout_s=30.0, what="the camera back on the robot")
            assert np.allclose(_camera_of(studio).position - _camera_of(studio).look_at, offset, atol=1e-6)

            # a moved-away camera is re-framed by a reset (the follow re-targets at the start spot)
            target = studio.scene.target_m()
            camera.position = target + 6.0 * offset  # far back along its own view line, still looking at the robot
            camera.look_at = target
            assert _share(studio) < 0.25
            session.reset()
            wait_until(lambda: np.linalg.norm(studio.scene.trunk_position_m()[:2]) < 0.05, timeout_s=30.0,
                       what="the reset")
            wait_until(lambda: _share(studio) >= 0.25, timeout_s=30.0, what="the camera re-framed after the reset")
            camera = _camera_of(studio)
            assert np.linalg.norm(camera.look_at - studio.scene.target_m()) < 0.01
            heading = yaw_rad(studio.scene.data.qpos[3:7])
            assert abs(heading) < 0.1
        finally:
            client.close()
