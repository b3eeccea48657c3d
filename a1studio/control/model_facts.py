"""What the controller knows about the robot's body, derived from its MuJoCo model at start.

`RobotFacts.from_model(model)` reads an A1 MjModel (names as in the public
MuJoCo A1 descriptions: bodies `trunk`, `FR_hip`, `FR_thigh`, `FR_calf`, ...,
hinge joints `FR_hip_joint`, ...) and returns the figures the compiled
control path needs, as plain arrays:

- `leg_geometry` (4, 6), per leg FR, FL, RR, RL: the hip (abduction) joint
  in the trunk frame [m], the thigh joint's sideways offset from it [m,
  signed: + left], the thigh and calf lengths [m] (thigh joint -> calf joint
  -> foot centre, straight down each link's -z at zero angles). Columns are
  named by HIP_X ... CALF_LENGTH.
- `leg_links` (4, 3, 4): per leg and link (hip, thigh, calf) its mass [kg]
  and centre of mass [m] in the link's own frame (columns MASS, COM_X,
  COM_Y, COM_Z). Bodies fixed to a link without a joint of their own (a
  foot body, a rotor) are lumped into it.
- `foot_radius_m`: radius of the foot sphere (the lowest sphere of each calf).
- the whole robot (without the payload) at the stand pose STAND_Q_RAD:
  `mass_kg`, `com_body_m` (3,) and `inertia_body_kgm2` (3, 3, about the
  COM), trunk frame; and `stand_height_m`, the trunk origin's height with
  the feet on flat ground at that pose.

The leg model the controller uses: abduction about the trunk's x axis, thigh
and calf about y, every joint at its body's origin, link frames aligned with
the trunk at zero angles, and the 12 joints in qpos[7:19] in Unitree's
order. A model that is not like that raises ModelError with one line naming
what is missing or wrong.

The registry's `model.*` parameters (nominal mass, COM, inertia) are what the
controller *believes* about the whole robot, and stay tunable: their
defaults are these derived figures. `nominal_values()` gives them as
registry values; whoever builds the parameter values for a loaded model puts
them between the registry defaults and a preset (`defaults() |
facts.nominal_values() | preset | overrides`). The registry's own literal
defaults are the figures of models/a1.xml (a test keeps them equal), so a
controller built without a model believes the default A1. The link geometry,
the leg masses and COMs and the foot radius are not parameters: they are
what the robot is, and come only from its model.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import mujoco
import numpy as np

from a1studio.robot import JOINT_NAMES, LEG_NAMES, STAND_Q_RAD

LINKS = ("hip", "thigh", "calf")
LEG_BODIES = tuple(f"{leg}_{link}" for leg in LEG_NAMES for link in LINKS)
LEG_JOINTS = tuple(f"{name}_joint" for name in JOINT_NAMES)
REQUIRED_BODIES = ("trunk",) + LEG_BODIES
PAYLOAD_BODY = "payload"  # the studio's load on the back; never part of the robot's own figures
HIP_X, HIP_Y, HIP_Z, THIGH_OFFSET_Y, THIGH_LENGTH, CALF_LENGTH = range(6)
MASS, COM_X, COM_Y, COM_Z = range(4)
JOINT_AXES = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 1.0, 0.0))  # hip, thigh, calf, in the link frame
OFFSET_TOLERANCE_M = 1e-4
ROTATION_TOLERANCE = 1e-6
MAX_LISTED = 6  # missing names listed in an error before "and N more"


class ModelError(ValueError):
    """A robot model the controller cannot drive as an A1 (one line)."""


def missing_names(bodies: set[str], joints: set[str]) -> str:
    """What of the A1's required bodies and joints a model lacks, as one readable phrase ("" if nothing)."""
    missing = [f"body {name}" for name in REQUIRED_BODIES if name not in bodies]
    missing += [f"joint {name}" for name in LEG_JOINTS if name not in joints]
    if len(missing) > MAX_LISTED:
        return ", ".join(missing[:MAX_LISTED]) + f" and {len(missing) - MAX_LISTED} more"
    return ", ".join(missing)


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class RobotFacts:
    """The robot's body as the controller sees it (see the module docstring for frames and units)."""

    leg_geometry: np.ndarray
    leg_links: np.ndarray
    foot_radius_m: float
    mass_kg: float
    com_body_m: np.ndarray
    inertia_body_kgm2: np.ndarray
    stand_height_m: float
    nominal_feet_xy_m: np.ndarray = field(init=False)  # (4, 2) under the thigh joints, zero abduction [m]

    def __post_init__(self) -> None:
        feet = self.leg_geometry[:, [HIP_X, HIP_Y]].copy()
        feet[:, 1] += self.leg_geometry[:, THIGH_OFFSET_Y]
        object.__setattr__(self, "nominal_feet_xy_m", _readonly(feet))

    def nominal_values(self) -> dict[str, float]:
        """The registry's `model.*` values that describe this robot."""
        com, inertia = self.com_body_m, self.inertia_body_kgm2
        return {
            "model.mass_kg": float(self.mass_kg),
            "model.com_x_m": float(com[0]),
            "model.com_y_m": float(com[1]),
            "model.com_z_m": float(com[2]),
            "model.ixx_kgm2": float(inertia[0, 0]),
            "model.iyy_kgm2": float(inertia[1, 1]),
            "model.izz_kgm2": float(inertia[2, 2]),
            "model.ixy_kgm2": float(inertia[0, 1]),
            "model.ixz_kgm2": float(inertia[0, 2]),
            "model.iyz_kgm2": float(inertia[1, 2]),
        }

    @classmethod
    def from_model(cls, model: mujoco.MjModel) -> RobotFacts:
        """Derive the facts from a compiled A1 model; ModelError if it is not one."""
        bodies = {model.body(i).name for i in range(model.nbody)}
        joints = {model.joint(i).name for i in range(model.njnt)}
        missing = missing_names(bodies, joints)
        if missing:
            raise ModelError(f"not an A1 model: missing {missing}")
        reader = _ModelReader(model)
        return reader.facts()


