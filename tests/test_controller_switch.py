"""Reconfiguration is all or nothing, and the baseline <-> adaptive switch is bumpless, a re-enable too."""

from __future__ import annotations

import numpy as np
import pytest

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.control.l1 import lyapunov_p, lyapunov_q
from a1studio.params import REGISTRY, load_preset
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim_extras import Payload

PAPER_VALUES = load_preset("iros2021")


@pytest.mark.parametrize("bad", [{"pd.kp_x": 0.0}, {"pd.kd_z": 0.0}, {"l1.q_scale": 100.0}])
def test_a_refused_configuration_changes_nothing(bad):
    paper = ControllerConfig.from_values(PAPER_VALUES)
    controller = Controller(paper)
    p_before = controller.l1.p.copy()
    with pytest.raises(ValueError):
        controller.configure(ControllerConfig.from_values(PAPER_VALUES | bad | {"l1.adaptive": True}))
    assert controller.config is paper and controller.l1.config is paper
    assert not controller.adaptive and not controller.config.adaptive  # the switch in the same change is refused too
    np.testing.assert_array_equal(controller.l1.p, p_before)


def test_every_gain_has_a_lower_bound_above_zero():
    gains = [s for s in REGISTRY if s.name.startswith(("pd.kp_", "pd.kd_"))]
    assert len(gains) == 12 and all(s.lo > 0 for s in gains)
    lowest = ControllerConfig.from_values(PAPER_VALUES | {s.name: s.lo for s in gains})
    q = lyapunov_q(lowest.l1.q_scale, lowest.l1.q_position)
    assert np.min(np.linalg.eigvalsh(lyapunov_p(lowest.kp, lowest.kd, q))) > 0  # the L1 law has its P


def _stand_with_load(controller: Controller, robot: MujocoRobot, ticks: int, state):
    command = Command()
    for _ in range(ticks):
        state = robot.exchange(controller.step(state, command, robot.dt_s))
    return state


def test_re_enabling_the_adaptive_controller_applies_no_stale_adaptation():
    robot = MujocoRobot()
    robot.set_payload(Payload(6.0))
    controller = Controller(ControllerConfig.from_values(PAPER_VALUES | {"l1.adaptive": True}))
    state = _stand_with_load(controller, robot, 2000, robot.read_state())
    learned_u2_z = controller.output.u2[2]
    assert learned_u2_z > 3.0  # about dm g / m_bar = 4.7 m/s^2
    controller.set_adaptive(False)
    state = _stand_with_load(controller, robot, 1000, state)
    assert np.all(controller.output.u2 == 0.0)
    controller.set_adaptive(True)
    state = _stand_with_load(controller, robot, 1, state)
    assert abs(controller.output.u2[2]) < 0.05 * learned_u2_z  # starts from rest, not from the old estimate
    assert np.abs(controller.l1.state.theta_hat).max() < 0.5 * learned_u2_z
    _stand_with_load(controller, robot, 2000, state)
    assert controller.output.u2[2] == pytest.approx(learned_u2_z, rel=0.2)  # and learns the load again
