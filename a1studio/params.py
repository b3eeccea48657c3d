"""The one parameter registry: every tunable value has exactly one definition.

A parameter is named `group.key` (for example `pd.kp_z`); presets are TOML
files with one table per group. Sliders, presets, the CLI and telemetry all
read ranges, units and defaults from `REGISTRY`; nothing else repeats them.

Two ways in:
- `ParamStore.set` (live UI input) clamps a number into its range and reports
  that it did;
- `load_preset` / `validate` (files, CLI) reject anything unknown, mistyped or
  out of range with a message that names the key and the allowed range.
"""

from __future__ import annotations

import math
import re
import threading
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import tomli_w

from a1studio.resources import data_dir, named_toml, toml_names, user_data_dir

Value = float | bool | str

PRESETS_DIR = data_dir("a1studio.presets")  # the package's presets: read only
USER_PRESETS_ENV = "A1STUDIO_PRESETS_DIR"  # overrides where the user's saved presets go
WORLDS_DIR = PRESETS_DIR / "worlds"
# The simulated world when none is named: the `sim.*` defaults below are read from
# presets/worlds/<DEFAULT_WORLD>.toml: the realistic A1 (see presets/worlds/; "ideal" is the
# model file's own physics, the world of every result before issue 8).
DEFAULT_WORLD = "realistic"


class ParamError(ValueError):
    """A parameter value or preset that cannot be accepted."""


@dataclass(frozen=True)
class ParamSpec:
    """One tunable value. `kind` is "float", "bool" or "choice"."""

    name: str
    default: Value
    unit: str = ""
    lo: float = -math.inf
    hi: float = math.inf
    label: str = ""
    doc: str = ""
    kind: str = "float"
    choices: tuple[str, ...] = ()
    step: float = 0.0
    persist: bool = True  # saved in presets (operator commands are not)
    whole: bool = False  # a count (e.g. ticks): only whole numbers

    @property
    def group(self) -> str:
        """The group of the name (`pd` of `pd.kp_z`)."""
        return self.name.split(".", 1)[0]

    @property
    def key(self) -> str:
        """The key within the group (`kp_z` of `pd.kp_z`)."""
        return self.name.split(".", 1)[1]

    def range_text(self) -> str:
        """The allowed values as text, with the unit."""
        if self.kind == "bool":
            return "true or false"
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        return f"[{self.lo:g}, {self.hi:g}] {self.unit}".rstrip()

    def check(self, value: object) -> Value:
        """Return `value` as this parameter's type, or raise ParamError."""
        if self.kind == "bool":
            if not isinstance(value, bool):
                raise ParamError(f"{self.name}: expected true or false, got {value!r}")
            return value
        if self.kind == "choice":
            if value not in self.choices:
                raise ParamError(f"{self.name}: expected {self.range_text()}, got {value!r}")
            return str(value)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParamError(f"{self.name}: expected a number in {self.range_text()}, got {value!r}")
        number = float(value)
        if not math.isfinite(number) or not (self.lo <= number <= self.hi):
            raise ParamError(f"{self.name}: {number:g} is outside the allowed range {self.range_text()}")
        if self.whole and number != round(number):
            raise ParamError(f"{self.name}: expected a whole number in {self.range_text()}, got {number:g}")
        return number

    def clamp(self, value: object) -> Value:
        """Like `check`, but a finite number outside the range is clamped."""
        if self.kind == "float" and isinstance(value, (int, float)) and not isinstance(value, bool):
            if math.isfinite(float(value)):
                clamped = min(max(float(value), self.lo), self.hi)
                return float(round(clamped)) if self.whole else clamped
        return self.check(value)


def _axes(
    prefix: str,
    defaults: Iterable[float],
    unit_lin: str,
    unit_ang: str,
    lo: float,
    hi: float,
    label: str,
    doc: str,
    step: float,
) -> list[ParamSpec]:
    specs = []
    for axis, default in zip(("x", "y", "z", "roll", "pitch", "yaw"), defaults, strict=True):
        unit = unit_lin if axis in ("x", "y", "z") else unit_ang
        specs.append(ParamSpec(f"{prefix}_{axis}", default, unit, lo, hi, f"{label} {axis}", doc, step=step))
    return specs


