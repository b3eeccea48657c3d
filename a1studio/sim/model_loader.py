"""Load an A1 description (MJCF) with mujoco.MjSpec and put it into a studio scene.

Accepted: an A1 written in the conventions of the public MuJoCo A1
descriptions - bodies `trunk`, `FR_hip`, `FR_thigh`, `FR_calf`, ... and hinge
joints `FR_hip_joint` ... `RL_calf_joint` (see a1studio.control.model_facts
for the leg structure the controller needs), position or motor actuators,
with or without sensors, with or without its mesh files. models/a1.xml goes
through the same path. What the loader does to the robot, in order:

1. Mesh and texture files that do not exist: the visual geoms (contype and
   conaffinity 0) using such a mesh are dropped, with one warning. A
   colliding geom, or one that gives its body its inertia, with a missing
   mesh is an error: collision and inertia are never changed.
2. Every actuator is replaced by a torque motor per leg joint, named like
   the joint without `_joint`, +-33.5 N m, in Unitree's joint order.
3. Keyframes are replaced by `stand`: joints at STAND_Q_RAD, the feet on
   the ground. A trunk without a joint gets a free joint.
4. Added where absent: the `imu` site (trunk origin), the `FR_foot` ...
   sites at the foot centres (the foot touch sensors' zones), the sensors
   the studio reads (imu_quat, imu_gyro, imu_acc, FR_touch ..., FR_hip_tau
   ... joint torque), the push sites on the trunk's faces and the payload
   body on its top face (all from the trunk's geometry). Sensors that read
   the replaced actuators are dropped; the model's other sensors stay.
5. The trunk is attached into the terrain scene (models/scene_*.xml: ground,
   light, 1 ms timestep) - the model's own world (floor, lights, options) is
   not used.

A file that cannot be an A1 raises ModelError with one line naming what is
missing or wrong.
"""

from __future__ import annotations

import contextlib
import logging
import math
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from a1studio.control.model_facts import (
    LEG_JOINTS,
    PAYLOAD_BODY,
    ModelError,
    RobotFacts,
    default_facts,
    foot_geom_ids,
    missing_names,
)
from a1studio.resources import data_dir
from a1studio.robot import JOINT_NAMES, LEG_NAMES, STAND_Q_RAD, TORQUE_LIMIT_NM
from a1studio.sim_extras import PAYLOAD_SIZE_M

log = logging.getLogger(__name__)

MODELS_DIR = data_dir("a1studio.models")
DEFAULT_MODEL = MODELS_DIR / "a1.xml"
TERRAINS = {"flat": "scene_flat.xml", "slope": "scene_slope.xml", "rough": "scene_rough.xml"}
FLOOR_TERRAINS = ("flat", "rough")  # heights are measured from the floor (z = 0), not the bump below
TIMESTEP_S = 0.001  # one physics step per control tick
FOOT_SITE_MARGIN_M = 0.005  # the touch zone reaches this far beyond the foot sphere
FOOT_SITE_TOLERANCE_M = 0.001
VISUAL_RGBA = (0.55, 0.55, 0.6, 1.0)  # a body drawn by its collision shapes
PUSH_FACES = ("front", "back", "left", "right", "top")


def scene_path(terrain: str) -> Path:
    """The scene file of `terrain` (flat, slope, rough); raises ValueError for another name."""
    if terrain not in TERRAINS:
        raise ValueError(f"unknown terrain {terrain!r} (choose from {', '.join(TERRAINS)})")
    return MODELS_DIR / TERRAINS[terrain]


@dataclass(frozen=True)
class LoadedRobot:
    """A compiled model (the robot alone, or in a scene), its derived facts, and what loading it warned about."""

    model: mujoco.MjModel
    facts: RobotFacts
    source: Path
    warnings: tuple[str, ...]


def robot_facts(model_path: str | Path | None = None) -> RobotFacts:
    """The facts of an A1 description (models/a1.xml when None), e.g. for a controller whose robot is elsewhere."""
    return default_facts() if model_path is None else load_robot(model_path).facts


def load_robot(model_path: str | Path | None = None) -> LoadedRobot:
    """The robot alone, prepared as described above (no ground), for its facts; its warnings are
    returned, not logged (the scene that simulates or draws it logs them)."""
    spec, facts, notes, source = _prepare(model_path)
    return LoadedRobot(_compile(spec, source), facts, source, notes)


