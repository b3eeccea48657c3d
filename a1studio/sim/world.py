"""How far the simulated A1 is from the ideal one: the `sim.*` parameters, world files, and applying them to MuJoCo.

A *world* is one value for every `sim.*` registry parameter: joint damping,
friction loss and armature, the foot contact, actuation latency, IMU and
encoder errors, the trunk's true mass and the bumps of the `rough` terrain.
World files are `presets/worlds/NAME.toml` (or any path) with one `[sim]`
table; `ideal` is models/a1.xml's own physics, `realistic` the real A1's
known imperfections. The controller is never told any of it. A world sets
the joints of any A1 description (`--model`) alike, so runs of different
descriptions in one world compare.

`WorldSlot` writes a world into a live MjModel (joint and body fields, then
`mj_setConst`, then the foot contact, which depends on constants that
`mj_setConst` computes); sensor noise, bias drift and latency live in
`a1studio.sim.imperfections`.

Compliant feet: rubber that hardens as it is squeezed, with the law, its
mapping to MuJoCo's solref/solimp and its inverse in
a1studio.control.foot_rubber (the estimator's model of the same feet). The
fresh rubber's damping c gives the trunk bouncing on its four feet the damping
ratio zeta: c = 2 zeta sqrt(k M / 4), M the robot's mass as the model file
builds it (without a load: the feet stay the same rubber whatever the robot
carries). The elliptic cone with impratio 100 (as MuJoCo Menagerie's A1)
keeps friction from creeping; solimp's d0 = 0.3 keeps the constraint's own
acceleration term (a "virtual mass" d / ((1 - d) w_b), 0.26 kg per foot at
first) small against the ~3 kg each foot carries.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from a1studio.control.foot_rubber import D0, DMAX, MIDPOINT, POWER, solref_for
from a1studio.control.model_facts import foot_geom_ids
from a1studio.params import REGISTRY, WORLDS_DIR, ParamError, Value, validate
from a1studio.resources import named_toml, toml_names
from a1studio.robot import LEG_NAMES

COMPLIANT_IMPRATIO = 100.0  # friction-to-normal impedance ratio with compliant feet
SIM_GROUP = "sim"
BUMP_PREFIX = "rough_bump"  # geoms of the rough terrain (models/scene_rough.xml; not the slope's bump_1, bump_2)


@dataclass(frozen=True)
class WorldConfig:
    """One world: every `sim.*` parameter, in its registry unit."""

    joint_damping_nms_per_rad: float
    abduction_damping_nms_per_rad: float
    joint_friction_nm: float
    armature_kgm2: float
    foot_contact: str  # "stiff" (as the model file has it) or "compliant"
    foot_stiffness_n_per_m: float
    foot_rubber_m: float
    foot_damping_ratio: float
    foot_friction: float
    latency_ticks: float  # whole ticks of the simulation step
    gyro_noise_radps: float
    gyro_bias_walk_radps_per_sqrts: float
    acc_noise_mps2: float
    acc_bias_walk_mps2_per_sqrts: float
    encoder_noise_rad: float
    trunk_mass_scale: float
    bump_height_m: float

    @classmethod
    def from_values(cls, values: Mapping[str, Value]) -> WorldConfig:
        """From registry values (`sim.KEY`); missing keys take the registry's default."""
        sim = validate(world_defaults() | {k: v for k, v in values.items() if k.startswith(SIM_GROUP + ".")})
        by_field: dict[str, Any] = {f.name: sim[f"{SIM_GROUP}.{f.name}"] for f in fields(cls)}  # types: validated
        return cls(**by_field)

    @classmethod
    def default(cls) -> WorldConfig:
        """The default world (the registry's `sim.*` defaults)."""
        return cls.from_values({})

    @property
    def latency(self) -> int:
        """The actuation latency in whole ticks."""
        return int(self.latency_ticks)


def world_defaults() -> dict[str, Value]:
    """The registry's `sim.*` defaults (the default world)."""
    return {s.name: s.default for s in REGISTRY if s.group == SIM_GROUP}


def world_names() -> tuple[str, ...]:
    """The worlds in presets/worlds/, by name."""
    return toml_names(WORLDS_DIR)