def _default_world_file() -> dict:
    """The `[sim]` table of the default world, where the `sim.*` defaults come from."""
    path = WORLDS_DIR / f"{DEFAULT_WORLD}.toml"
    return tomllib.loads(path.read_text()).get("sim", {})


_DEFAULT_WORLD_SIM = _default_world_file()


def _sim(
    key: str, unit: str, lo: float, hi: float, label: str, doc: str, step: float, whole: bool = False
) -> ParamSpec:
    """A simulation-realism parameter; its default is the default world's value."""
    return ParamSpec(f"sim.{key}", _DEFAULT_WORLD_SIM[key], unit, lo, hi, label, doc, step=step, whole=whole)


REGISTRY: tuple[ParamSpec, ...] = tuple(
    # PD law on the error state: u = -K_P e - K_D de (accelerations).
    # Both gains stay above zero: with K_P or K_D = 0 the error dynamics A_m are not Hurwitz, there is
    # no Lyapunov P for the L1 law, and the trunk is not held.
    _axes(
        "pd.kp",
        (30, 30, 50, 80, 80, 80),
        "1/s^2",
        "1/s^2",
        1.0,
        500.0,
        "K_P",
        "Proportional gain of the trunk error, acceleration per unit error.",
        1.0,
    )
    + _axes(
        "pd.kd",
        (10, 10, 10, 50, 50, 50),
        "1/s",
        "1/s",
        0.5,
        200.0,
        "K_D",
        "Derivative gain of the trunk error rate.",
        0.5,
    )
    # Trotting: with two feet down the trunk can be turned only about the support diagonal between
    # swings, so the trot gets a faster, less damped attitude loop than the paper's walk gains. Roll,
    # the axis of least inertia, gets the stiffer loop: a load on the back raises the centre of mass,
    # and with the walk gains the baseline trotting with 6 kg rolls over (the adaptive one holds with
    # either set since footholds follow the estimated trunk). Used in place of pd.* while trotting.
    + [
        ParamSpec(
            "trot.kp_roll",
            250.0,
            "1/s^2",
            1.0,
            500.0,
            "Trot K_P roll",
            "Roll stiffness used while trotting (replaces pd.kp_roll).",
            step=1.0,
        ),
        ParamSpec(
            "trot.kp_pitch",
            150.0,
            "1/s^2",
            1.0,
            500.0,
            "Trot K_P pitch",
            "Pitch stiffness used while trotting (replaces pd.kp_pitch).",
            step=1.0,
        ),
        ParamSpec(
            "trot.kd_roll",
            15.0,
            "1/s",
            0.5,
            200.0,
            "Trot K_D roll",
            "Roll damping used while trotting (replaces pd.kd_roll).",
            step=0.5,
        ),
        ParamSpec(
            "trot.kd_pitch",
            15.0,
            "1/s",
            0.5,
            200.0,
            "Trot K_D pitch",
            "Pitch damping used while trotting (replaces pd.kd_pitch).",
            step=0.5,
        ),
    ]
    # Balance QP.
    + _axes(
        "qp.s",
        (5, 5, 10, 50, 25, 20),
        "",
        "",
        0.0,
        1000.0,
        "S",
        "Weight of the wrench tracking error in the balance QP.",
        0.5,
    )
    + [
        ParamSpec("qp.gamma1", 0.01, "", 0.0, 1.0, "gamma_1", "Weight on the force magnitude.", step=0.001),
        ParamSpec(
            "qp.gamma2",
            0.001,
            "",
            0.0,
            1.0,
            "gamma_2",
            "Weight on the change of force from the last tick.",
            step=0.0005,
        ),
        ParamSpec(
            "qp.mu", 0.6, "", 0.1, 1.5, "Friction mu", "Friction coefficient of the pyramid constraint.", step=0.05
        ),
        ParamSpec("qp.fz_min_n", 5.0, "N", 0.0, 50.0, "F_z min", "Least vertical force of a stance foot.", step=1.0),
        ParamSpec(
            "qp.fz_max_n", 250.0, "N", 50.0, 500.0, "F_z max", "Largest vertical force of a stance foot.", step=5.0
        ),
        # Nominal model (what the controller believes). Defaults: the figures of models/a1.xml at the stand
        # pose; a loaded model supplies its own (a1studio.control.model_facts.RobotFacts.nominal_values).
        ParamSpec("model.mass_kg", 12.453, "kg", 5.0, 40.0, "Nominal mass", "Mass the controller assumes.", step=0.05),
        ParamSpec(
            "model.com_x_m",
            -0.01127,
            "m",
            -0.1,
            0.1,
            "Nominal COM x",
            "Whole-robot centre of mass in the trunk frame, legs in the stand pose.",
            step=0.001,
        ),
        ParamSpec("model.com_y_m", 0.00155, "m", -0.1, 0.1, "Nominal COM y", step=0.001),
        ParamSpec("model.com_z_m", -0.0196, "m", -0.1, 0.1, "Nominal COM z", step=0.001),
        ParamSpec(
            "model.ixx_kgm2",
            0.1411,
            "kg m^2",
            0.001,
            2.0,
            "Nominal Ixx",
            "Whole-robot inertia about x at the COM, legs in the stand pose, trunk frame.",
            step=0.001,
        ),
        ParamSpec(
            "model.iyy_kgm2", 0.3672, "kg m^2", 0.001, 2.0, "Nominal Iyy", "Nominal inertia about y.", step=0.001
        ),
        ParamSpec(
            "model.izz_kgm2", 0.3996, "kg m^2", 0.001, 2.0, "Nominal Izz", "Nominal inertia about z.", step=0.001
        ),
        ParamSpec(
            "model.ixy_kgm2",
            -0.00025,
            "kg m^2",
            -0.5,
            0.5,
            "Nominal Ixy",
            "Nominal product of inertia (the tensor must stay positive definite).",
            step=0.0001,
        ),
        ParamSpec(
            "model.ixz_kgm2", -0.00966, "kg m^2", -0.5, 0.5, "Nominal Ixz", "Nominal product of inertia.", step=0.0001
        ),
        ParamSpec(
            "model.iyz_kgm2", -0.0004, "kg m^2", -0.5, 0.5, "Nominal Iyz", "Nominal product of inertia.", step=0.0001
        ),
        # L1 adaptation.
        ParamSpec(
            "l1.adaptive",
            False,
            label="Adaptive (L1)",
            kind="bool",
            doc="Add the L1 compensation u2 to the baseline QP controller.",
        ),
        ParamSpec(
            "l1.reference_qp",
            True,
            label="Predictor through reference QP",
            kind="bool",
            doc="Drive the state predictor through its own QP (paper) instead of the plain PD law.",
        ),
    ]
    + _axes(
        "l1.gamma",
        (1000, 1000, 5000, 2000, 5000, 1000),
        "",
        "",
        0.0,
        20000.0,
        "Gamma",
        "Adaptation gain per axis.",
        50.0,
    )
    + [
        ParamSpec(
            "l1.omega_n_radps",
            400.0,
            "rad/s",
            1.0,
            1500.0,
            "omega_n",
            "Natural frequency of the low-pass filter C(s).",
            step=5.0,
        ),
        ParamSpec("l1.zeta", 0.7, "", 0.1, 2.0, "zeta", "Damping ratio of the low-pass filter C(s).", step=0.05),
        ParamSpec(
            "l1.q_scale",
            1.0,
            "",
            0.01,
            100.0,
            "Q scale",
            "Q = q_scale diag(q_position I6, I6) in A_m^T P + P A_m = -Q.",
            step=0.01,
        ),
        ParamSpec(
            "l1.q_position",
            30.0,
            "",
            0.1,
            1000.0,
            "Q position weight",
            "Weight of the position block of Q relative to the rate block; larger adapts to height and "
            "attitude errors faster.",
            step=1.0,
        ),
        ParamSpec(
            "l1.alpha_bound",
            2.0,
            "",
            0.0,
            200.0,
            "alpha bound",
            "Projection bound |alpha_i| (theta_hat = alpha_hat |eta| + beta_hat). Small: the |eta| term "
            "feeds the error back into the estimate and destabilises turning walks when large.",
            step=0.5,
        ),
        ParamSpec(
            "l1.beta_bound", 30.0, "m/s^2 | rad/s^2", 0.0, 200.0, "beta bound", "Projection bound |beta_i|.", step=0.5
        ),
        # Gait and swing legs.
        ParamSpec(
            "gait.walk_period_s",
            1.2,
            "s",
            0.4,
            4.0,
            "Walk cycle",
            "Quasi-static walk cycle; each leg swings a quarter of it.",
            step=0.05,
        ),
        ParamSpec(
            "gait.trot_period_s", 0.36, "s", 0.2, 1.0, "Trot cycle", "Trot cycle; each pair swings half.", step=0.01
        ),
        ParamSpec("gait.swing_height_m", 0.08, "m", 0.02, 0.15, "Swing height", "Foot lift during swing.", step=0.005),
        ParamSpec(
            "gait.com_shift",
            0.35,
            "",
            0.0,
            1.0,
            "COM shift",
            "Walk: how far the trunk moves toward the safe region of the support triangle (0 none, 1 full).",
        ),
        ParamSpec(
            "gait.raibert_k_s",
            0.03,
            "s",
            0.0,
            0.2,
            "Raibert gain",
            "Foothold correction per unit velocity error.",
            step=0.005,
        ),
        ParamSpec(
            "swing.kp_nm_per_rad", 40.0, "N m/rad", 0.0, 150.0, "Swing K_p", "Joint stiffness of swing legs.", step=1.0
        ),
        ParamSpec(
            "swing.kd_nms_per_rad", 1.0, "N m s/rad", 0.0, 10.0, "Swing K_d", "Joint damping of swing legs.", step=0.1
        ),
        ParamSpec(
            "swing.stance_kd_nms_per_rad",
            0.0,
            "N m s/rad",
            0.0,
            5.0,
            "Stance K_d",
            "Joint damping added on stance legs.",
            step=0.1,
        ),
        # Calibration of the robot: what its owner measured (defaults: the realistic world's A1).
        ParamSpec(
            "estimator.foot_stiffness_n_per_m",
            900.0,
            "N/m",
            0.0,
            1e6,
            "Foot stiffness",
            "How hard the fresh rubber of the feet is (0: rigid feet); the estimator takes the height from "
            "the contact point, not from the foot sphere.",
            step=100.0,
        ),
        ParamSpec(
            "estimator.foot_damping_nspm",
            106.0,
            "N s/m",
            0.0,
            1e4,
            "Foot damping",
            "The fresh rubber's damping: F = g(s) (k s + c ds/dt) (106 N s/m: a 12.45 kg A1 critically "
            "damped on four 900 N/m feet).",
            step=1.0,
        ),
        ParamSpec(
            "estimator.foot_rubber_m",
            0.024,
            "m",
            0.002,
            0.05,
            "Foot rubber depth",
            "The depth over which the rubber hardens (a1studio/control/foot_rubber.py).",
            step=0.001,
        ),
        # The joints' own losses, fed forward (what the robot's motors and gearboxes are believed to have).
        ParamSpec(
            "joints.damping_nms_per_rad",
            1.0,
            "N m s/rad",
            0.0,
            5.0,
            "Joint damping (thigh, calf)",
            "Viscous loss of the thigh and calf joints, fed forward on the joint speeds the motion asks for.",
            step=0.1,
        ),
        ParamSpec(
            "joints.abduction_damping_nms_per_rad",
            1.0,
            "N m s/rad",
            0.0,
            5.0,
            "Joint damping (abduction)",
            "Viscous loss of the abduction joints, fed forward like the others.",
            step=0.1,
        ),
        ParamSpec(
            "joints.stance_damping_frac",
            0.75,
            "",
            0.0,
            1.0,
            "Stance damping share",
            "Share of the believed viscous loss fed forward on the *measured* stance joint speeds. It feeds "
            "speed back, so a share well above true/believed makes the stance legs negative dampers; 0.75 "
            "held worlds with 0.57 times the believed damping (a1studio/control/joints.py).",
            step=0.05,
        ),
        ParamSpec(
            "joints.friction_nm",
            0.2,
            "N m",
            0.0,
            2.0,
            "Joint friction",
            "Dry friction of every joint, fed forward like the damping.",
            step=0.01,
        ),
        ParamSpec(
            "joints.friction_speed_radps",
            0.1,
            "rad/s",
            0.01,
            2.0,
            "Friction smoothing speed",
            "Joint speed over which the friction feed-forward reaches its full value (tanh).",
            step=0.01,
        ),
        # Operator command (live input, not saved in presets).
        ParamSpec("command.vx_mps", 0.0, "m/s", -0.6, 0.6, "Forward speed", persist=False, step=0.01),
        ParamSpec("command.vy_mps", 0.0, "m/s", -0.3, 0.3, "Lateral speed", persist=False, step=0.01),
        ParamSpec("command.wz_radps", 0.0, "rad/s", -1.0, 1.0, "Yaw rate", persist=False, step=0.01),
        ParamSpec(
            "command.height_m", 0.28, "m", 0.15, 0.34, "Body height", "Desired trunk height above the feet.", step=0.005
        ),
        ParamSpec(
            "command.gait", "stand", kind="choice", choices=("stand", "walk", "trot"), label="Gait", persist=False
        ),
        # Fall detection (a1studio/fall_watch.py): beyond these the session latches "robot fell" and holds damping.
        ParamSpec(
            "fall.min_height_m",
            0.12,
            "m",
            0.0,
            0.2,
            "Fall height",
            "The robot counts as fallen when its trunk is lower than this above the ground below it.",
            step=0.005,
        ),
        ParamSpec(
            "fall.max_tilt_deg",
            60.0,
            "deg",
            10.0,
            90.0,
            "Fall tilt",
            "The robot counts as fallen when its roll or pitch exceeds this.",
            step=1.0,
        ),
        ParamSpec(
            "fall.damping_kd_nms_per_rad",
            1.5,
            "N m s/rad",
            0.1,
            10.0,
            "Fall damping",
            "Joint damping held on a fallen robot (kp = 0, no feed-forward torque).",
            step=0.1,
        ),
        # Click to go (a1studio/goal.py): the goal-seeking law on top of the velocity command.
        ParamSpec(
            "goal.speed_gain_per_s",
            0.8,
            "1/s",
            0.1,
            5.0,
            "Go-to speed gain",
            "Speed toward the goal per metre left to go (slows down on the way in).",
            step=0.05,
        ),
        ParamSpec(
            "goal.yaw_gain_per_s",
            1.5,
            "1/s",
            0.1,
            5.0,
            "Go-to turn gain",
            "Yaw rate per radian of bearing to the goal (or of goal-yaw error at the spot).",
            step=0.05,
        ),
        ParamSpec(
            "goal.turn_first_deg",
            30.0,
            "deg",
            5.0,
            90.0,
            "Turn-first bearing",
            "A goal further off the heading than this: turn in place before walking.",
            step=1.0,
        ),
        ParamSpec(
            "goal.final_m",
            0.25,
            "m",
            0.05,
            1.0,
            "Final approach",
            "Closer than this the robot stops turning and steps straight to the goal.",
            step=0.01,
        ),
        ParamSpec(
            "goal.position_tol_m",
            0.03,
            "m",
            0.005,
            0.05,
            "Goal position tolerance",
            "The goal is reached within this distance (and the yaw tolerance).",
            step=0.005,
        ),
        ParamSpec(
            "goal.yaw_tol_deg",
            3.0,
            "deg",
            0.5,
            5.0,
            "Goal yaw tolerance",
            "With a goal yaw: reached once the yaw is within this of it.",
            step=0.5,
        ),
        ParamSpec(
            "goal.walk_speed_mps",
            0.2,
            "m/s",
            0.02,
            0.25,
            "Go-to walk speed",
            "Largest forward/back speed while walking to a goal (the walk falls at >= 0.3 m/s).",
            step=0.01,
        ),
        ParamSpec(
            "goal.trot_speed_mps",
            0.4,
            "m/s",
            0.02,
            0.5,
            "Go-to trot speed",
            "Largest forward/back speed while trotting to a goal.",
            step=0.01,
        ),
        ParamSpec(
            "goal.lateral_speed_mps",
            0.08,
            "m/s",
            0.01,
            0.15,
            "Go-to lateral speed",
            "Largest sideways speed on the final approach.",
            step=0.01,
        ),
        ParamSpec(
            "goal.yaw_rate_radps",
            0.25,
            "rad/s",
            0.05,
            0.6,
            "Go-to yaw rate",
            "Largest yaw rate while turning toward a goal or to its yaw (turning in place, the walk rolled "
            "by 18-32 deg at 0.4 rad/s, by 3-5 deg at 0.25).",
            step=0.05,
        ),
        # Drag to push (simulation only): Ctrl-drag on the trunk pulls it with a spring toward the cursor.
        ParamSpec(
            "drag.stiffness_n_per_m",
            100.0,
            "N/m",
            10.0,
            5000.0,
            "Drag stiffness",
            "Spring force per metre between the grabbed point of the trunk and the cursor (500 N/m "
            "held 0.3 m to the side rolled the standing robot over in 0.25 s).",
            step=10.0,
        ),
        ParamSpec(
            "drag.max_force_n",
            400.0,
            "N",
            10.0,
            1000.0,
            "Drag force cap",
            "The drag spring never pulls harder than this.",
            step=10.0,
        ),
        # Simulation-only: payload and pushes (the controller is never told).
        ParamSpec("payload.mass_kg", 0.0, "kg", 0.0, 15.0, "Payload", "Mass of the load on the back.", step=0.1),
        ParamSpec(
            "payload.offset_x_m",
            0.0,
            "m",
            -0.12,
            0.12,
            "Payload offset x",
            "From the default spot, trunk frame.",
            step=0.005,
        ),
        ParamSpec("payload.offset_y_m", 0.0, "m", -0.08, 0.08, "Payload offset y", step=0.005),
        ParamSpec("payload.offset_z_m", 0.0, "m", -0.03, 0.15, "Payload offset z", step=0.005),
        ParamSpec("push.force_n", 60.0, "N", 0.0, 400.0, "Push force", step=1.0),
        ParamSpec("push.duration_s", 0.1, "s", 0.01, 2.0, "Push duration", step=0.01),
        ParamSpec(
            "push.direction",
            "left",
            kind="choice",
            choices=("front", "back", "left", "right", "down"),
            label="Push direction",
        ),
        ParamSpec(
            "push.point",
            "center",
            kind="choice",
            choices=("center", "front", "back", "left", "right", "top"),
            label="Push point",
        ),
        # Simulation-only realism (see a1studio/sim/world.py and presets/worlds/); the controller is never told.
        _sim(
            "joint_damping_nms_per_rad",
            "N m s/rad",
            0.0,
            10.0,
            "Joint damping (thigh, calf)",
            "Viscous damping of the thigh and calf joints (motor and gearbox).",
            0.05,
        ),
        _sim(
            "abduction_damping_nms_per_rad",
            "N m s/rad",
            0.0,
            10.0,
            "Joint damping (abduction)",
            "Viscous damping of the hip abduction joints.",
            0.05,
        ),
        _sim(
            "joint_friction_nm",
            "N m",
            0.0,
            5.0,
            "Joint friction loss",
            "Coulomb friction torque of every joint (MuJoCo frictionloss).",
            0.01,
        ),
        _sim(
            "armature_kgm2",
            "kg m^2",
            0.0,
            0.1,
            "Armature",
            "Rotor inertia reflected through the gearbox, added to every joint.",
            0.001,
        ),
        ParamSpec(
            "sim.foot_contact",
            _DEFAULT_WORLD_SIM["foot_contact"],
            kind="choice",
            choices=("stiff", "compliant"),
            label="Foot contact",
            doc="stiff: the contact as the model file sets it (MuJoCo's default: about 0.5 mm under the "
            "standing load); compliant: rubber of the stiffness, depth and damping below that hardens "
            "as it is squeezed (a1studio/control/foot_rubber.py).",
        ),
        _sim(
            "foot_stiffness_n_per_m",
            "N/m",
            500.0,
            200000.0,
            "Foot stiffness",
            "Compliant feet: the fresh rubber's normal force per metre the foot sinks in.",
            100.0,
        ),
        _sim(
            "foot_rubber_m",
            "m",
            0.002,
            0.05,
            "Foot rubber depth",
            "Compliant feet: the depth over which the rubber hardens (23 times stiffer once squeezed that far).",
            0.001,
        ),
        _sim(
            "foot_damping_ratio",
            "",
            0.05,
            3.0,
            "Foot damping ratio",
            "Compliant feet: damping ratio of the trunk bouncing on its four feet (1: critically damped).",
            0.05,
        ),
        _sim(
            "foot_friction",
            "",
            0.1,
            2.0,
            "Foot friction",
            "Sliding friction coefficient between the feet and the ground.",
            0.05,
        ),
        _sim(
            "latency_ticks",
            "ticks",
            0.0,
            20.0,
            "Actuation latency",
            "Whole simulation ticks (1 ms) from a command to the motors applying it.",
            1.0,
            whole=True,
        ),
        _sim(
            "gyro_noise_radps", "rad/s", 0.0, 0.1, "Gyro noise", "Standard deviation of white noise per axis.", 0.0005
        ),
        _sim(
            "gyro_bias_walk_radps_per_sqrts",
            "rad/s/sqrt(s)",
            0.0,
            0.01,
            "Gyro bias drift",
            "Random walk of the gyro bias: its standard deviation after 1 s (zero at reset).",
            0.00005,
        ),
        _sim(
            "acc_noise_mps2",
            "m/s^2",
            0.0,
            1.0,
            "Accelerometer noise",
            "Standard deviation of white noise per axis.",
            0.005,
        ),
        _sim(
            "acc_bias_walk_mps2_per_sqrts",
            "m/s^2/sqrt(s)",
            0.0,
            0.1,
            "Accelerometer bias drift",
            "Random walk of the accelerometer bias: its standard deviation after 1 s (zero at reset).",
            0.0005,
        ),
        _sim(
            "encoder_noise_rad",
            "rad",
            0.0,
            0.01,
            "Encoder noise",
            "Standard deviation of white noise on each joint angle.",
            0.00005,
        ),
        _sim(
            "trunk_mass_scale",
            "",
            0.5,
            1.5,
            "Trunk mass scale",
            "True trunk mass and inertia relative to the model file (the controller's nominal model is not changed).",
            0.01,
        ),
        _sim(
            "bump_height_m",
            "m",
            0.0,
            0.05,
            "Bump height",
            "Terrain `rough` only: height of the tallest bump (bumps are 30-100 % of it).",
            0.001,
        ),
    ]
)