def load_scene(model_path: str | Path | None = None, terrain: str = "flat") -> LoadedRobot:
    """The robot prepared as described above, standing in the terrain scene; 1 ms timestep.
    What loading it warns about (missing meshes) is logged."""
    path = scene_path(terrain)
    robot, facts, notes, source = _prepare(model_path)
    for note in notes:
        log.warning("model %s: %s", source.name, note)
    scene = mujoco.MjSpec.from_file(str(path))
    scene.option.timestep = TIMESTEP_S
    with _quiet_mujoco():  # MuJoCo warns about attaching without a name prefix; we never save the result
        scene.worldbody.add_frame().attach_body(robot.body("trunk"), "", "")
        model = _compile(scene, source)
    return LoadedRobot(model, facts, source, notes)


# -- preparation -----------------------------------------------------------------------


def _prepare(model_path: str | Path | None) -> tuple[mujoco.MjSpec, RobotFacts, tuple[str, ...], Path]:
    source = Path(model_path) if model_path else DEFAULT_MODEL
    if not source.is_file():
        raise ModelError(f"model {source}: no such file")
    try:
        spec = mujoco.MjSpec.from_file(str(source))
    except Exception as err:  # MuJoCo's parser raises plain ValueError/Exception with multi-line text
        raise ModelError(f"model {source.name}: {_one_line(err)}") from None
    missing = missing_names({b.name for b in spec.bodies}, {j.name for j in spec.joints})
    if missing:
        raise ModelError(f"model {source.name}: not an A1 model: missing {missing}")
    if spec.body(PAYLOAD_BODY) is not None:
        raise ModelError(f"model {source.name}: has a body named {PAYLOAD_BODY!r}; the studio adds its own")
    notes = _drop_missing_assets(spec, source)
    trunk = spec.body("trunk")
    if trunk.parent.name != "world":
        raise ModelError(f"model {source.name}: the trunk must be a child of the worldbody")
    if trunk.first_joint() is None:
        trunk.add_freejoint()
    _torque_motors(spec)
    for key in list(spec.keys):
        spec.delete(key)
    robot = _compile(spec, source)
    try:
        facts = RobotFacts.from_model(robot)
    except ModelError as err:
        raise ModelError(f"model {source.name}: {err}") from None
    box = _trunk_box(robot, source)
    _add_sites_and_sensors(spec, robot, box, source)
    _add_payload(spec, box)
    spec.add_key(name="stand", qpos=np.concatenate([[0.0, 0.0, facts.stand_height_m, 1.0, 0.0, 0.0, 0.0], STAND_Q_RAD]))
    return spec, facts, notes, source


