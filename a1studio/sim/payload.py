"""A load strapped to the A1's back, changed at run time (the MuJoCo side of `sim_extras.Payload`).

The payload is a body welded to the trunk at the centre of the trunk's top
face (placed there by a1studio.sim.model_loader; it never moves, so any copy
of the model knows the mount). Its mass, centre (COM and box, within that
body) and box inertia are written into the MjModel and `mj_setConst`
recomputes the derived quantities (subtree masses, ...), without which they
stay stale (MuJoCo issues #609, #764); mj_setConst also moves MjData to
qpos0, so the live state is saved and restored around it. Offsets are in the trunk frame, from
the default spot on the back, in metres.
"""

from __future__ import annotations

import mujoco
import numpy as np

from a1studio.sim.world import recompute_constants
from a1studio.sim_extras import EMPTY_MASS_KG, Payload


class PayloadSlot:
    """Owns the payload body of one MjModel."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "payload")
        self.geom_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "payload")
        self._mount_m = model.body_pos[self.body_id].copy()  # the trunk's top face (never moved)
        self._rgba = np.array([0.9, 0.6, 0.1, 1.0])
        self.current = Payload()

    def default_spot_m(self, payload: Payload) -> np.ndarray:
        """Centre of a load resting on the trunk's top face, trunk frame [m]."""
        return self._mount_m + np.array([0.0, 0.0, payload.size_m[2] / 2])

    def apply(self, data: mujoco.MjData, payload: Payload) -> None:
        """Write `payload` into the model (mass, box inertia, position) and recompute its derived quantities, keeping
        the live state."""
        m = self.model
        # The body stays at its mount; the load's centre (its COM and box) moves within it.
        centre = self.default_spot_m(payload) + np.asarray(payload.offset_m) - self._mount_m
        m.body_mass[self.body_id] = max(payload.mass_kg, EMPTY_MASS_KG)
        m.body_inertia[self.body_id] = payload.box_inertia_kgm2()
        m.body_ipos[self.body_id] = centre
        m.geom_pos[self.geom_id] = centre
        m.geom_size[self.geom_id] = np.asarray(payload.size_m) / 2
        self._rgba[3] = 1.0 if payload.mass_kg > 0 else 0.0
        m.geom_rgba[self.geom_id] = self._rgba
        recompute_constants(m, data)
        self.current = payload