class _ModelReader:
    """Walks one compiled model; collects every structural problem before raising."""

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        self.data = mujoco.MjData(model)
        self.trunk = model.body("trunk").id
        self.body_ids = np.array([model.body(name).id for name in LEG_BODIES]).reshape(4, 3)
        self.problems: list[str] = []

    def facts(self) -> RobotFacts:
        self._check_joints()
        self.pose(np.zeros(12))
        geometry, foot_geoms, radius = self._leg_geometry()
        links = self._leg_links()
        if self.problems:
            raise ModelError("not an A1 model the controller can drive: " + "; ".join(self.problems))
        self.pose(STAND_Q_RAD)
        mass, com, inertia = self._whole_robot()
        feet_z = [self._in_trunk(self.data.geom_xpos[g])[2] for g in foot_geoms]
        return RobotFacts(
            _readonly(geometry),
            _readonly(links),
            radius,
            mass,
            _readonly(com),
            _readonly(inertia),
            radius - min(feet_z),
        )

    # -- structure -----------------------------------------------------------------
    def _check_joints(self) -> None:
        m = self.model
        free = m.body_jntadr[self.trunk]
        if free < 0 or m.jnt_type[free] != mujoco.mjtJoint.mjJNT_FREE or m.jnt_qposadr[free] != 0:
            self.problems.append("the trunk needs a free joint, first in qpos")
        if m.nq != 19 or m.nv != 18:
            self.problems.append(f"expected a free trunk and 12 leg joints (nq 19, nv 18), got nq {m.nq}, nv {m.nv}")
        for index, name in enumerate(LEG_JOINTS):
            j = m.joint(name).id
            body = int(self.body_ids.flat[index])
            axis = np.array(JOINT_AXES[index % 3])
            if m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE:
                self.problems.append(f"{name} must be a hinge")
            elif m.jnt_bodyid[j] != body:
                self.problems.append(f"{name} must belong to body {LEG_BODIES[index]}")
            elif np.abs(m.jnt_axis[j] - axis).max() > ROTATION_TOLERANCE:
                self.problems.append(f"{name} axis must be {tuple(axis)}, got {tuple(np.round(m.jnt_axis[j], 4))}")
            elif np.abs(m.jnt_pos[j]).max() > OFFSET_TOLERANCE_M:
                self.problems.append(f"{name} must sit at its body's origin")
            elif m.jnt_qposadr[j] != 7 + index:
                self.problems.append("the leg joints must come in the order FR, FL, RR, RL x (hip, thigh, calf)")
                break
        for leg in range(4):
            parent = self.trunk
            for link in range(3):
                body = int(self.body_ids[leg, link])
                if m.body_parentid[body] != parent:
                    self.problems.append(f"{LEG_BODIES[3 * leg + link]} must be a child of {m.body(parent).name}")
                parent = body

    def pose(self, q12: np.ndarray) -> None:
        """Trunk at the world origin, level; legs at q12; kinematics only."""
        d = self.data
        d.qpos[:] = self.model.qpos0
        d.qpos[:7] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
        d.qpos[7:19] = q12
        mujoco.mj_kinematics(self.model, d)

    def _in_trunk(self, point: np.ndarray) -> np.ndarray:
        d = self.data
        return d.xmat[self.trunk].reshape(3, 3).T @ (point - d.xpos[self.trunk])

    def _in_body(self, body: int, point: np.ndarray) -> np.ndarray:
        d = self.data
        return d.xmat[body].reshape(3, 3).T @ (point - d.xpos[body])

    def _leg_geometry(self) -> tuple[np.ndarray, list[int], float]:
        d, geometry, foot_geoms, radii = self.data, np.zeros((4, 6)), [], []
        trunk_rot = d.xmat[self.trunk].reshape(3, 3)
        for leg, name in enumerate(LEG_NAMES):
            hip, thigh, calf = (int(b) for b in self.body_ids[leg])
            for body in (hip, thigh, calf):
                if np.abs(d.xmat[body].reshape(3, 3) - trunk_rot).max() > ROTATION_TOLERANCE:
                    self.problems.append(f"{self.model.body(body).name} must be aligned with the trunk at zero angles")
            thigh_offset = self._in_body(hip, d.xpos[thigh])
            calf_offset = self._in_body(thigh, d.xpos[calf])
            if abs(thigh_offset[0]) > OFFSET_TOLERANCE_M or abs(thigh_offset[2]) > OFFSET_TOLERANCE_M:
                self.problems.append(f"{name}_thigh must sit straight beside the hip joint (offset x, z = 0)")
            if abs(calf_offset[0]) > OFFSET_TOLERANCE_M or abs(calf_offset[1]) > OFFSET_TOLERANCE_M:
                self.problems.append(f"{name}_calf must sit straight below the thigh joint")
            foot = self.foot_geom(calf)
            if foot < 0:
                self.problems.append(f"{name}_calf has no foot: a colliding sphere geom at its lower end")
                continue
            foot_offset = self._in_body(calf, d.geom_xpos[foot])
            if abs(foot_offset[0]) > OFFSET_TOLERANCE_M or abs(foot_offset[1]) > OFFSET_TOLERANCE_M:
                self.problems.append(f"{name} foot must sit straight below the calf joint")
            geometry[leg, HIP_X : HIP_Z + 1] = self._in_trunk(d.xpos[hip])
            geometry[leg, THIGH_OFFSET_Y] = thigh_offset[1]
            geometry[leg, THIGH_LENGTH] = -calf_offset[2]
            geometry[leg, CALF_LENGTH] = -foot_offset[2]
            foot_geoms.append(foot)
            radii.append(float(self.model.geom_size[foot, 0]))
        if radii and max(radii) - min(radii) > OFFSET_TOLERANCE_M:
            sizes = ", ".join(f"{r:g}" for r in radii)
            self.problems.append(f"the feet must be spheres of one size, got radii {sizes} m")
        return geometry, foot_geoms, float(np.mean(radii)) if radii else 0.0

    def foot_geom(self, calf: int) -> int:
        """The lowest colliding sphere of the calf and the bodies fixed to it; -1 if none."""
        m, best, lowest = self.model, -1, np.inf
        for geom in range(m.ngeom):
            collides = bool(m.geom_contype[geom] or m.geom_conaffinity[geom])
            if m.geom_type[geom] != mujoco.mjtGeom.mjGEOM_SPHERE or not collides:
                continue
            if self._link_of(int(m.geom_bodyid[geom])) != calf:
                continue
            z = self._in_body(calf, self.data.geom_xpos[geom])[2]
            if z < lowest:
                best, lowest = geom, z
        return best

    def _link_of(self, body: int) -> int:
        """The leg body, trunk or payload a body is fixed to (itself if it has a joint or is one of them)."""
        m, named = self.model, set(self.body_ids.flat) | {self.trunk}
        while body not in named and m.body_jntnum[body] == 0 and m.body(body).name != PAYLOAD_BODY and body != 0:
            body = int(m.body_parentid[body])
        return body

    def _leg_links(self) -> np.ndarray:
        m, d, links = self.model, self.data, np.zeros((4, 3, 4))
        for leg in range(4):
            for link in range(3):
                owner = int(self.body_ids[leg, link])
                members = [b for b in range(1, m.nbody) if self._link_of(b) == owner]
                mass = float(sum(m.body_mass[b] for b in members))
                if mass <= 0:
                    self.problems.append(f"{m.body(owner).name} has no mass")
                    continue
                com_world = np.sum([m.body_mass[b] * d.xipos[b] for b in members], axis=0) / mass
                links[leg, link, MASS] = mass
                links[leg, link, COM_X : COM_Z + 1] = self._in_body(owner, com_world)
        return links

    def _robot_bodies(self) -> list[int]:
        """The trunk and everything under it, except the payload and what hangs from it."""
        m, bodies = self.model, []
        for body in range(1, m.nbody):
            b = body
            while b not in (0, self.trunk) and m.body(b).name != PAYLOAD_BODY:
                b = int(m.body_parentid[b])
            if b == self.trunk:
                bodies.append(body)
        return bodies

    def _whole_robot(self) -> tuple[float, np.ndarray, np.ndarray]:
        """Mass, COM and inertia about the COM (trunk frame) of the robot at the current pose."""
        m, d = self.model, self.data
        bodies = self._robot_bodies()
        masses = m.body_mass[bodies]
        mass = float(masses.sum())
        points = np.array([self._in_trunk(d.xipos[b]) for b in bodies])
        com = masses @ points / mass
        trunk_rot = d.xmat[self.trunk].reshape(3, 3)
        inertia = np.zeros((3, 3))
        for body, body_mass, point in zip(bodies, masses, points, strict=True):
            rot = trunk_rot.T @ d.ximat[body].reshape(3, 3)
            r = point - com
            inertia += rot @ np.diag(m.body_inertia[body]) @ rot.T + body_mass * (r @ r * np.eye(3) - np.outer(r, r))
        return mass, com, inertia


def foot_geom_ids(model: mujoco.MjModel) -> tuple[int, ...]:
    """The foot sphere geom of each leg (FR, FL, RR, RL) of a model `RobotFacts.from_model` accepts."""
    reader = _ModelReader(model)
    reader.pose(np.zeros(12))
    return tuple(reader.foot_geom(int(reader.body_ids[leg, 2])) for leg in range(4))


@functools.cache
def default_facts() -> RobotFacts:
    """The facts of models/a1.xml (loaded once per process): the robot a controller built without a model drives."""
    from a1studio.sim.model_loader import load_robot

    return load_robot().facts
