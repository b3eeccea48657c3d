"""Click to go, headless: the goal-seeking law walks the simulated A1 to a goal (`scenario --goal`)."""

import pytest

from a1studio.goal import Goal


@pytest.mark.parametrize("controller", ["baseline", "adaptive"])
def test_a_goal_1_m_ahead_and_half_a_metre_left_is_reached_within_5_cm(scenario, controller):
    r = scenario(controller=controller, goal=Goal(1.0, 0.5), duration_s=10.0)
    assert not r["fell"]
    assert r["goal_reached"] and r["goal_reached_s"] < 9.0  # then it stands there
    assert r["goal_err_m"] < 0.05
    assert r["roll_err_max_deg"] < 15 and r["pitch_err_max_deg"] < 15


def test_a_goal_yaw_behind_the_robot_is_faced_within_5_deg(scenario):
    r = scenario(controller="adaptive", goal=Goal(-0.3, 0.0, 3.1416), duration_s=20.0)
    assert not r["fell"] and r["goal_reached"]
    assert r["goal_err_m"] < 0.05 and r["goal_yaw_err_deg"] < 5.0
