"""Closed-loop scenarios of the adaptive controller (issue 3), at shortened durations."""

import numpy as np
import pytest

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.params import load_preset
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim_extras import Payload, Push


def test_adaptive_stands_with_heavy_loads(scenario):
    r11 = scenario(controller="adaptive", payload_kg=11.0, duration_s=4.0)
    assert not r11["fell"] and r11["z_err_max_m"] < 0.05
    r6 = scenario(controller="adaptive", payload_kg=6.0, duration_s=4.0)
    assert not r6["fell"] and r6["z_err_max_m"] < 0.02


def test_adaptive_walks_with_6kg_and_the_baseline_does_not_track(scenario):
    adaptive = scenario(controller="adaptive", gait="walk", vx_mps=0.1, payload_kg=6.0, duration_s=8.0)
    assert not adaptive["fell"]
    assert adaptive["z_err_max_m"] < 0.03 and adaptive["pitch_err_max_deg"] < 8
    baseline = scenario(controller="baseline", gait="walk", vx_mps=0.1, payload_kg=6.0, duration_s=8.0)
    assert baseline["fell"] or baseline["z_err_max_m"] >= 0.06


def test_adaptive_climbs_the_slope_with_a_load_and_a_varying_vertical_force(scenario):
    r = scenario(
        controller="adaptive",
        gait="walk",
        vx_mps=0.15,
        payload_kg=6.0,
        terrain="slope",
        duration_s=12.0,
        pushes=[Push((0.0, 0.0, -30.0), 2.0, 10.0, wave_hz=0.5)],
    )
    assert not r["fell"]
    assert r["forward_m"] > 1.0


def test_a_swing_foot_that_lands_early_stands_on_rough_ground(scenario):
    """On the bumps of the rough terrain a trotting swing foot lands before its schedule ends; taken as
    standing (a1studio.control.touchdown) it carries load instead of being driven on into the bump."""
    r = scenario(controller="adaptive", gait="trot", vx_mps=0.3, payload_kg=6.0, terrain="rough", duration_s=10.0)
    assert not r["fell"]
    assert r["roll_err_max_deg"] < 7.0 and r["pitch_err_max_deg"] < 7.0


def test_the_trot_holds_on_joints_with_less_damping_than_believed(scenario):
    """Joints with 0.57 times the damping the controller believes (the low end of the random worlds): fed
    back in full on the stance legs, the surplus made negative dampers of them (roll and pitch 25-30 deg)."""
    weak = {"sim.joint_damping_nms_per_rad": 0.57, "sim.abduction_damping_nms_per_rad": 0.57}
    r = scenario(controller="adaptive", gait="trot", vx_mps=0.3, duration_s=5.0, overrides=weak)
    assert not r["fell"]
    assert r["roll_err_max_deg"] < 8.0 and r["pitch_err_max_deg"] < 8.0


# -- footholds around the trunk that is, not the one that should be -------------------------------------
@pytest.mark.parametrize("controller", ["baseline", "adaptive"])
def test_the_loaded_trot_stays_level_under_either_controller(scenario, controller):
    """6 kg on the trotting robot. With footholds planned around the desired path the baseline (9 cm low)
    drifted sideways off its support lines, leaned past 20 deg and fell at 5.9 s."""
    r = scenario(controller=controller, gait="trot", vx_mps=0.3, payload_kg=6.0, duration_s=8.0)
    assert not r["fell"] and r["forward_m"] > 2.0
    assert r["roll_err_max_deg"] < 10.0 and r["pitch_err_max_deg"] < 10.0


def test_switching_to_adaptive_mid_loaded_trot_stays_level(scenario):
    """The baseline trots with 6 kg for 5 s, then the adaptive layer takes the load off the PD error
    (issue 8: not fallen, no roll/pitch peak above 10 deg after the switch; it fell at 7.8 s before)."""
    r = scenario(controller="adaptive", gait="trot", vx_mps=0.3, payload_kg=6.0, duration_s=8.0, adaptive_at_s=5.0)
    assert not r["fell"] and r["z_err_final_m"] < 0.02
    assert r["roll_err_max_after_switch_deg"] < 10.0 and r["pitch_err_max_after_switch_deg"] < 10.0


@pytest.mark.parametrize("controller", ["baseline", "adaptive"])
def test_a_60n_shove_while_trotting_is_caught(scenario, controller):
    """0.1 s of 60 N sideways (0.48 m/s): footholds under the displaced trunk catch it; around the
    desired path both controllers fell."""
    r = scenario(
        controller=controller, gait="trot", vx_mps=0.3, duration_s=7.0, pushes=[Push((0.0, 60.0, 0.0), 4.0, 0.1)]
    )
    assert not r["fell"] and r["forward_m"] > 1.6


JOLT_WINDOW_TICKS = 20  # C(s) at 400 rad/s settles in ~10 ms: a jolt from the switch shows here
JOLT_MARGIN_N = 0.5  # per tick, on top of what the same gait phase did one cycle earlier


@pytest.mark.parametrize("switch_s", [4.3, 5.0, 6.1])
def test_switching_adaptive_on_mid_walk_does_not_jolt(switch_s):
    """The desired wrench's per-tick change in the ticks after the switch, against the same gait phase
    one walk cycle earlier: without the predictor re-seed it jumps by ~1.6-2 N per tick."""
    robot = MujocoRobot()
    robot.set_payload(Payload(6.0))
    controller = Controller(ControllerConfig.from_values(load_preset("iros2021")))
    command = Command(vx_mps=0.1, gait="walk")
    state = robot.read_state()
    switch_tick = int(round(switch_s / robot.dt_s))
    cycle_ticks = int(round(controller.config.walk_period_s / robot.dt_s))
    forces = []
    for k in range(switch_tick + 1000):
        if k == switch_tick:
            controller.set_adaptive(True)
        state = robot.exchange(controller.step(state, command, robot.dt_s))
        forces.append(controller.output.b_desired[:3].copy())
    change = np.linalg.norm(np.diff(np.array(forces), axis=0), axis=1)  # change[k]: tick k -> k + 1 [N]
    after = change[switch_tick - 1 : switch_tick - 1 + JOLT_WINDOW_TICKS].max()
    earlier = switch_tick - 1 - cycle_ticks
    one_cycle_before = change[earlier : earlier + JOLT_WINDOW_TICKS].max()
    assert after <= one_cycle_before + JOLT_MARGIN_N, (after, one_cycle_before)
    assert robot.true_pose().pos_m[2] > 0.2
    assert controller.output.adaptive and abs(controller.l1.state.theta_hat[2]) > 0.5