SPECS: dict[str, ParamSpec] = {spec.name: spec for spec in REGISTRY}


def spec(name: str) -> ParamSpec:
    """The spec of parameter `name`; raises ParamError for an unknown name."""
    try:
        return SPECS[name]
    except KeyError:
        raise ParamError(f"unknown parameter {name!r}") from None


def defaults() -> dict[str, Value]:
    """Every parameter's default value."""
    return {s.name: s.default for s in REGISTRY}


def validate(values: Mapping[str, object]) -> dict[str, Value]:
    """Check a flat mapping of `group.key` values; every error names its key."""
    return {name: spec(name).check(value) for name, value in values.items()}


PRESET_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_\-]{0,63}$")


def flatten_preset(document: Mapping[str, object], source: str = "preset") -> dict[str, object]:
    """Turn `{group: {key: value}}` into `{"group.key": value}`, rejecting stray keys."""
    flat: dict[str, object] = {}
    for group, table in document.items():
        if group == "meta":
            continue
        if not isinstance(table, dict):
            raise ParamError(f"{source}: top-level key {group!r} must be a table like [{group}]")
        for key, value in table.items():
            name = f"{group}.{key}"
            if name not in SPECS:
                raise ParamError(f"{source}: unknown parameter {name!r}")
            if not SPECS[name].persist:
                raise ParamError(f"{source}: {name!r} is an operator command and cannot be set by a preset")
            flat[name] = value
    return flat


