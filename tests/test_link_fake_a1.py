"""The whole real-robot chain on 127.0.0.1: controller -> zenoh -> `bridge --hardware` -> UDP -> `fake-a1`.

Every process is real and separate (fake-a1 runs MuJoCo behind the A1's own
wire protocol); zenoh sessions have multicast scouting off; every wait is
bounded and every process is stopped in `finally`. Runs that must not depend
on the machine's speed use lockstep pacing at both ends (the bridge waits
for each answer of fake-a1, fake-a1 steps once per command), and times are
read from the bridge's own status, on its tick clock.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest
from hardware_fixture import ChainRobot, FakeRobot, fake_a1, free_udp_port, hardware_bridge
from studio_fixture import studio_on, wait_until
from test_link_bridge import Commander, Observer, a1studio, observer, robot, stand_command

from a1studio.link import a1_wire as wire
from a1studio.link import protocol as p
from a1studio.link.client import LinkError, open_zenoh_robot
from a1studio.link.fake_a1 import FOOT_COUNTS_PER_N, FOOT_OFFSET_COUNTS, frame_kind, motor_command
from a1studio.link.feet import FootCalibration, load_calibration, save_calibration
from a1studio.robot import JOINT_NAMES, STAND_Q_RAD, JointCommand
from a1studio.scenarios import Scenario, run_scenario
from a1studio.ui.headless import HeadlessClient

LOCKSTEP = ("--pace", "lockstep")


def cli(*args: str, timeout_s: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(a1studio(*args), capture_output=True, text=True, timeout=timeout_s)


def arm(obs: Observer, on: bool = True) -> p.StatusMsg:
    """Arm (or disarm) the bridge from the observer's session, as `a1studio arm` does: no controller."""
    for reply in obs.session.get(obs.keys["arm"], payload=p.pack_arm(1, on), timeout=10.0):
        assert reply.ok is not None, reply.err.payload.to_string() if reply.err is not None else "no reply"
        return p.unpack_status(reply.ok.payload.to_bytes())
    raise AssertionError("the bridge did not answer the arm query")


FRAMES_TO_SEE_THE_COOLING = 20  # robot frames [1 ms] after a changed reading before the bridge is sure to have it
HOLD_DAMPING = ("--passive-after-ms", "60000")  # armed without a controller: stay in damping for the test


def exact_feet(path) -> str:
    """fake-a1's documented foot constants as a calibration file."""
    return str(save_calibration(FootCalibration(tuple(FOOT_OFFSET_COUNTS), tuple(1.0 / FOOT_COUNTS_PER_N)), path))


# -- fake-a1's motors ----------------------------------------------------------------------------------
def wire_motors(**first) -> list[dict]:
    """20 decoded motor commands: the SDK's idle form, the first motor changed by `first`."""
    motors = wire.decode_cmd(wire.encode_cmd(wire.init_cmd()))["motorCmd"]
    motors[0] = motors[0] | first
    return motors


def test_fake_motors_follow_the_motor_law_and_the_stop_values():
    law = motor_command(wire_motors(q=0.5, dq=1.0, Kp=20.0, Kd=2.0, tau=3.0))
    assert (law.q_des_rad[0], law.dq_des_radps[0], law.kp_nm_per_rad[0], law.kd_nms_per_rad[0], law.tau_ff_nm[0]) == (
        0.5,
        1.0,
        20.0,
        2.0,
        3.0,
    )
    no_position = motor_command(wire_motors(Kp=20.0, Kd=2.0, dq=0.0))  # q = PosStopF: no Kp term
    assert no_position.kp_nm_per_rad[0] == 0.0 and no_position.kd_nms_per_rad[0] == 2.0
    no_velocity = motor_command(wire_motors(q=0.5, Kp=20.0, Kd=2.0))  # dq = VelStopF: no Kd term
    assert no_velocity.kp_nm_per_rad[0] == 20.0 and no_velocity.kd_nms_per_rad[0] == 0.0
    stopped = motor_command(wire_motors(mode=wire.MODE_STOP, q=0.5, Kp=20.0, tau=3.0))
    assert not (stopped.kp_nm_per_rad.any() or stopped.tau_ff_nm.any())


