"""Drive the controller tick by tick and switch the adaptive part on mid-walk.

The robot carries 6 kg it was not told about; the baseline sags by about
dm g / (m_bar K_P,z) ~ 9.5 cm, the adaptive controller lifts it back. Prints the
height every half second.

    .venv/bin/python examples/02_switch_live.py
"""

from a1studio.control.config import ControllerConfig
from a1studio.control.controller import Command, Controller
from a1studio.params import load_preset
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim_extras import Payload

robot = MujocoRobot()  # MujocoRobot(SimConfig(model_path=...)) for another A1 description
robot.set_payload(Payload(mass_kg=6.0))
# The controller drives the robot the model describes; its nominal model starts at the model's figures.
values = robot.facts.nominal_values() | load_preset("iros2021")
controller = Controller(ControllerConfig.from_values(values), robot.facts)
command = Command(vx_mps=0.1, gait="walk")
state = robot.read_state()
for tick in range(10_000):
    if tick == 5_000:
        controller.set_adaptive(True)
        print("-- adaptive on --")
    state = robot.exchange(controller.step(state, command, robot.dt_s))
    if tick % 500 == 0:
        z = robot.true_pose().pos_m[2]
        print(f"t = {state.time_s:4.1f} s  height {z:.3f} m  theta_hat_z {controller.l1.state.theta_hat[2]:+.2f} m/s^2")