def user_presets_dir() -> Path:
    """Where the presets a user saves go (the platform's user-data folder, `$A1STUDIO_PRESETS_DIR` when set; see
    `resources.user_data_dir`); never inside the package."""
    return user_data_dir("presets", USER_PRESETS_ENV)


def preset_names(package_dir: Path = PRESETS_DIR, user_dir: Path | None = None) -> tuple[str, ...]:
    """The presets one can load by name: the package's and the user's (`user_presets_dir()` by default), sorted."""
    return tuple(sorted(set(toml_names(package_dir)) | set(toml_names(user_dir or user_presets_dir()))))


def resolve_preset(name_or_path: str, package_dir: Path = PRESETS_DIR, user_dir: Path | None = None) -> Path:
    """A preset name (a file in the package's presets or in the user's presets folder, the user's first) or a path
    to a TOML file."""
    user_dir = user_dir or user_presets_dir()
    candidate = named_toml(name_or_path, user_dir) or named_toml(name_or_path, package_dir)
    if candidate is None:
        raise ParamError(
            f"preset {name_or_path!r} not found (known presets: {', '.join(preset_names(package_dir, user_dir))})"
        )
    return candidate


def load_preset(name_or_path: str, package_dir: Path = PRESETS_DIR, user_dir: Path | None = None) -> dict[str, Value]:
    """Read and validate a preset (see `resolve_preset`); return the flat values it sets."""
    path = resolve_preset(name_or_path, package_dir, user_dir)
    try:
        document = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ParamError(f"{path.name}: not valid TOML ({err})") from None
    flat = flatten_preset(document, path.name)
    try:
        return validate(flat)
    except ParamError as err:
        raise ParamError(f"{path.name}: {err}") from None