def test_fake_frames_are_classified_by_what_they_ask_of_the_motors():
    assert frame_kind(wire_motors()) == "passive"
    assert frame_kind(wire_motors(Kd=1.5, dq=0.0)) == "damping"
    assert frame_kind(wire_motors(tau=0.5)) == "active" and frame_kind(wire_motors(Kp=1.0)) == "active"
    assert frame_kind(wire_motors(mode=wire.MODE_STOP, tau=5.0)) == "passive"  # a stopped motor applies nothing


# -- dry run and disarmed frames -----------------------------------------------------------------
def test_a_dry_run_sends_nothing_and_publishes_the_robots_state():
    rid = "dry"
    with (
        fake_a1("realtime") as fake,
        hardware_bridge(rid, fake, live=False) as (endpoint, _),
        observer(endpoint, rid) as obs,
        open_zenoh_robot([endpoint], [], rid) as link,
    ):
        first = link.read_state()
        status = obs.wait_status(lambda s: s.rx_valid > 300)
        assert not status.robot_lost and status.tx_frames == 0 and status.rx_bad == 0
        # The state keeps flowing (read on the link's own clock: a loaded machine may deliver it late).
        wait_until(lambda: link.read_state().tick > first.tick, what="a newer robot state over zenoh")
        later = link.read_state()
        assert link.kind == "real" and link.info["live"] is False
        np.testing.assert_allclose(later.q_rad, STAND_Q_RAD, atol=0.05)  # fake-a1 holds the keyframe
        assert obs.wait_status(lambda s: s.rx_valid > status.rx_valid + 300).tx_frames == 0
        stats = fake.control.query("stats")
    assert stats["received"] == 0 and stats["bad"] == 0 and stats["held"]


def test_live_and_disarmed_every_frame_is_passive_or_damping():
    rid = "disarmed"
    with (
        fake_a1("lockstep") as fake,
        hardware_bridge(rid, fake, *LOCKSTEP, *HOLD_DAMPING) as (endpoint, _),
        observer(endpoint, rid) as obs,
    ):
        wait_until(lambda: fake.control.query("stats")["received"] > 200, what="passive frames")
        assert arm(obs).armed  # armed, but no controller: the bridge holds damping
        wait_until(lambda: fake.control.query("stats")["damping"] > 100, what="damping frames")
        assert not arm(obs, on=False).armed
        stats = fake.control.query("stats")
    assert stats["kp_nonzero"] == 0 and stats["tau_nonzero"] == 0 and stats["active"] == 0 and stats["bad"] == 0
    assert stats["passive"] > 200 and stats["damping"] > 100 and stats["held"]


# -- the closed loop over the whole chain ---------------------------------------------------------
WALK = Scenario(controller="adaptive", gait="walk", vx_mps=0.1, payload_kg=6.0, duration_s=10.0)


@pytest.mark.slow
def test_adaptive_6kg_walk_over_the_hardware_chain_is_like_in_process(tmp_path):
    rid = "chain"
    with (
        fake_a1("lockstep") as fake,
        hardware_bridge(rid, fake, *LOCKSTEP, "--feet", exact_feet(tmp_path / "feet.toml")) as (endpoint, _),
        observer(endpoint, rid) as obs,
    ):
        with open_zenoh_robot([endpoint], [], rid, auto_arm=True) as link:
            chain = run_scenario(WALK, robot=ChainRobot(link, fake.control))
        status = obs.wait_status(lambda s: not s.armed)
        stats = fake.control.query("stats")
    local = run_scenario(WALK)
    assert not chain["fell"] and chain["simulated_s"] == pytest.approx(10.0) and chain["forward_m"] > 0.5
    for metric in ("z_err_rms_m", "z_err_max_m", "pitch_err_max_deg", "roll_err_max_deg"):
        assert chain[metric] <= 1.5 * local[metric], (metric, chain[metric], local[metric])
    assert sum(status.trips.values()) == 0 and sum(status.rejected.values()) == 0 and status.rx_bad == 0
    assert stats["bad"] == 0 and stats["active"] >= 9_990  # 1 kHz frames for 10 s of walking