def resolve_world(name_or_path: str) -> Path:
    """A world name (file in presets/worlds/) or a path to a TOML file."""
    candidate = named_toml(name_or_path, WORLDS_DIR)
    if candidate is None:
        raise ParamError(
            f"world {name_or_path!r} not found (known worlds: {', '.join(world_names())}, or a path "
            f"to a .toml file with a [sim] table)"
        )
    return candidate


def load_world(name_or_path: str) -> dict[str, Value]:
    """Every `sim.*` value of a world file (keys it leaves out: the default world's)."""
    path = resolve_world(name_or_path)
    try:
        document = tomllib.loads(path.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ParamError(f"{path.name}: not valid TOML ({err})") from None
    stray = sorted(set(document) - {"meta", SIM_GROUP})
    if stray:
        raise ParamError(f"{path.name}: a world file holds only [meta] and [sim], not {', '.join(stray)}")
    table = document.get(SIM_GROUP, {})
    if not isinstance(table, dict):
        raise ParamError(f"{path.name}: 'sim' must be a table like [sim]")
    values = {f"{SIM_GROUP}.{key}": value for key, value in table.items()}
    unknown = sorted(k for k in values if k not in world_defaults())
    if unknown:
        raise ParamError(f"{path.name}: unknown parameter {unknown[0]!r}")
    try:
        merged = world_defaults() | validate(values)
        WorldConfig.from_values(merged)
    except ParamError as err:
        raise ParamError(f"{path.name}: {err}") from None
    return merged


def foot_damping_nms_per_m(stiffness_n_per_m: float, damping_ratio: float, robot_mass_kg: float) -> float:
    """Damping per foot for the trunk bouncing on four feet at `damping_ratio`: 2 zeta sqrt(k M / 4)."""
    return 2.0 * damping_ratio * math.sqrt(stiffness_n_per_m * robot_mass_kg / 4.0)


def robot_calibration(world_values: Mapping[str, Value], robot_mass_kg: float) -> dict[str, Value]:
    """The controller's calibration parameters for a robot in this world: what a careful owner would
    have measured of it (the feet's rubber, the joints' losses). Take it from the *nominal* world: a
    randomised world perturbs the robot, never what its owner believes of it."""
    world = WorldConfig.from_values(world_values)
    compliant = world.foot_contact == "compliant"
    return {
        "estimator.foot_stiffness_n_per_m": world.foot_stiffness_n_per_m if compliant else 0.0,
        "estimator.foot_damping_nspm": foot_damping_nms_per_m(
            world.foot_stiffness_n_per_m, world.foot_damping_ratio, robot_mass_kg
        )
        if compliant
        else 0.0,
        "estimator.foot_rubber_m": world.foot_rubber_m,
        "joints.damping_nms_per_rad": world.joint_damping_nms_per_rad,
        "joints.abduction_damping_nms_per_rad": world.abduction_damping_nms_per_rad,
        "joints.friction_nm": world.joint_friction_nm,
    }


def recompute_constants(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """`mj_setConst` (after changing masses, inertias or armature; MuJoCo issues #609, #764), keeping the
    live state: mj_setConst works from qpos0 and leaves MjData there."""
    saved = (data.time, data.qpos.copy(), data.qvel.copy(), data.act.copy(), data.ctrl.copy())
    mujoco.mj_setConst(model, data)
    data.time, data.qpos[:], data.qvel[:], data.act[:], data.ctrl[:] = saved
    mujoco.mj_forward(model, data)


class WorldSlot:
    """Owns the realism fields of one MjModel. What the model file set is kept, so the
    `stiff` contact and the mass scale always start from it."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model

        def dof(joint: str) -> int:
            return int(model.jnt_dofadr[model.joint(joint).id])

        self.abduction_dofs = np.array([dof(f"{leg}_hip_joint") for leg in LEG_NAMES])
        self.leg_dofs = np.array([dof(f"{leg}_{part}_joint") for leg in LEG_NAMES for part in ("thigh", "calf")])
        self.trunk_id = model.body("trunk").id
        self.feet = list(foot_geom_ids(model))  # the foot spheres, as the controller's facts find them
        self.foot_bodies = [int(model.geom_bodyid[g]) for g in self.feet]
        self._trunk_mass_kg = float(model.body_mass[self.trunk_id])
        payload = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "payload")
        # the robot as the model file builds it, without a load: what the feet's damping is sized for
        self.robot_mass_kg = float(model.body_subtreemass[self.trunk_id]) - (
            float(model.body_mass[payload]) if payload >= 0 else 0.0
        )
        self._trunk_inertia = model.body_inertia[self.trunk_id].copy()
        self._stiff_contact = (
            model.geom_solref[self.feet].copy(),
            model.geom_solimp[self.feet].copy(),
            int(model.opt.cone),
            float(model.opt.impratio),
        )
        self._bumps = [g for g in range(model.ngeom) if (model.geom(g).name or "").startswith(BUMP_PREFIX)]
        self._bump_layout = np.zeros((len(self._bumps), 4))  # x, y, half size x, half size y [m]
        self._bump_heights = np.zeros(len(self._bumps))  # fraction of the bump height

    def apply_bodies(self, world: WorldConfig) -> None:
        """Joint damping, friction loss, armature and the trunk's mass: call `recompute_constants` next."""
        m = self.model
        m.dof_damping[self.leg_dofs] = world.joint_damping_nms_per_rad
        m.dof_damping[self.abduction_dofs] = world.abduction_damping_nms_per_rad
        dofs = np.concatenate([self.abduction_dofs, self.leg_dofs])
        m.dof_frictionloss[dofs] = world.joint_friction_nm
        m.dof_armature[dofs] = world.armature_kgm2
        m.body_mass[self.trunk_id] = self._trunk_mass_kg * world.trunk_mass_scale
        m.body_inertia[self.trunk_id] = self._trunk_inertia * world.trunk_mass_scale
        self._place_bumps(world.bump_height_m)

    def apply_contact(self, world: WorldConfig) -> None:
        """Foot friction and contact (after `recompute_constants`: the mapping uses `body_invweight0`)."""
        m = self.model
        m.geom_priority[self.feet] = 1  # the foot's friction and contact parameters decide
        m.geom_friction[self.feet, 0] = world.foot_friction
        if world.foot_contact == "stiff":
            solref, solimp, cone, impratio = self._stiff_contact
            m.geom_solref[self.feet], m.geom_solimp[self.feet] = solref, solimp
            m.opt.cone, m.opt.impratio = cone, impratio
            return
        damping = foot_damping_nms_per_m(world.foot_stiffness_n_per_m, world.foot_damping_ratio, self.robot_mass_kg)
        for geom, body in zip(self.feet, self.foot_bodies, strict=True):
            m.geom_solref[geom] = solref_for(world.foot_stiffness_n_per_m, damping, float(m.body_invweight0[body, 0]))
            m.geom_solimp[geom] = (D0, DMAX, world.foot_rubber_m, MIDPOINT, POWER)
        m.opt.cone, m.opt.impratio = mujoco.mjtCone.mjCONE_ELLIPTIC, COMPLIANT_IMPRATIO

    # -- the bumps of the rough terrain ----------------------------------------------------------
    def lay_out_bumps(self, seed: int) -> None:
        """Where the bumps of the rough terrain lie (from `seed`): boxes of 8-30 cm scattered over
        x in [-2, 6] m, y in [-2, 2] m, none within the robot's starting footprint."""
        if not self._bumps:
            return
        rng = np.random.default_rng([seed, 0xB0])
        n = len(self._bumps)
        layout = np.zeros((n, 4))
        for i in range(n):
            while True:
                x, y = rng.uniform(-2.0, 6.0), rng.uniform(-2.0, 2.0)
                hx, hy = rng.uniform(0.04, 0.15, size=2)
                if abs(x) > 0.4 + hx or abs(y) > 0.3 + hy:  # clear of the feet at the start
                    break
            layout[i] = (x, y, hx, hy)
        self._bump_layout = layout
        self._bump_heights = rng.uniform(0.3, 1.0, size=n)

    def _place_bumps(self, bump_height_m: float) -> None:
        m = self.model
        for geom, (x, y, hx, hy), fraction in zip(self._bumps, self._bump_layout, self._bump_heights, strict=True):
            hz = max(0.5 * fraction * bump_height_m, 1e-4)
            m.geom_pos[geom] = (x, y, hz if bump_height_m > 0 else -1.0)  # a zero height buries them
            m.geom_size[geom] = (hx, hy, hz)
            m.geom_aabb[geom] = (0.0, 0.0, 0.0, hx, hy, hz)
            m.geom_rbound[geom] = math.sqrt(hx * hx + hy * hy + hz * hz)
