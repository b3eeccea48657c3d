"""A load strapped to the A1's back, changed at run time.

The payload is a body welded to the trunk (see models/a1.xml). Its mass,
position and box inertia are written into the MjModel and `mj_setConst`
recomputes the derived quantities (subtree masses, ...), without which they
stay stale (MuJoCo issues #609, #764); mj_setConst also moves MjData to
qpos0, so the live state is saved and restored around it. Offsets are in the trunk frame, from
the default spot on the back, in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from a1studio.sim.world import recompute_constants

EMPTY_MASS_KG = 1e-6
DEFAULT_SIZE_M = (0.20, 0.15, 0.08)  # full box size of the load, x y z


@dataclass(frozen=True)
class Payload:
    mass_kg: float = 0.0
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size_m: tuple[float, float, float] = DEFAULT_SIZE_M

    def box_inertia_kgm2(self) -> np.ndarray:
        """Principal inertia of a solid box of this mass and size."""
        a, b, c = self.size_m
        m = max(self.mass_kg, EMPTY_MASS_KG)
        return m / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])


class PayloadSlot:
    """Owns the payload body of one MjModel."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "payload")
        self.geom_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "payload")
        trunk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "trunk_visual")
        self._trunk_top_m = float(model.geom_size[trunk][2])
        self._rgba = np.array([0.9, 0.6, 0.1, 1.0])
        self.current = Payload()

    def default_spot_m(self, payload: Payload) -> np.ndarray:
        """Centre of a load resting on the trunk's top face, trunk frame [m]."""
        return np.array([0.0, 0.0, self._trunk_top_m + payload.size_m[2] / 2])

    def apply(self, data: mujoco.MjData, payload: Payload) -> None:
        m = self.model
        m.body_pos[self.body_id] = self.default_spot_m(payload) + np.asarray(payload.offset_m)
        m.body_mass[self.body_id] = max(payload.mass_kg, EMPTY_MASS_KG)
        m.body_inertia[self.body_id] = payload.box_inertia_kgm2()
        m.body_ipos[self.body_id] = 0.0
        m.geom_size[self.geom_id] = np.asarray(payload.size_m) / 2
        self._rgba[3] = 1.0 if payload.mass_kg > 0 else 0.0
        m.geom_rgba[self.geom_id] = self._rgba
        recompute_constants(m, data)
        self.current = payload