@pytest.mark.slow
def test_killing_fake_a1_mid_walk_reports_robot_lost_within_20_ms_and_a_new_one_recovers(tmp_path):
    rid = "killfake"
    with fake_a1("lockstep") as fake:
        ports = fake.robot_port, fake.pc_port
        feet = exact_feet(tmp_path / "feet.toml")
        with (
            hardware_bridge(rid, fake, *LOCKSTEP, "--feet", feet) as (endpoint, bridge),
            observer(endpoint, rid) as obs,
        ):
            errors: list[Exception] = []

            def walk() -> None:
                try:
                    with open_zenoh_robot([endpoint], [], rid, auto_arm=True) as link:
                        run_scenario(
                            Scenario(controller="adaptive", gait="walk", vx_mps=0.1, payload_kg=6.0, duration_s=60.0),
                            robot=ChainRobot(link, fake.control),
                        )
                except (LinkError, RuntimeError) as err:
                    errors.append(err)

            walker = threading.Thread(target=walk, daemon=True)
            walker.start()
            wait_until(lambda: fake.control.query("stats")["sim_time_s"] > 2.0, timeout_s=120.0, what="2 s of walk")
            assert fake.control.query("truth")["pos_m"][2] > 0.2  # walking, not down
            os.kill(fake.proc.pid, signal.SIGKILL)
            fake.proc.wait(timeout=5)
            lost = obs.wait_status(lambda s: s.last_trip == "robot_lost", timeout_s=30.0)
            assert lost.robot_lost and lost.mode == p.MODE_DAMPING and not lost.armed
            assert lost.last_trip_value <= 20.0  # ms of the bridge's tick clock, last fresh datagram -> trip
            walker.join(timeout=30)
            assert not walker.is_alive() and errors  # the controller was told, it did not walk on blind
            assert bridge.poll() is None and obs.wait_status(lambda s: s.robot_lost).trips["robot_lost"] == 1

            with fake_a1("lockstep", *ports) as second:
                obs.wait_status(lambda s: not s.robot_lost, timeout_s=30.0)  # answers again: not lost ...
                assert not obs.wait_status(lambda s: True).armed  # ... but nothing moves until re-armed
                assert second.control.query("stats")["active"] == 0
                with robot(endpoint, rid) as link, Commander(link, stand_command()) as commander:
                    active = obs.wait_status(
                        lambda s: s.mode == p.MODE_ACTIVE and s.accepted > lost.accepted + 500, timeout_s=60.0
                    )
                assert commander.error is None and active.armed and not active.robot_lost
                assert second.control.query("truth")["pos_m"][2] > 0.2 and second.control.query("stats")["active"] > 500


# -- limits trip damping, the bridge lives on --------------------------------------------------------
def swing_calf(tau_nm: float) -> JointCommand:
    """Hold every joint softly where it stands and push the front-right calf."""
    cmd = JointCommand(q_des_rad=STAND_Q_RAD.copy(), kp_nm_per_rad=np.full(12, 5.0), kd_nms_per_rad=np.full(12, 0.2))
    cmd.kp_nm_per_rad[2] = cmd.kd_nms_per_rad[2] = 0.0
    cmd.tau_ff_nm[2] = tau_nm
    return cmd


@pytest.mark.parametrize(
    ("cause", "limits"),
    [
        ("velocity", ("--dq-limit", "8")),
        ("power", ("--power-limit-w", "30", "--power-hold-ms", "5")),
    ],
)
def test_a_joint_past_a_limit_trips_damping_with_that_cause_and_the_bridge_lives_on(cause, limits):
    rid = f"trip{cause}"
    # The trip's damping must outlast the checks below on a loaded machine: the bridge's own fall-back to passive
    # (1 s after the last command by default) is another test's subject.
    with (
        fake_a1("lockstep") as fake,
        hardware_bridge(rid, fake, *LOCKSTEP, *limits, *HOLD_DAMPING) as (endpoint, bridge),
        observer(endpoint, rid) as obs,
    ):
        fake.control.query("hang", height_m=0.6)  # legs free in the air
        with robot(endpoint, rid) as link, Commander(link, swing_calf(10.0)) as commander:
            tripped = obs.wait_status(lambda s: s.last_trip != "none", timeout_s=30.0)
        assert isinstance(commander.error, LinkError)  # the controller was refused from the trip on
        assert tripped.last_trip == cause and tripped.mode == p.MODE_DAMPING and not tripped.armed
        joint = JOINT_NAMES[tripped.last_trip_joint] if tripped.last_trip_joint >= 0 else None
        assert joint == ("FR_calf" if cause == "velocity" else None)
        assert tripped.last_trip_value > (8.0 if cause == "velocity" else 30.0)
        time.sleep(0.3)
        assert bridge.poll() is None and obs.wait_status(lambda s: True).trips[cause] == 1
        assert fake.control.query("stats")["last_frames"][-5:] == ["damping"] * 5


