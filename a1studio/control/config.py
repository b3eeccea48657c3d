"""Typed controller configuration, built from the parameter registry's values."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from a1studio.control.qp import QPWeights
from a1studio.params import ParamError, Value, defaults

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


def _axes(values: Mapping[str, Value], prefix: str) -> np.ndarray:
    return np.array([float(values[f"{prefix}_{axis}"]) for axis in AXES])


def _trot_gains(values: Mapping[str, Value], gain: str) -> np.ndarray:
    """pd.<gain>_* with roll and pitch taken from trot.<gain>_roll, trot.<gain>_pitch."""
    gains = _axes(values, f"pd.{gain}")
    gains[3], gains[4] = float(values[f"trot.{gain}_roll"]), float(values[f"trot.{gain}_pitch"])
    return gains


def nominal_inertia(values: Mapping[str, Value]) -> np.ndarray:
    """The nominal inertia tensor (3, 3) [kg m^2] from the `model.i*` values; ParamError unless positive definite."""
    i = {key: float(values[f"model.i{key}_kgm2"]) for key in ("xx", "yy", "zz", "xy", "xz", "yz")}
    tensor = np.array([[i["xx"], i["xy"], i["xz"]], [i["xy"], i["yy"], i["yz"]], [i["xz"], i["yz"], i["zz"]]])
    smallest = float(np.linalg.eigvalsh(tensor)[0])
    if smallest <= 0:
        raise ParamError(
            f"model.i*: the nominal inertia tensor must be positive definite "
            f"(its smallest principal moment is {smallest:.3g} kg m^2)"
        )
    return tensor


@dataclass(frozen=True)
class L1Config:
    """L1 adaptation: gamma (6,) per axis, C(s) with omega_n [rad/s] and zeta,
    Q = q_scale diag(q_position I6, I6), projection bounds |alpha_i| <= alpha_bound, |beta_i| <= beta_bound."""

    gamma: np.ndarray
    omega_n_radps: float
    zeta: float
    q_scale: float
    q_position: float
    alpha_bound: float
    beta_bound: float
    reference_qp: bool


@dataclass(frozen=True)
class ControllerConfig:
    """Everything the controller reads. Gains are accelerations per unit error
    (kp [1/s^2], kd [1/s]) on [x, y, z, roll, pitch, yaw]."""

    kp: np.ndarray
    kd: np.ndarray
    kp_trot: np.ndarray  # the same with the trot's roll and pitch gains
    kd_trot: np.ndarray
    qp: QPWeights
    mass_kg: float
    inertia_body_kgm2: np.ndarray  # (3, 3), trunk frame
    com_body_m: np.ndarray  # (3,) whole-robot COM in the trunk frame; the QP's lever arms start here
    walk_period_s: float
    trot_period_s: float
    swing_height_m: float
    com_shift: float
    raibert_k_s: float
    swing_kp_nm_per_rad: float
    swing_kd_nms_per_rad: float
    stance_kd_nms_per_rad: float
    joint_damping_nms_per_rad: np.ndarray  # (12,) the joints' own viscous loss, fed forward on stance legs
    joint_friction_nm: np.ndarray  # (12,) their dry friction
    friction_speed_radps: float
    stance_damping_frac: float  # share of the viscous loss fed forward on the measured stance joint speeds
    adaptive: bool
    l1: L1Config
    foot_stiffness_n_per_m: float  # the feet's calibration (0: rigid) ...
    foot_damping_nspm: float  # ... the rubber's damping ...
    foot_rubber_m: float  # ... and depth (a1studio.control.foot_rubber)

    def pd_gains(self, gait: str) -> tuple[np.ndarray, np.ndarray]:
        """(K_P, K_D) in use for `gait`: the trot has its own roll and pitch gains."""
        return (self.kp_trot, self.kd_trot) if gait == "trot" else (self.kp, self.kd)

    @classmethod
    def from_values(cls, values: Mapping[str, Value] | None = None) -> ControllerConfig:
        """The configuration for a set of registry values (defaults for anything missing)."""
        v = defaults() | dict(values or {})
        return cls(
            kp=_axes(v, "pd.kp"),
            kd=_axes(v, "pd.kd"),
            kp_trot=_trot_gains(v, "kp"),
            kd_trot=_trot_gains(v, "kd"),
            qp=QPWeights(
                _axes(v, "qp.s"),
                float(v["qp.gamma1"]),
                float(v["qp.gamma2"]),
                float(v["qp.mu"]),
                float(v["qp.fz_min_n"]),
                float(v["qp.fz_max_n"]),
            ),
            mass_kg=float(v["model.mass_kg"]),
            inertia_body_kgm2=nominal_inertia(v),
            com_body_m=np.array([float(v["model.com_x_m"]), float(v["model.com_y_m"]), float(v["model.com_z_m"])]),
            walk_period_s=float(v["gait.walk_period_s"]),
            trot_period_s=float(v["gait.trot_period_s"]),
            swing_height_m=float(v["gait.swing_height_m"]),
            com_shift=float(v["gait.com_shift"]),
            raibert_k_s=float(v["gait.raibert_k_s"]),
            swing_kp_nm_per_rad=float(v["swing.kp_nm_per_rad"]),
            swing_kd_nms_per_rad=float(v["swing.kd_nms_per_rad"]),
            stance_kd_nms_per_rad=float(v["swing.stance_kd_nms_per_rad"]),
            joint_damping_nms_per_rad=np.tile(
                [
                    float(v["joints.abduction_damping_nms_per_rad"]),
                    float(v["joints.damping_nms_per_rad"]),
                    float(v["joints.damping_nms_per_rad"]),
                ],
                4,
            ),
            joint_friction_nm=np.full(12, float(v["joints.friction_nm"])),
            friction_speed_radps=float(v["joints.friction_speed_radps"]),
            stance_damping_frac=float(v["joints.stance_damping_frac"]),
            foot_stiffness_n_per_m=float(v["estimator.foot_stiffness_n_per_m"]),
            foot_damping_nspm=float(v["estimator.foot_damping_nspm"]),
            foot_rubber_m=float(v["estimator.foot_rubber_m"]),
            adaptive=bool(v["l1.adaptive"]),
            l1=L1Config(
                _axes(v, "l1.gamma"),
                float(v["l1.omega_n_radps"]),
                float(v["l1.zeta"]),
                float(v["l1.q_scale"]),
                float(v["l1.q_position"]),
                float(v["l1.alpha_bound"]),
                float(v["l1.beta_bound"]),
                bool(v["l1.reference_qp"]),
            ),
        )
