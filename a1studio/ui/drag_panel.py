"""Drag to push (the embedded simulation only): Ctrl-drag on the trunk pulls it with a spring toward the cursor.

As in MuJoCo's own viewer: a Ctrl (Cmd) left-drag that starts on the trunk
grabs the point under the cursor (kept in the trunk frame, so it moves with
the robot); while held, `Session.drag` holds a spring from that point to
the cursor (viser's drag-plane point, world frame) of stiffness
`drag.stiffness_n_per_m`, capped at `drag.max_force_n`; the scene draws the
spring's force as the arrow `/drag` (from the grabbed point, 1 m per
`DRAG_M_PER_N` N). Mouse-up, or the browser leaving, lets go. The trunk is
picked through `/trunk/grab`, a see-through box the size of the trunk that
the trunk frame carries; without Ctrl, drags orbit the camera as before.
"""

from __future__ import annotations

import threading
from typing import Literal

import numpy as np
import viser

from a1studio.control.rotation import quat_to_rot
from a1studio.session import Frame, Session
from a1studio.ui.widgets import Guard

DRAG_M_PER_N = 0.003
DRAG_RGB = (200, 40, 200)
TRUNK_BOX_M = (0.27, 0.19, 0.11)  # the A1 trunk's box (models/a1.xml), the grab target
MODIFIER: Literal["cmd/ctrl"] = "cmd/ctrl"


def to_trunk(point_m: np.ndarray, frame: Frame) -> tuple[float, float, float]:
    """A world point [m] in the trunk frame of `frame`'s pose."""
    local = quat_to_rot(frame.qpos[3:7]).T @ (np.asarray(point_m, float) - frame.qpos[:3])
    return float(local[0]), float(local[1]), float(local[2])


class DragBlock:
    """The grab box on the trunk, the drag callbacks and the spring's arrow."""

    def __init__(self, server: viser.ViserServer, session: Session, guard: Guard):
        self.server, self.session, self.guard = server, session, guard
        server.gui.add_markdown(
            "**Ctrl-drag** (Cmd on a Mac) on the trunk pulls it toward the cursor with a "
            "spring; let go of the mouse to release."
        )
        self.grab = server.scene.add_box(
            "/trunk/grab",
            color=(255, 255, 255),
            dimensions=TRUNK_BOX_M,
            opacity=0.0,
            cast_shadow=False,
            receive_shadow=False,
        )
        self.arrow = server.scene.add_arrows(
            "/drag",
            np.zeros((1, 2, 3)),
            DRAG_RGB,
            shaft_radius=0.01,
            head_radius=0.025,
            head_length=0.05,
            visible=False,
        )
        self._lock = threading.Lock()
        self._holder: int | None = None  # the browser holding the trunk
        self._point_trunk_m: tuple[float, float, float] | None = None
        self.grab.on_drag("left", modifier=MODIFIER)(self._on_drag)
        server.on_client_disconnect(lambda client: self.release(client.client_id))

    async def _on_drag(self, event: viser.SceneNodeDragEvent[viser.BoxHandle]) -> None:
        self.guard(
            "drag to push",
            lambda e: self.handle(e.client_id, e.phase, e.start_position, e.end_position),
        )(event)

    def handle(
        self, client_id: int, phase: str, grabbed_m: tuple[float, float, float], cursor_m: tuple[float, float, float]
    ) -> None:
        """One drag event: "start" grabs the point `grabbed_m` (world), "update" moves the spring's other end to
        `cursor_m` (world), "end" lets go."""
        if phase == "end":
            self.release(client_id)
            return
        with self._lock:
            if phase == "start" or self._holder is None:
                self._holder, self._point_trunk_m = client_id, to_trunk(np.array(grabbed_m), self.session.frame)
            elif self._holder != client_id:
                return  # another browser holds the trunk
            point = self._point_trunk_m
        assert point is not None
        self.session.drag(point, (float(cursor_m[0]), float(cursor_m[1]), float(cursor_m[2])))

    def release(self, client_id: int) -> None:
        """Let go if `client_id` holds the trunk."""
        with self._lock:
            if self._holder != client_id:
                return
            self._holder = self._point_trunk_m = None
        self.session.release_drag()

    @property
    def held(self) -> bool:
        """Whether a browser holds the trunk."""
        return self._holder is not None

    def draw(self, frame: Frame) -> None:
        """The spring's arrow from `frame` (on the page's loop, in the scene's window)."""
        if frame.drag is None:
            self.arrow.visible = False
            return
        point, force = frame.drag
        self.arrow.points = np.array([[point, point + DRAG_M_PER_N * force]], np.float32)
        self.arrow.visible = True