def test_motor_temperature_and_tilt_trip_with_their_causes():
    rid = "heat"
    with (
        fake_a1("lockstep") as fake,
        hardware_bridge(rid, fake, *LOCKSTEP, *HOLD_DAMPING) as (endpoint, _),
        observer(endpoint, rid) as obs,
    ):
        assert arm(obs).armed
        fake.control.query("temperature", celsius=82, joint="RL_thigh")
        hot = obs.wait_status(lambda s: s.last_trip != "none")
        assert (hot.last_trip, hot.last_trip_value) == ("temperature", 82.0)
        assert JOINT_NAMES[hot.last_trip_joint] == "RL_thigh"
        assert not hot.armed and hot.mode == p.MODE_DAMPING
        fake.control.query("temperature", celsius=40)
        cooled_from = obs.wait_status(lambda s: True).robot_tick  # frames in flight may still read 82 C
        obs.wait_status(lambda s: s.robot_tick > cooled_from + FRAMES_TO_SEE_THE_COOLING * 1000)
        assert arm(obs).armed
        fake.control.query("hang", height_m=0.6, roll_deg=70.0)
        tilted = obs.wait_status(lambda s: s.trips["tilt"] > 0)
        assert tilted.last_trip == "tilt" and tilted.last_trip_value == pytest.approx(70.0, abs=0.5)
        assert not tilted.armed and tilted.trips["temperature"] == 1


# -- stopping the bridge ----------------------------------------------------------------------------
def test_sigterm_while_armed_leaves_damping_frames_last():
    rid = "term"
    with fake_a1("lockstep") as fake:
        with (
            hardware_bridge(rid, fake, *LOCKSTEP) as (endpoint, bridge),
            observer(endpoint, rid) as obs,
            robot(endpoint, rid) as link,
            Commander(link, stand_command()),
        ):
            obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE and s.accepted > 200, timeout_s=30.0)
            bridge.send_signal(signal.SIGTERM)
            assert bridge.wait(timeout=20) == 0
        stats = fake.control.query("stats")
    assert stats["active"] > 200 and stats["last_frames"][-10:] == ["damping"] * 10


# -- the robot's own remote ------------------------------------------------------------------------------
def test_holding_l2_and_b_latches_the_estop_in_the_bridge_with_no_studio():
    rid = "remote"
    with (
        fake_a1("lockstep") as fake,
        hardware_bridge(rid, fake, *LOCKSTEP, *HOLD_DAMPING) as (endpoint, _),
        observer(endpoint, rid) as obs,
    ):
        assert arm(obs).armed and not obs.wait_status(lambda s: True).controller_alive  # nobody drives it
        fake.control.query("remote", buttons=["L2"])  # half the combination: nothing happens
        wait_until(lambda: fake.control.query("stats")["received"] > 300, what="frames with L2 held")
        assert obs.wait_status(lambda s: True).armed
        fake.control.query("remote", buttons=["L2", "B"])
        stopped = obs.wait_status(lambda s: s.estopped)
        assert stopped.last_trip == "remote_estop" and stopped.mode == p.MODE_DAMPING and not stopped.armed
        fake.control.query("remote", buttons=[])  # let go: still latched
        time.sleep(0.3)
        assert obs.wait_status(lambda s: True).estopped
        cleared = arm(obs)
        assert cleared.armed and not cleared.estopped and cleared.trips["remote_estop"] == 1


def test_the_remotes_sticks_and_buttons_reach_zenoh():
    rid = "sticks"
    with (
        fake_a1("realtime") as fake,
        hardware_bridge(rid, fake, live=False) as (endpoint, _),
        open_zenoh_robot([endpoint], [], rid) as link,
    ):
        fake.control.query("remote", buttons=["A", "up"], lx=-0.5, ly=0.75, rx=0.25, l2=1.0)
        wait_until(lambda: getattr(link.remote(), "ly", None) == 0.75, what="the remote on zenoh")
        remote = link.remote()
        assert remote is not None and remote.buttons == {"A", "up"}
        assert (remote.lx, remote.rx, remote.ry, remote.l2) == (-0.5, 0.25, 0.0, 1.0)


