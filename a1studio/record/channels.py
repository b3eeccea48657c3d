"""The channels of a recording, written once, by name (as `telemetry.TELEMETRY_FIELDS`).

A recorded tick is one flat row of numbers. `CAPTURE_FIELDS` names its
columns in capture order (units in the names: `_m`, `_mps`, `_rad`,
`_radps`, `_mps2`, `_radps2`, `_n`, `_nm`, `_s`, `_us`); `a1studio.record.capture`
fills a row in exactly this order. Columns marked in `STRING_COLUMNS` hold a
code of the recording's string table (a gait, a QP status, a source).

`TICK_CHANNELS` cut the row into MCAP channels. Each is a JSON-schema
channel whose message is a flat object {column: value}, except the pose
channels, which use Foxglove's well-known schemas (JSON encoding) so the
trunk's frames show in Foxglove's 3D panel:

- `/trunk/pose` (foxglove.PoseInFrame, frame `world`): the true trunk pose
  in a simulation, the estimate on a real robot;
- `/trunk/pose_estimated` (foxglove.PoseInFrame): the estimator's pose
  (odometry frame, orientation from the IMU);
- `/tf` (foxglove.FrameTransforms): world -> `trunk`, `trunk_estimated`,
  `trunk_desired` (desired position and yaw).

Event channels (`EVENT_CHANNELS`) hold one message per event; `/inputs`
holds every timed input the run took, exactly (what `a1studio resim`
replays). Frames: world (the simulation's, or the odometry frame on
hardware); joints in Unitree's order FR, FL, RR, RL x (hip, thigh, calf).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from a1studio.robot import JOINT_NAMES, LEG_NAMES

XYZ = ("x", "y", "z")
AXES6 = ("x", "y", "z", "roll", "pitch", "yaw")


def _xyz(prefix: str, unit: str) -> tuple[str, ...]:
    return tuple(f"{prefix}_{a}_{unit}" for a in XYZ)


def _six(prefix: str, linear: str, angular: str) -> tuple[str, ...]:
    return tuple(f"{prefix}_{a}_{linear if a in XYZ else angular}" for a in AXES6)


def _joints(prefix: str, unit: str) -> tuple[str, ...]:
    return tuple(f"{prefix}_{j}_{unit}" for j in JOINT_NAMES)


def _legs(prefix: str, unit: str = "") -> tuple[str, ...]:
    return tuple(f"{prefix}_{leg}" + (f"_{unit}" if unit else "") for leg in LEG_NAMES)


def _legs_xyz(prefix: str, unit: str) -> tuple[str, ...]:
    return tuple(f"{prefix}_{leg}_{a}_{unit}" for leg in LEG_NAMES for a in XYZ)


QUAT = ("qw", "qx", "qy", "qz")

# (field, columns) in capture order: `capture.tick_parts` returns one part per field.
CAPTURE_FIELDS: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "scalars",
        (
            "tick",
            "sim_time_s",
            "armed",
            "controller_us",
            "exchange_us",
            "cmd_vx_mps",
            "cmd_vy_mps",
            "cmd_wz_radps",
            "cmd_height_m",
            "cmd_gait",
            "cmd_source",
            "adaptive",
            "qp_status",
            "qp_solved",
            "ref_qp_status",
            "saturated_joints",
            "desired_yaw_rad",
            "desired_height_m",
            "est_height_m",
        ),
    ),
    ("true_pos", _xyz("true_pos", "m")),
    ("true_quat", tuple(f"true_{q}" for q in QUAT)),
    ("true_linvel", _xyz("true_vel", "mps")),
    ("true_angvel", _xyz("true_omega", "radps")),
    ("est_pos", _xyz("est_pos", "m")),
    ("est_quat", tuple(f"est_{q}" for q in QUAT)),
    ("est_vel", _xyz("est_vel", "mps")),
    ("desired_pos", _xyz("desired_pos", "m")),
    ("q", _joints("q", "rad")),
    ("dq", _joints("dq", "radps")),
    ("tau_est", _joints("tau", "nm")),
    ("gyro", _xyz("gyro", "radps")),
    ("acc", _xyz("acc", "mps2")),
    ("foot_force", _legs("foot_force", "n")),
    ("contact", _legs("contact")),
    ("footholds", _legs_xyz("foothold", "m")),
    ("q_des", _joints("q_des", "rad")),
    ("dq_des", _joints("dq_des", "radps")),
    ("kp", _joints("kp", "nm_per_rad")),
    ("kd", _joints("kd", "nms_per_rad")),
    ("tau_ff", _joints("tau_ff", "nm")),
    ("tau_req", _joints("tau_req", "nm")),
    ("eta", _six("e", "m", "rad") + _six("de", "mps", "radps")),
    ("eta_hat", _six("e_hat", "m", "rad") + _six("de_hat", "mps", "radps")),
    ("theta_hat", _six("theta_hat", "mps2", "radps2")),
    ("alpha_hat", _six("alpha_hat", "mps2_per_eta", "radps2_per_eta")),
    ("beta_hat", _six("beta_hat", "mps2", "radps2")),
    ("u1", _six("u1", "mps2", "radps2")),
    ("u2", _six("u2", "mps2", "radps2")),
    ("grf", _legs_xyz("grf", "n")),
    ("ref_grf", _legs_xyz("ref_grf", "n")),
    ("b_desired", _six("b_des", "n", "nm")),
)
CAPTURE_COLUMNS: tuple[str, ...] = tuple(c for _, columns in CAPTURE_FIELDS for c in columns)
COLUMN_INDEX: dict[str, int] = {c: i for i, c in enumerate(CAPTURE_COLUMNS)}
STRING_COLUMNS = frozenset({"cmd_gait", "cmd_source", "qp_status", "ref_qp_status"})
ROW_WIDTH = len(CAPTURE_COLUMNS)

POSE_IN_FRAME = "foxglove.PoseInFrame"
FRAME_TRANSFORMS = "foxglove.FrameTransforms"


@dataclass(frozen=True)
class TickChannel:
    """A channel written every recorded tick: its topic, schema (a Foxglove name, or JSON), columns and what it
    holds."""

    topic: str
    columns: tuple[str, ...]
    doc: str
    schema: str = ""  # "" a flat JSON object; else a Foxglove well-known schema

    @property
    def schema_name(self) -> str:
        """The schema name written to the MCAP file."""
        return self.schema or "a1studio" + self.topic.replace("/", ".")


def _cols(*fields: str) -> tuple[str, ...]:
    by_field = dict(CAPTURE_FIELDS)
    return tuple(c for f in fields for c in by_field[f])


TICK_CHANNELS: tuple[TickChannel, ...] = (
    TickChannel(
        "/loop",
        ("tick", "sim_time_s", "armed", "controller_us", "exchange_us"),
        "the loop: ticks since the session started, the simulation's clock [s], armed (1) or holding "
        "damping (0), the controller step and the robot exchange of this tick [us]",
    ),
    TickChannel(
        "/command",
        ("cmd_vx_mps", "cmd_vy_mps", "cmd_wz_radps", "cmd_height_m", "cmd_gait", "cmd_source", "adaptive"),
        "the operator command (heading frame) and who set it last; adaptive (1) or baseline (0)",
    ),
    TickChannel(
        "/trunk/pose",
        _cols("true_pos", "true_quat"),
        "the trunk's true pose (simulation), or the estimate on a real robot",
        POSE_IN_FRAME,
    ),
    TickChannel(
        "/trunk/pose_estimated",
        _cols("est_pos", "est_quat"),
        "the estimator's trunk pose (odometry frame, IMU orientation)",
        POSE_IN_FRAME,
    ),
    TickChannel(
        "/tf",
        _cols("true_pos", "true_quat", "est_pos", "est_quat", "desired_pos") + ("desired_yaw_rad",),
        "world -> trunk, trunk_estimated, trunk_desired",
        FRAME_TRANSFORMS,
    ),
    TickChannel(
        "/trunk/state",
        _cols("true_linvel", "true_angvel", "est_vel", "desired_pos")
        + ("desired_yaw_rad", "desired_height_m", "est_height_m"),
        "true velocities (world; on a real robot the estimate), the estimated velocity, the desired "
        "trunk position, yaw and height above the ground, the estimated height",
    ),
    TickChannel("/joints/state", _cols("q", "dq", "tau_est"), "joint angles, rates and the motors' torques"),
    TickChannel(
        "/joints/command",
        _cols("q_des", "dq_des", "kp", "kd", "tau_ff", "tau_req") + ("saturated_joints",),
        "the joint command sent (motor law targets and gains), the torque the controller asked for "
        "before clipping, and how many joints saturated",
    ),
    TickChannel(
        "/sensors", _cols("gyro", "acc", "foot_force"), "gyro and accelerometer (body frame) and the foot force sensors"
    ),
    TickChannel(
        "/feet",
        _cols("contact", "footholds"),
        "the gait's stance plan (1 stance) and the footholds (pinned or planned, odometry frame)",
    ),
    TickChannel(
        "/controller/l1",
        _cols("eta", "eta_hat", "theta_hat", "alpha_hat", "beta_hat", "u1", "u2") + ("adaptive",),
        "error state eta = [e; de], the predictor's eta_hat, theta_hat = alpha_hat |eta| + beta_hat, "
        "u1 (PD) and u2 (L1) [m/s^2, rad/s^2]",
    ),
    TickChannel(
        "/controller/qp",
        ("qp_status", "qp_solved", "ref_qp_status") + _cols("grf", "ref_grf", "b_desired"),
        "the balance QP's and the L1 reference QP's forces (ground on foot, world) and status, and the desired wrench",
    ),
)

# Event channels: topic -> (fields, what it holds). Every message also has `tick` (the session's tick at the
# boundary it happened) and its log time is that tick's.
EVENT_CHANNELS: dict[str, tuple[tuple[str, ...], str]] = {
    "/inputs": (("tick", "seq", "kind", "data"), "every timed input, exactly, in the order the loop took them"),
    "/events/param_change": (("tick", "name", "old", "new", "source"), "a parameter changed (who: source)"),
    "/events/push": (
        ("tick", "force_x_n", "force_y_n", "force_z_n", "start_s", "duration_s", "point", "wave_hz"),
        "a push on the trunk (world frame)",
    ),
    "/events/payload": (
        ("tick", "mass_kg", "offset_x_m", "offset_y_m", "offset_z_m"),
        "the load on the robot changed (0 kg: none)",
    ),
    "/events/adaptive": (("tick", "adaptive"), "the controller switched baseline (false) / adaptive (true)"),
    "/events/arming": (("tick", "armed", "estopped", "reason"), "armed, disarmed or e-stopped"),
    "/events/reset": (("tick", "what"), "a reset of the robot (what: robot, recover) or of the adaptation"),
    "/events/fall": (
        ("tick", "time_s", "height_m", "roll_deg", "pitch_deg"),
        "the robot fell (a1studio.fall_watch): the session holds damping until Recover",
    ),
    "/events/link": (("tick", "state", "text"), "the robot link: connected / stale / lost, failures"),
    "/events/message": (("tick", "level", "text"), "a message shown in the page"),
    "/events/recorder": (("tick", "text"), "the recorder itself (ticks it had to drop, rotation)"),
}
RUN_TOPIC = "/run"  # one message at the start: the run header (also the MCAP metadata `a1studio.run`)
RESULT_METADATA = "a1studio.result"
RUN_METADATA = "a1studio.run"


def _number_schema(columns: tuple[str, ...]) -> dict:
    props = {c: {"type": "string"} if c in STRING_COLUMNS else {"type": "number"} for c in columns}
    return {"type": "object", "properties": props}


_VEC3 = {"type": "object", "properties": {a: {"type": "number"} for a in XYZ}}
_QUAT = {"type": "object", "properties": {a: {"type": "number"} for a in ("x", "y", "z", "w")}}
_TIME = {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}}
FOXGLOVE_SCHEMAS = {
    POSE_IN_FRAME: {
        "title": POSE_IN_FRAME,
        "type": "object",
        "properties": {
            "timestamp": _TIME,
            "frame_id": {"type": "string"},
            "pose": {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}},
        },
    },
    FRAME_TRANSFORMS: {
        "title": FRAME_TRANSFORMS,
        "type": "object",
        "properties": {
            "transforms": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {
                        "timestamp": _TIME,
                        "parent_frame_id": {"type": "string"},
                        "child_frame_id": {"type": "string"},
                        "translation": _VEC3,
                        "rotation": _QUAT,
                    },
                },
            }
        },
    },
}


def schema_json(channel: TickChannel) -> bytes:
    """The JSON schema of a tick channel, as written to the file."""
    schema = FOXGLOVE_SCHEMAS.get(channel.schema) or _number_schema(channel.columns) | {"description": channel.doc}
    return json.dumps(schema).encode()


def event_schema_json(topic: str) -> bytes:
    """The JSON schema of an event channel (values of any type, `tick` an integer)."""
    fields, doc = EVENT_CHANNELS[topic]
    props = {f: ({"type": "integer"} if f in ("tick", "seq") else {}) for f in fields}
    return json.dumps({"type": "object", "description": doc, "properties": props}).encode()


def pose_columns(channel: TickChannel) -> dict[str, tuple[str, ...]]:
    """For a pose channel: {"position": its 3 columns, "orientation": its 4 (w, x, y, z)}."""
    return {"position": channel.columns[:3], "orientation": channel.columns[3:7]}


TICK_CHANNEL_BY_TOPIC = {c.topic: c for c in TICK_CHANNELS}