def _compile(spec: mujoco.MjSpec, source: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except Exception as err:
        raise ModelError(f"model {source.name}: {_one_line(err)}") from None


def _one_line(err: Exception) -> str:
    """MuJoCo's (often multi-line) message on one line."""
    return " ".join(line.strip() for line in str(err).splitlines() if line.strip()) or type(err).__name__


@contextlib.contextmanager
def _quiet_mujoco() -> Iterator[None]:
    """Silence MuJoCo's warnings (and its MUJOCO_LOG.TXT) for the duration."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda _message: None)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        mujoco.set_mju_user_warning(previous)


def _split_by_file(assets: list, directory: str, source: Path) -> tuple[set[str], set[str]]:
    """Make the file of every asset that exists absolute (it must still load once the robot sits in a
    scene from another directory); return the names and files of those whose file is missing."""
    base = Path(directory) if Path(directory).is_absolute() else source.parent / directory
    names, files = set(), set()
    for asset in assets:
        if not asset.file:
            continue
        path = Path(asset.file) if Path(asset.file).is_absolute() else base / asset.file
        if path.is_file():
            asset.file = str(path)
        else:
            names.add(asset.name)
            files.add(asset.file)
    return names, files


def _drop_missing_assets(spec: mujoco.MjSpec, source: Path) -> tuple[str, ...]:
    """Step 1 of the module docstring; returns the warnings."""
    return tuple(note for note in (_drop_missing_meshes(spec, source), _drop_missing_textures(spec, source)) if note)


def _drop_missing_meshes(spec: mujoco.MjSpec, source: Path) -> str:
    missing_meshes, missing_files = _split_by_file(list(spec.meshes), spec.meshdir, source)
    if not missing_meshes:
        return ""
    geoms = [g for g in spec.geoms if g.type == mujoco.mjtGeom.mjGEOM_MESH and g.meshname in missing_meshes]
    for geom in geoms:
        if not _is_visual(geom):
            raise ModelError(
                f"model {source.name}: collision geom {geom.name or '(unnamed)'} on "
                f"{geom.parent.name} uses mesh {geom.meshname!r}, whose file is missing"
            )
        if _gives_inertia(spec, geom):
            raise ModelError(
                f"model {source.name}: geom {geom.name or '(unnamed)'} gives {geom.parent.name} "
                f"its inertia and uses mesh {geom.meshname!r}, whose file is missing"
            )
    bare = {geom.parent.name for geom in geoms}
    for geom in geoms:
        spec.delete(geom)
    for mesh in [m for m in spec.meshes if m.name in missing_meshes]:
        spec.delete(mesh)
    drawn = _draw_collision_geoms(spec, bare)
    return (
        f"{len(missing_files)} mesh file(s) not found ({', '.join(sorted(missing_files))}): "
        f"dropped the {len(geoms)} visual geom(s) that use them; collision and inertia unchanged"
        + (f"; the {len(drawn)} bodies left without one are drawn by their collision shapes" if drawn else "")
    )


def _drop_missing_textures(spec: mujoco.MjSpec, source: Path) -> str:
    missing_textures, missing_files = _split_by_file(list(spec.textures), spec.texturedir, source)
    if not missing_textures:
        return ""
    for texture in [x for x in spec.textures if x.name in missing_textures]:
        spec.delete(texture)
    for material in spec.materials:
        material.textures = ["" if name in missing_textures else name for name in material.textures]
    return f"{len(missing_files)} texture file(s) not found ({', '.join(sorted(missing_files))}): drawn without them"


def _is_visual(geom: mujoco.MjsGeom) -> bool:
    return not (geom.contype or geom.conaffinity)


def _draw_collision_geoms(spec: mujoco.MjSpec, body_names: set[str]) -> list[str]:
    """Bodies left without a visual geom get a massless, non-colliding copy of each collision geom
    (drawn in group 2, as visual geoms are), so the page still shows them. Returns those bodies."""
    drawn = []
    for name in sorted(body_names):
        body = spec.body(name)
        if any(_is_visual(g) for g in body.geoms):
            continue
        for geom in [g for g in body.geoms if not _is_visual(g)]:
            copy = body.add_geom(
                type=geom.type,
                size=geom.size,
                pos=geom.pos,
                quat=geom.quat,
                fromto=geom.fromto,
                meshname=geom.meshname,
                contype=0,
                conaffinity=0,
                group=2,
                mass=0,
                density=0,
                rgba=VISUAL_RGBA,
            )
            copy.alt = geom.alt
            if geom.frame is not None:
                copy.set_frame(geom.frame)
        drawn.append(name)
    return drawn


def _gives_inertia(spec: mujoco.MjSpec, geom: mujoco.MjsGeom) -> bool:
    mode = spec.compiler.inertiafromgeom
    from_geoms = mode == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_TRUE or (
        mode == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_AUTO and not geom.parent.explicitinertial
    )
    massless = geom.mass == 0 or (math.isnan(geom.mass) and geom.density == 0)
    return from_geoms and not massless


def _torque_motors(spec: mujoco.MjSpec) -> None:
    """Step 2: replace every actuator (and the sensors that read actuators) by the A1's torque motors."""
    for sensor in [s for s in spec.sensors if s.objtype == mujoco.mjtObj.mjOBJ_ACTUATOR]:
        spec.delete(sensor)
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for name, joint in zip(JOINT_NAMES, LEG_JOINTS, strict=True):
        motor = spec.add_actuator(name=name, target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        motor.set_to_motor()
        motor.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        motor.ctrlrange = [-TORQUE_LIMIT_NM, TORQUE_LIMIT_NM]


def _trunk_box(robot: mujoco.MjModel, source: Path) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) corners [m, trunk frame] of the trunk's colliding geoms (all its geoms if none collide)."""
    trunk = robot.body("trunk").id
    geoms = [g for g in range(robot.ngeom) if robot.geom_bodyid[g] == trunk]
    colliding = [g for g in geoms if robot.geom_contype[g] or robot.geom_conaffinity[g]]
    if not geoms:
        raise ModelError(f"model {source.name}: the trunk has no geometry to put the payload and push points on")
    corner_list: list[np.ndarray] = []
    for g in colliding or geoms:
        centre, half = robot.geom_aabb[g, :3], robot.geom_aabb[g, 3:]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, robot.geom_quat[g])
        for signs in np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).T.reshape(-1, 3):
            corner_list.append(robot.geom_pos[g] + rot.reshape(3, 3) @ (centre + signs * half))
    corners = np.array(corner_list)
    return corners.min(axis=0), corners.max(axis=0)