# -- foot calibration ------------------------------------------------------------------------------------
def test_calibrate_feet_in_the_air_then_standing_gives_newtons(tmp_path):
    path = tmp_path / "a1-test.toml"
    with fake_a1("realtime") as fake:  # the zero: straight from the robot, no bridge, the robot in the air
        fake.control.query("hang", height_m=0.6)
        out = cli(
            "calibrate-feet",
            "zero",
            "--robot-ip",
            "127.0.0.1",
            "--robot-port",
            str(fake.robot_port),
            "--local-port",
            str(fake.pc_port),
            "--out",
            str(path),
            "--robot",
            "test-dog",
            "--json",
        )
        assert out.returncode == 0, out.stderr
    zero = json.loads(out.stdout)["zero_counts"]
    np.testing.assert_allclose(zero, FOOT_OFFSET_COUNTS)
    assert not load_calibration(path).complete
    rid = "calib"
    with fake_a1("lockstep") as fake:  # the scale: through the bridge, the robot standing under a controller
        mass_kg = fake.control.query("info")["mass_kg"]
        with (
            hardware_bridge(rid, fake, *LOCKSTEP) as (endpoint, _),
            robot(endpoint, rid) as link,
            Commander(link, stand_command()),
        ):
            wait_until(lambda: fake.control.query("stats")["sim_time_s"] > 1.5, timeout_s=60.0, what="a still stand")
            out = cli(
                "calibrate-feet",
                "scale",
                "--connect",
                endpoint,
                "--robot-id",
                rid,
                "--feet",
                str(path),
                "--mass-kg",
                f"{mass_kg}",
                "--json",
            )
            assert out.returncode == 0, out.stderr
        calibration = load_calibration(path)
        assert calibration.newton_per_count is not None and calibration.robot == "test-dog"
        np.testing.assert_allclose(calibration.newton_per_count, 1.0 / FOOT_COUNTS_PER_N, rtol=0.15)
        fake.control.query("reset")
        with (
            hardware_bridge(rid, fake, *LOCKSTEP, "--feet", str(path)) as (endpoint, _),
            robot(endpoint, rid) as link,
            Commander(link, stand_command()),
        ):
            standing_from = fake.control.query("stats")["sim_time_s"]
            wait_until(
                lambda: fake.control.query("stats")["sim_time_s"] > standing_from + 2.0,
                timeout_s=60.0,
                what="a calibrated stand",
            )
            force = link.read_state().foot_force_n
            true_n = np.array(fake.control.query("feet")["foot_force_n"])
    assert force.sum() == pytest.approx(true_n.sum(), rel=0.03) and true_n.sum() == pytest.approx(
        mass_kg * 9.81, rel=0.03
    )
    np.testing.assert_allclose(force, true_n, rtol=0.1)


def test_uncalibrated_feet_are_said_to_be_so_and_status_shows_the_state():
    rid = "nocal"
    with (
        fake_a1("realtime") as fake,
        hardware_bridge(rid, fake, live=False) as (endpoint, _),
        open_zenoh_robot([endpoint], [], rid) as link,
    ):
        state = link.read_state()
        assert np.isnan(state.foot_force_n).all() and link.info["feet_calibrated"] is False
        out = cli("status", "--connect", endpoint, "--robot-id", rid, "--state", "--json", "--timeout", "10")
        feet = fake.control.query("feet")  # held still before any frame: the same counts all along
    assert out.returncode == 0, out.stderr
    view = json.loads(out.stdout)["state"]
    assert view["feet_calibrated"] is False and view["foot_force_n"] is None and view["robot_tick"] > 0
    assert view["q_rad"]["FR_calf"] == pytest.approx(STAND_Q_RAD[2], abs=0.01) and abs(view["rpy_deg"][0]) < 1.0
    assert view["foot_raw"] == feet["raw_counts"]  # the sensor's own counts, passed through untouched


