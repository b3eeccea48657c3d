"""The 3D scene: the A1 from its MuJoCo model (mjviser), the payload, a push arrow and overlays.

The scene has its own MjModel/MjData for display: it never reads the control
loop's MjData. Each update takes a `Frame` (qpos copied by the loop), runs
forward kinematics on the display data and sends every pose in one atomic,
flushed window. Everything is drawn in the world frame (z up); "follow the
robot" moves each browser's own camera with the trunk in x, y, so the camera
stays per browser.

Scene nodes (for tests and overlays): `/trunk` (the trunk frame; the payload
box `/trunk/payload` hangs from it), `/push` (arrow of the active push, its
head at the push point, 1 m per `PUSH_M_PER_N` N), `/grf` (ground reaction
force per stance foot), `/desired` (desired trunk frame, yaw only),
`/footholds` (where each stance foot is pinned and each swing foot will land).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

import mujoco
import numpy as np
import viser
from mjviser import ViserMujocoScene

from a1studio.robot import LEG_NAMES
from a1studio.session import Frame
from a1studio.sim.payload import PayloadSlot

PUSH_M_PER_N = 0.003
GRF_M_PER_N = 0.002
PAYLOAD_RGB = (230, 150, 30)
FOOTHOLD_RGB = (60, 200, 90)
FOLLOW_DEADBAND_M = 0.002
CAMERA_OFFSET_M = np.array([-0.9, -1.1, 0.55])


@dataclass
class Overlays:
    """Which optional overlays are drawn (shared by all browsers)."""

    grf: bool = True
    desired_frame: bool = False
    footholds: bool = False


class StudioScene:
    """Streams `Frame`s to a Viser scene."""

    def __init__(self, server: viser.ViserServer, model: mujoco.MjModel):
        self.server = server
        self.model = model
        self.data = mujoco.MjData(model)
        self.overlays = Overlays()
        server.scene.set_up_direction("+z")
        self.mujoco_scene = ViserMujocoScene(server, model, num_envs=1)
        self.mujoco_scene.camera_tracking_enabled = False
        self._trunk_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        self._payload_slot = PayloadSlot(model)
        self._foot_sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_foot") for leg in LEG_NAMES]
        self._push_sites = {
            point: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "imu" if point == "center" else f"push_{point}")
            for point in ("center", "front", "back", "left", "right", "top")
        }
        self.trunk = server.scene.add_frame("/trunk", show_axes=False)
        self.payload_box = server.scene.add_box(
            "/trunk/payload", color=PAYLOAD_RGB, dimensions=(0.2, 0.15, 0.08), visible=False
        )
        self.push_arrow = server.scene.add_arrows(
            "/push",
            np.zeros((1, 2, 3)),
            (230, 40, 40),
            shaft_radius=0.012,
            head_radius=0.03,
            head_length=0.06,
            visible=False,
        )
        self.grf_arrows = server.scene.add_arrows(
            "/grf",
            np.zeros((4, 2, 3)),
            (40, 140, 230),
            shaft_radius=0.006,
            head_radius=0.015,
            head_length=0.03,
            visible=False,
        )
        self.desired = server.scene.add_frame("/desired", axes_length=0.15, axes_radius=0.006, visible=False)
        self.footholds = server.scene.add_point_cloud(
            "/footholds",
            np.zeros((4, 3), np.float32),
            np.tile(np.array(FOOTHOLD_RGB, np.uint8), (4, 1)),
            point_size=0.03,
            point_shape="circle",
            visible=False,
        )
        self._follow: dict[int, np.ndarray] = {}  # client id -> trunk xy the camera last followed
        self._lock = threading.Lock()
        self.updates = 0

    def trunk_position_m(self) -> np.ndarray:
        """The trunk origin as last drawn, world frame [m]."""
        return self.data.xpos[self._trunk_id].copy()

    # -- per-browser camera ----------------------------------------------------------
    def follow(self, client: viser.ClientHandle, on: bool) -> None:
        """Move this browser's camera with the robot (`on`) or leave it free."""
        with self._lock:
            if on:
                self._follow[client.client_id] = self.data.xpos[self._trunk_id, :2].copy()
            else:
                self._follow.pop(client.client_id, None)

    def forget(self, client_id: int) -> None:
        """Drop a browser that left."""
        with self._lock:
            self._follow.pop(client_id, None)

    def _move_cameras(self, clients: dict[int, viser.ClientHandle]) -> None:
        trunk_xy = self.data.xpos[self._trunk_id, :2]
        with self._lock:
            follow = dict(self._follow)
        for client_id, last_xy in follow.items():
            client = clients.get(client_id)
            shift = trunk_xy - last_xy
            if client is None or np.linalg.norm(shift) < FOLLOW_DEADBAND_M:
                continue
            try:
                client.camera.position = client.camera.position + np.array([shift[0], shift[1], 0.0])
            except (AssertionError, ValueError):  # camera not reported by the browser yet
                continue
            with self._lock:
                if client_id in self._follow:
                    self._follow[client_id] = trunk_xy.copy()

    # -- one frame -----------------------------------------------------------------------
    def update(self, frame: Frame) -> None:
        """Pose everything from `frame`, send it as one window, then move following cameras."""
        self.pose(frame)
        self._move_cameras(self.server.get_clients())

    def pose(self, frame: Frame) -> None:
        """Pose the robot and the overlays from `frame` and send them as one flushed window."""
        d = self.data
        d.qpos[:19] = frame.qpos
        mujoco.mj_kinematics(self.model, d)
        with self.server.atomic():
            self.trunk.position = d.xpos[self._trunk_id]
            self.trunk.wxyz = d.xquat[self._trunk_id]
            self._draw_payload(frame)
            self._draw_push(frame)
            self._draw_grf(frame)
            self._draw_desired(frame)
            self._draw_footholds(frame)
            self.mujoco_scene.update_from_mjdata(d)  # sends the bodies and flushes the window
        self.updates += 1

    def _draw_payload(self, frame: Frame) -> None:
        payload = frame.payload
        on = payload.mass_kg > 0
        if on:
            sx, sy, sz = payload.size_m
            self.payload_box.dimensions = (float(sx), float(sy), float(sz))
            self.payload_box.position = self._payload_slot.default_spot_m(payload) + np.asarray(payload.offset_m)
        self.payload_box.visible = on

    def _draw_push(self, frame: Frame) -> None:
        force = frame.push_force_n
        magnitude = float(np.linalg.norm(force))
        if magnitude > 1e-6:
            head = self.data.site_xpos[self._push_sites.get(frame.push_point, self._push_sites["center"])]
            self.push_arrow.points = np.array([[head - PUSH_M_PER_N * force, head]], dtype=np.float32)
        self.push_arrow.visible = magnitude > 1e-6

    def _draw_grf(self, frame: Frame) -> None:
        if self.overlays.grf:
            feet = self.data.site_xpos[self._foot_sites]
            forces = frame.forces_n.reshape(4, 3) * frame.contact[:, None]
            self.grf_arrows.points = np.stack([feet, feet + GRF_M_PER_N * forces], axis=1).astype(np.float32)
        self.grf_arrows.visible = self.overlays.grf

    def _draw_footholds(self, frame: Frame) -> None:
        if self.overlays.footholds:
            self.footholds.points = frame.footholds_m.astype(np.float32)
        self.footholds.visible = self.overlays.footholds

    def _draw_desired(self, frame: Frame) -> None:
        if self.overlays.desired_frame:
            self.desired.position = frame.desired_pos_m
            half = 0.5 * frame.desired_yaw_rad
            self.desired.wxyz = (np.cos(half), 0.0, 0.0, np.sin(half))
        self.desired.visible = self.overlays.desired_frame
