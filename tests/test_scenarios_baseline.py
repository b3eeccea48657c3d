"""Closed-loop scenarios of the baseline controller (issue 2), at shortened durations."""

import pytest

from a1studio.sim_extras import Push


def test_stands_still_without_load(scenario):
    r = scenario(duration_s=3.0)
    assert not r["fell"]
    assert r["z_err_rms_m"] < 0.01
    assert r["pitch_err_max_deg"] < 2 and r["roll_err_max_deg"] < 2


def test_walks_forward(scenario):
    r = scenario(gait="walk", vx_mps=0.1, duration_s=8.0)
    assert not r["fell"]
    assert r["forward_m"] >= 0.6  # 0.8 m commanded minus the lead-in
    assert abs(r["lateral_m"]) < 0.1
    assert r["z_err_max_m"] < 0.03


def test_walks_sideways_and_turns(scenario):
    side = scenario(gait="walk", vy_mps=0.08, duration_s=6.0)
    assert not side["fell"] and side["lateral_m"] > 0.3
    turn = scenario(gait="walk", wz_radps=0.3, duration_s=6.0)
    assert not turn["fell"] and turn["yaw_change_deg"] > 60


def test_trots_forward(scenario):
    r = scenario(gait="trot", vx_mps=0.3, duration_s=5.0)
    assert not r["fell"]
    assert r["forward_m"] >= 1.1


def test_baseline_sags_under_a_load_as_the_pd_law_predicts(scenario):
    r = scenario(payload_kg=6.0, duration_s=4.0)
    assert not r["fell"]
    predicted_m = 6.0 * 9.81 / (12.45 * 50.0)  # dm g / (m_bar K_P,z)
    assert r["z_err_final_m"] >= 0.06
    assert r["z_err_final_m"] == pytest.approx(predicted_m, rel=0.2)


def test_sideways_push_is_rejected(scenario):
    r = scenario(duration_s=4.0, pushes=[Push((0.0, 60.0, 0.0), 2.0, 0.1)])
    assert not r["fell"]
    assert abs(r["lateral_m"]) < 0.1


def test_a_hard_push_is_detected_as_a_fall(scenario):
    r = scenario(duration_s=3.0, pushes=[Push((0.0, 600.0, 0.0), 1.5, 0.4, point="top")])
    assert r["fell"]


def test_standing_ignores_a_speed_command(scenario):
    r = scenario(vx_mps=0.3, wz_radps=0.5, duration_s=3.0)
    assert not r["fell"]
    assert abs(r["forward_m"]) < 0.03 and abs(r["yaw_change_deg"]) < 2


def test_footholds_are_pinned_stance_feet_and_planned_swing_landings():
    import numpy as np

    from a1studio.control.config import ControllerConfig
    from a1studio.control.controller import Command, Controller
    from a1studio.scenarios import Scenario, parameter_values
    from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
    from a1studio.sim.world import WorldConfig

    values = parameter_values(Scenario())  # the realistic world: rubber feet that sink ~1 cm
    robot = MujocoRobot(SimConfig(world=WorldConfig.from_values(values)))
    controller = Controller(ControllerConfig.from_values(values))
    command = Command(vx_mps=0.1, gait="walk")
    state = robot.read_state()
    for _ in range(1000):
        state = robot.exchange(controller.step(state, command, robot.dt_s))
        out = controller.output
        swing = np.flatnonzero(~out.contact)
        if len(swing) and 0.4 < controller.gait.phase % 0.25 * 4 < 0.6:  # mid-swing
            break
    leg = int(swing[0])
    feet = np.array([robot.data.site(f"{name}_foot").xpos for name in ("FR", "FL", "RR", "RL")])
    stance = out.contact
    contact_points = feet * [1.0, 1.0, 0.0]  # under the foot centres, on the floor (z = 0)
    np.testing.assert_allclose(out.footholds_m[stance], contact_points[stance], atol=0.01)  # pinned where they stand
    ahead = out.footholds_m[leg, 0] - feet[leg, 0]
    assert 0.0 < ahead < 0.25 and abs(out.footholds_m[leg, 2]) < 0.01  # ahead, on the ground


def test_the_trot_gains_keep_the_loaded_trunk_up_where_the_walk_gains_do_not(scenario):
    """With 6 kg the baseline trots 9 cm low; the paper's walk gains (K_P,roll 80, K_D 50) let it roll over
    (at 6.5 s), the stiffer trot roll loop holds it level."""
    walk_gains = {"trot.kp_roll": 80.0, "trot.kp_pitch": 80.0, "trot.kd_roll": 50.0, "trot.kd_pitch": 50.0}
    with_walk_gains = scenario(gait="trot", vx_mps=0.3, payload_kg=6.0, duration_s=8.0, overrides=walk_gains)
    trot = scenario(gait="trot", vx_mps=0.3, payload_kg=6.0, duration_s=8.0)
    assert not trot["fell"] and trot["forward_m"] > 2.0
    assert trot["pitch_err_max_deg"] < 10 and trot["roll_err_max_deg"] < 10
    assert with_walk_gains["fell"] or with_walk_gains["roll_err_max_deg"] > 3 * trot["roll_err_max_deg"]
