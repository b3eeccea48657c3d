"""The "Go to" panel: click a point on the ground and the robot walks there (a1studio/goal_source.py).

A mode, so clicks never collide with orbiting the camera: while `Go to: click
the ground` is on, the scene takes clicks (viser's `scene.on_click`, every
browser); a click's ray from the camera is cut with the ground plane z = 0
(the floor of every terrain) and that point becomes the goal, facing `Goal
yaw` (world frame) if `Face a yaw there` is on. The goal is drawn as the
scene node `/goal` (a frame at the point; its axes show the yaw when one is
asked) while it is being driven to. Any manual drive input, `Cancel goal`, a
fall, a disarm or a reset cancels it (see `GoalSource`).
"""

from __future__ import annotations

import math

import numpy as np
import viser

from a1studio.goal import Goal
from a1studio.goal_source import GoalSource
from a1studio.session import Session
from a1studio.ui.widgets import Guard

GOAL_RGB = (240, 120, 20)
GROUND_Z_M = 0.0


def ground_point(
    ray_origin: tuple[float, float, float], ray_direction: tuple[float, float, float]
) -> tuple[float, float] | None:
    """Where a ray from the camera (world frame [m]) meets the ground plane z = 0; None when it points above it."""
    oz, dz = ray_origin[2] - GROUND_Z_M, ray_direction[2]
    if dz >= -1e-6 or oz <= 0.0:
        return None
    t = -oz / dz
    return ray_origin[0] + t * ray_direction[0], ray_origin[1] + t * ray_direction[1]


class GoalBlock:
    """The Go-to controls, the goal marker and the line saying where the robot is going."""

    def __init__(self, server: viser.ViserServer, session: Session, guard: Guard):
        self.server, self.session, self.guard = server, session, guard
        self.source = GoalSource(session)
        gui = server.gui
        self.mode = gui.add_checkbox(
            "Go to: click the ground",
            initial_value=False,
            hint="On: a click on the ground sends the robot there (off: clicks orbit "
            "the camera as usual). Any drive input cancels the goal.",
        )
        self.face = gui.add_checkbox(
            "Face a yaw there", initial_value=False, hint="Turn to the goal yaw once at the point"
        )
        self.yaw_deg = gui.add_number(
            "Goal yaw [deg]",
            initial_value=0.0,
            min=-180.0,
            max=180.0,
            step=1.0,
            hint="World frame, counter-clockwise from +x",
        )
        gui.add_button("Cancel goal", icon=viser.Icon.X).on_click(
            guard("cancel goal", lambda _e: self.source.cancel("Cancel goal pressed"))
        )
        self.line = gui.add_markdown("No goal.")
        self.marker = server.scene.add_frame(
            "/goal",
            show_axes=False,
            axes_length=0.2,
            axes_radius=0.008,
            origin_radius=0.035,
            origin_color=GOAL_RGB,
            visible=False,
        )
        self.mode.on_update(
            guard(
                "go to mode",
                lambda e: guard.on_page(lambda: self._set_mode(e.target.value)),
                shown=lambda: self._clicks_on,
            )
        )
        self._clicks_on = False
        self._shown: tuple[Goal | None, str] | None = None

    def _set_mode(self, on: bool) -> None:
        if on and not self._clicks_on:
            self.server.scene.on_click()(self._on_click)
        elif not on and self._clicks_on:
            self.server.scene.remove_click_callback(self._on_click)
        self._clicks_on = on

    def _on_click(self, event: viser.SceneClickEvent) -> None:
        self.guard("go to click", lambda e: self.click(e.ray_origin, e.ray_direction))(event)

    def click(self, ray_origin: tuple[float, float, float], ray_direction: tuple[float, float, float]) -> None:
        """A click in Go-to mode: the ray's ground point becomes the goal."""
        point = ground_point(ray_origin, ray_direction)
        if point is None:
            self.session.messages.add("warning", "go to: that click is not on the ground")
            return
        yaw = math.radians(float(self.yaw_deg.value)) if self.face.value else None
        goal = Goal(point[0], point[1], yaw)
        self.source.go(goal)
        self.session.messages.add(
            "info",
            f"go to: x = {goal.x_m:.2f} m, y = {goal.y_m:.2f} m"
            + ("" if yaw is None else f", yaw = {math.degrees(yaw):.0f} deg"),
        )
        self.guard.on_page(self.update)

    def update(self) -> None:
        """Draw the goal marker and the status line (on the page's loop)."""
        goal = self.source.goal
        text = self._text(goal)
        if self._shown == (goal, text):
            return
        self._shown = (goal, text)
        self.line.content = text
        if goal is None:
            self.marker.visible = False
            return
        yaw = goal.yaw_rad or 0.0
        self.marker.position = np.array([goal.x_m, goal.y_m, GROUND_Z_M + 0.01])
        self.marker.wxyz = np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])
        self.marker.show_axes = goal.yaw_rad is not None
        self.marker.visible = True

    def _text(self, goal: Goal | None) -> str:
        last = self.source.last
        if goal is None:
            ended = self.source.ended
            return "Goal reached." if ended == "reached" else ("No goal." if not ended else f"Goal {ended}.")
        where = f"Going to x = {goal.x_m:.2f} m, y = {goal.y_m:.2f} m"
        if last is None:
            return where + "."
        return f"{where}: {last.phase}, {last.distance_m:.2f} m to go."