def preset_document(values: Mapping[str, Value], description: str = "") -> dict[str, dict[str, Value]]:
    """The TOML document (one table per group) of the persisted values, with an optional description."""
    document: dict[str, dict[str, Value]] = {}
    if description:
        document["meta"] = {"description": description}
    for s in REGISTRY:
        if s.persist and s.name in values:
            document.setdefault(s.group, {})[s.key] = values[s.name]
    return document


def save_preset(
    name: str,
    values: Mapping[str, Value],
    directory: Path | None = None,
    description: str = "",
    overwrite: bool = False,
) -> Path:
    """Write the persisted values as `directory/name.toml` (the user's presets folder by default, made if
    missing)."""
    if not PRESET_NAME.match(name):
        raise ParamError(f"preset name {name!r}: use 1-64 letters, digits, '_' or '-', starting with a letter or digit")
    path = Path(directory or user_presets_dir()) / f"{name}.toml"
    if path.exists() and not overwrite:
        raise ParamError(f"preset {name!r} already exists")
    validate(values)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(tomli_w.dumps(preset_document(values, description)))
    return path


class ParamStore:
    """Thread-safe current values with a change counter.

    Writers (UI callbacks, CLI) call `set`/`update`; the control loop calls
    `snapshot_if_changed` at a tick boundary and applies all changes at once.
    """

    def __init__(self, values: Mapping[str, Value] | None = None):
        self._values: dict[str, Value] = defaults()
        self._lock = threading.Lock()
        self._version = 0
        if values:
            self.update(validate(values))

    def __getitem__(self, name: str) -> Value:
        with self._lock:
            return self._values[spec(name).name]

    @property
    def version(self) -> int:
        """Grows by one with every change (set or update)."""
        return self._version

    def set(self, name: str, value: object) -> tuple[Value, bool]:
        """Set one value, clamping numbers into range. Returns (value set, was clamped)."""
        s = spec(name)
        accepted = s.clamp(value)
        clamped = s.kind == "float" and isinstance(value, (int, float)) and accepted != float(value)
        with self._lock:
            self._values[name] = accepted
            self._version += 1
        return accepted, clamped

    def update(self, values: Mapping[str, object]) -> None:
        """Set several validated values atomically (one version step)."""
        checked = validate(values)
        with self._lock:
            self._values.update(checked)
            self._version += 1

    def snapshot(self) -> dict[str, Value]:
        """A copy of all current values."""
        with self._lock:
            return dict(self._values)

    def snapshot_if_changed(self, seen_version: int) -> tuple[int, dict[str, Value] | None]:
        """(version, a copy of the values) if the version moved past `seen_version`, else (version, None)."""
        with self._lock:
            if self._version == seen_version:
                return seen_version, None
            return self._version, dict(self._values)

    def differences(self, reference: Mapping[str, Value]) -> dict[str, tuple[Value, Value]]:
        """Persisted values that differ from `reference`: {name: (reference, current)}."""
        current = self.snapshot()
        base = defaults() | dict(reference)
        return {
            s.name: (base[s.name], current[s.name]) for s in REGISTRY if s.persist and base[s.name] != current[s.name]
        }
