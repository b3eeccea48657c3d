"""The cost of a run and of a battery against its closed form, the constraints, and the new effort metrics."""

import math

import pytest

from a1studio.robot import TORQUE_LIMIT_NM
from a1studio.scenarios import FALL_TILT_DEG, Scenario, run_scenario
from a1studio.sim_extras import Push
from a1studio.tune.cost import CostScales, RunScore, battery_cost, constraints, run_cost, score_run

RESULT = {
    "fell": False,
    "z_err_rms_m": 0.01,
    "roll_err_rms_deg": 2.0,
    "pitch_err_rms_deg": 4.0,
    "vx_err_rms_mps": 0.05,
    "vy_err_rms_mps": 0.02,
    "wz_err_rms_radps": 0.1,
    "torque_sq_mean_nm2": 100.0,
    "torque_saturation_frac": 0.01,
    "friction_edge_frac": 0.2,
    "roll_err_max_deg": 6.0,
    "pitch_err_max_deg": 12.0,
}


def test_a_runs_cost_is_the_rms_of_the_scaled_errors_plus_the_effort_terms():
    scales = CostScales(
        height_m=0.02,
        attitude_deg=4.0,
        velocity_mps=0.1,
        yaw_rate_radps=0.5,
        torque_weight=0.5,
        saturation_weight=3.0,
        friction_weight=0.25,
        fall=40.0,
    )
    scaled = [0.01 / 0.02, 2.0 / 4.0, 4.0 / 4.0, 0.05 / 0.1, 0.02 / 0.1, 0.1 / 0.5]
    expected = math.sqrt(sum(e * e for e in scaled) / 6) + 0.5 * 100.0 / TORQUE_LIMIT_NM**2 + 3.0 * 0.01 + 0.25 * 0.2
    assert run_cost(RESULT, scales) == pytest.approx(expected, rel=1e-12)
    fell = RESULT | {"fell": True, "z_err_rms_m": None, "duration_s": 4.0}
    assert run_cost(fell | {"simulated_s": 1.0}, scales) == pytest.approx(40.0 * 1.75)
    assert run_cost(fell | {"simulated_s": 4.0}, scales) == 40.0


def test_the_battery_cost_is_the_weighted_mean_and_the_constraints_count_falls_and_tilt():
    scores = [
        RunScore("a", 1, 1.0, 2.0, False, 6.0),
        RunScore("b", 1, 3.0, 50.0, True, FALL_TILT_DEG),
        RunScore("c", 2, 2.0, 1.0, False, 12.0),
    ]
    assert battery_cost(scores) == pytest.approx((2.0 + 150.0 + 2.0) / 6.0)
    assert constraints(scores, 10.0) == (1.0, FALL_TILT_DEG - 10.0)
    assert constraints([scores[0]], 10.0) == (0.0, -4.0)  # feasible
    assert score_run("x", 3, 1.0, RESULT, CostScales()).tilt_deg == 12.0  # the larger of roll and pitch max


def test_bad_cost_scales_are_refused():
    with pytest.raises(ValueError, match="height_m: expected a number > 0"):
        CostScales(height_m=0.0)
    with pytest.raises(ValueError, match="friction_weight: expected a number >= 0"):
        CostScales.from_table({"friction_weight": -0.1})
    with pytest.raises(ValueError, match="fall: expected a number"):
        CostScales.from_table({"fall": "big"})


def test_the_effort_metrics_of_a_real_run():
    """Standing on the paper's friction: no stance force at the pyramid's edge; with the QP's mu at its floor and a
    sideways push, some are. A load on the back takes more torque."""
    standing = run_scenario(Scenario(duration_s=1.5))
    assert standing["friction_edge_frac"] == 0.0
    assert standing["roll_err_rms_deg"] <= standing["roll_err_max_deg"]
    assert standing["pitch_err_rms_deg"] <= standing["pitch_err_max_deg"]
    loaded = run_scenario(Scenario(duration_s=1.5, payload_kg=6.0))
    assert 1.0 < standing["torque_sq_mean_nm2"] < loaded["torque_sq_mean_nm2"] < TORQUE_LIMIT_NM**2
    pushed = run_scenario(Scenario(duration_s=1.5, overrides={"qp.mu": 0.1}, pushes=[Push((0.0, 80.0, 0.0), 0.5, 0.5)]))
    assert pushed["friction_edge_frac"] > 0.05