def _add_sites_and_sensors(
    spec: mujoco.MjSpec, robot: mujoco.MjModel, box: tuple[np.ndarray, np.ndarray], source: Path
) -> None:
    """Step 4 for the IMU, the feet and the push points."""
    trunk = spec.body("trunk")
    imu = spec.site("imu")
    if imu is None:
        trunk.add_site(name="imu", pos=[0, 0, 0], size=[0.01, 0, 0])
    elif imu.parent.name != "trunk" or np.abs(np.asarray(imu.quat) - [1, 0, 0, 0]).max() > 1e-9:
        raise ModelError(f"model {source.name}: site imu must be on the trunk, with the trunk's axes")
    for leg, foot in zip(LEG_NAMES, foot_geom_ids(robot), strict=True):
        body = spec.body(robot.body(int(robot.geom_bodyid[foot])).name)
        centre = robot.geom_pos[foot]
        site = spec.site(f"{leg}_foot")
        if site is None:
            body.add_site(
                name=f"{leg}_foot",
                pos=centre,
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[robot.geom_size[foot, 0] + FOOT_SITE_MARGIN_M, 0, 0],
                rgba=[0, 0, 0, 0],
            )
        elif site.parent.name != body.name or np.abs(np.asarray(site.pos) - centre).max() > FOOT_SITE_TOLERANCE_M:
            raise ModelError(
                f"model {source.name}: site {leg}_foot must sit at the foot's centre on {body.name} "
                "(the foot touch sensor reads contacts there)"
            )
    lower, upper = box
    faces = {
        "front": (upper[0], 0, 0),
        "back": (lower[0], 0, 0),
        "left": (0, upper[1], 0),
        "right": (0, lower[1], 0),
        "top": (0, 0, upper[2]),
    }
    for face in PUSH_FACES:
        if spec.site(f"push_{face}") is None:
            trunk.add_site(name=f"push_{face}", pos=faces[face], size=[0.005, 0, 0])
    wanted = [
        ("imu_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT, mujoco.mjtObj.mjOBJ_SITE, "imu"),
        ("imu_gyro", mujoco.mjtSensor.mjSENS_GYRO, mujoco.mjtObj.mjOBJ_SITE, "imu"),
        ("imu_acc", mujoco.mjtSensor.mjSENS_ACCELEROMETER, mujoco.mjtObj.mjOBJ_SITE, "imu"),
    ]
    wanted += [
        (f"{leg}_touch", mujoco.mjtSensor.mjSENS_TOUCH, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_foot") for leg in LEG_NAMES
    ]
    wanted += [
        (f"{name}_tau", mujoco.mjtSensor.mjSENS_JOINTACTFRC, mujoco.mjtObj.mjOBJ_JOINT, joint)
        for name, joint in zip(JOINT_NAMES, LEG_JOINTS, strict=True)
    ]
    for name, kind, objtype, objname in wanted:
        sensor = spec.sensor(name)
        if sensor is not None and (sensor.type, sensor.objtype, sensor.objname) == (kind, objtype, objname):
            continue
        if sensor is not None:
            spec.delete(sensor)
        spec.add_sensor(name=name, type=kind, objtype=objtype, objname=objname)


def _add_payload(spec: mujoco.MjSpec, box: tuple[np.ndarray, np.ndarray]) -> None:
    """Step 4 for the payload: a body at the centre of the trunk's top face, its mount point
    (a1studio.sim.payload sets its mass, size and place); empty: 1 mg, invisible."""
    body = spec.body("trunk").add_body(
        name=PAYLOAD_BODY,
        pos=[0, 0, box[1][2]],
        ipos=[0, 0, 0],
        mass=1e-6,
        inertia=[1e-9, 1e-9, 1e-9],
        explicitinertial=True,
    )
    body.add_geom(
        name=PAYLOAD_BODY,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=np.asarray(PAYLOAD_SIZE_M) / 2,
        contype=0,
        conaffinity=0,
        group=2,
        rgba=[0.9, 0.6, 0.1, 0.0],
        mass=0,
    )