def test_hold_with_low_gains_on_a_hanging_robot_checks_each_joints_sign():
    rid = "hold"
    with fake_a1("lockstep") as fake, hardware_bridge(rid, fake, *LOCKSTEP) as (endpoint, _):
        fake.control.query("hang", height_m=0.6)
        out = cli(
            "hold",
            "--connect",
            endpoint,
            "--robot-id",
            rid,
            "--pose",
            "stand",
            "--kp",
            "20",
            "--kd",
            "0.5",
            "--seconds",
            "2",
            "--offset",
            "FR_calf=0.3",
            "--offset",
            "RL_hip=-0.2",
            "--json",
            timeout_s=120.0,
        )
        assert out.returncode == 0, out.stderr
        stats = fake.control.query("stats")
    report = json.loads(out.stdout)
    assert report["joints"]["FR_calf"]["follows"] and report["joints"]["RL_hip"]["follows"]
    assert "follows" not in report["joints"]["FL_calf"] and report["max_error_rad"] < 0.1
    assert report["joints"]["FR_calf"]["target_rad"] == pytest.approx(STAND_Q_RAD[2] + 0.3)
    assert stats["active"] > 500 and stats["last_frames"][-1] != "active"  # disarmed at the end


def test_hold_refuses_a_bad_offset():
    out = cli("hold", "--connect", "tcp/127.0.0.1:1", "--offset", "FR_knee=0.2")
    assert out.returncode == 2 and "--offset: expected JOINT=RAD" in out.stderr


def test_a_bad_feet_file_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "feet.toml"
    bad.write_text("[feet]\nzero_counts = [1, 2, 3]\n")
    out = cli("bridge", "--hardware", "--robot-ip", "127.0.0.1", "--feet", str(bad), "--listen", "tcp/127.0.0.1:0")
    assert out.returncode == 2 and "zero_counts: expected 4 finite numbers" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_the_remotes_sticks_drive_the_robot_when_the_studios_drive_source_is_remote(tmp_path):
    rid = "studioremote"
    with (
        fake_a1("lockstep") as fake,
        hardware_bridge(rid, fake, *LOCKSTEP, "--feet", exact_feet(tmp_path / "feet.toml")) as (endpoint, _),
        open_zenoh_robot([endpoint], [], rid) as link,
        studio_on(link) as studio,
    ):
        session = studio.session
        client = HeadlessClient(studio.url)
        try:
            client.wait_for_label("Drive source")
            session.arm()
            wait_until(lambda: session.arming.armed and session.tick > 300, timeout_s=60.0, what="the armed stand")
            # 0.6 of the walk's 0.25 m/s limit: 0.15 m/s; while the source is still the page the sticks are ignored
            fake.control.query("remote", ly=0.6)
            time.sleep(0.5)
            assert session.params["command.vx_mps"] == 0.0 and session.params["command.gait"] == "stand"
            start_x = fake.control.query("truth")["pos_m"][0]
            client.send_gui_value("Drive source", "Remote")
            wait_until(lambda: session.params["command.vx_mps"] > 0.1, what="the sticks in the command")
            assert session.params["command.gait"] == "walk" and session.params["command.vy_mps"] == 0.0
            wait_until(
                lambda: fake.control.query("truth")["pos_m"][0] > start_x + 0.1,
                timeout_s=120.0,
                what="the robot walking forward",
            )
            fake.control.query("remote")  # sticks centred
            wait_until(lambda: session.params["command.vx_mps"] == 0.0, what="the command back to zero")
            assert session.arming.armed and fake.control.query("truth")["pos_m"][2] > 0.2
        finally:
            client.close()


def test_arming_a_bridge_whose_robot_is_silent_is_refused_with_the_reason():
    rid = "silent"
    nobody = FakeRobot(control=None, robot_port=free_udp_port(), pc_port=free_udp_port(), proc=None)  # type: ignore[arg-type]
    with hardware_bridge(rid, nobody) as (endpoint, _), observer(endpoint, rid) as obs:
        out = cli("arm", "--connect", endpoint, "--robot-id", rid, "--timeout", "10")
        status = obs.wait_status(lambda s: True)
    assert out.returncode == 1 and "refused: cannot arm: robot_lost" in out.stderr
    assert status.robot_lost and not status.armed and status.rx_valid == 0 and status.tx_frames > 0
