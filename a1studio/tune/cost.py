"""The cost of a setting on a battery, and its constraints.

One run (a scenario in one random world) costs

    tracking = RMS of (z_rms / height_m, roll_rms / attitude_deg, pitch_rms / attitude_deg,
                       vx_rms / velocity_mps, vy_rms / velocity_mps, wz_rms / yaw_rate_radps)
    effort   = torque_weight * mean (tau / 33.5 N m)^2 + saturation_weight * torque_saturation_frac
               + friction_weight * friction_edge_frac
    cost     = tracking + effort; for a run that fell: fall * (2 - t_fall / duration), between `fall` (at the
               very end) and twice that (at once), so that holding on longer is better

(errors measured by `run_scenario` over t >= 1 s, see a1studio.scenarios). The
battery's cost is the weighted mean of its runs' costs. Constraints, reported
apart from the cost (a setting is feasible when both are <= 0): the number of
falls, and the worst roll or pitch minus the battery's `max_tilt_deg`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields

from a1studio.robot import TORQUE_LIMIT_NM
from a1studio.robustness import tilt_deg


@dataclass(frozen=True)
class CostScales:
    """What one unit of cost is: the error of each kind that costs 1, the effort weights, the cost of a fall."""

    height_m: float = 0.02
    attitude_deg: float = 5.0
    velocity_mps: float = 0.1
    yaw_rate_radps: float = 0.2
    torque_weight: float = 1.0  # times the mean of (tau / TORQUE_LIMIT_NM)^2 over joints and ticks
    saturation_weight: float = 2.0  # times the fraction of ticks with a joint at the torque limit
    friction_weight: float = 1.0  # times the fraction of stance-foot ticks at the friction pyramid's edge
    fall: float = 50.0  # the least a fall costs

    def __post_init__(self) -> None:
        for f in fields(self):
            value, positive = getattr(self, f.name), not f.name.endswith("_weight")
            if not math.isfinite(value) or value < 0 or (positive and value == 0):
                raise ValueError(f"[cost] {f.name}: expected a number {'> 0' if positive else '>= 0'}, got {value!r}")

    @classmethod
    def from_table(cls, table: Mapping[str, object]) -> CostScales:
        """From a battery's [cost] table (keys it leaves out keep the defaults)."""
        for key, value in table.items():
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"[cost] {key}: expected a number, got {value!r}")
        return cls(**{k: float(v) for k, v in table.items()})  # type: ignore[arg-type]


@dataclass(frozen=True)
class RunScore:
    """One run's outcome: its cost and what the constraints read (JSON-ready)."""

    name: str
    seed: int
    weight: float
    cost: float
    fell: bool
    tilt_deg: float  # the larger of roll and pitch max; a fall counts as the fall threshold

    def as_dict(self) -> dict:
        """The score as a plain dict (Optuna user attributes, JSON)."""
        return asdict(self)


def run_cost(result: Mapping, scales: CostScales) -> float:
    """The cost of one `run_scenario` result (see the module docstring)."""
    if result["fell"]:
        return scales.fall * (2.0 - min(result["simulated_s"] / result["duration_s"], 1.0))
    errors = (
        result["z_err_rms_m"] / scales.height_m,
        result["roll_err_rms_deg"] / scales.attitude_deg,
        result["pitch_err_rms_deg"] / scales.attitude_deg,
        result["vx_err_rms_mps"] / scales.velocity_mps,
        result["vy_err_rms_mps"] / scales.velocity_mps,
        result["wz_err_rms_radps"] / scales.yaw_rate_radps,
    )
    tracking = math.sqrt(sum(e * e for e in errors) / len(errors))
    effort = (
        scales.torque_weight * result["torque_sq_mean_nm2"] / TORQUE_LIMIT_NM**2
        + scales.saturation_weight * result["torque_saturation_frac"]
        + scales.friction_weight * result["friction_edge_frac"]
    )
    return tracking + effort


def score_run(name: str, seed: int, weight: float, result: Mapping, scales: CostScales) -> RunScore:
    """The score of one run from its `run_scenario` result."""
    return RunScore(name, seed, weight, run_cost(result, scales), bool(result["fell"]), float(tilt_deg(dict(result))))


def battery_cost(scores: Sequence[RunScore]) -> float:
    """The weighted mean of the runs' costs."""
    return sum(s.weight * s.cost for s in scores) / sum(s.weight for s in scores)


def constraints(scores: Sequence[RunScore], max_tilt_deg: float) -> tuple[float, float]:
    """(falls, worst tilt - max_tilt_deg): the setting is feasible when both are <= 0."""
    return float(sum(s.fell for s in scores)), max(s.tilt_deg for s in scores) - max_tilt_deg
