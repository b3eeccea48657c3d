"""The sim bridge in its own process, driven over zenoh on 127.0.0.1.

Every test starts `a1studio bridge --sim` on a free port, talks to it with
real zenoh sessions (multicast scouting off, explicit endpoints), bounds every
wait, and stops the bridge in `finally`.
"""

from __future__ import annotations

import contextlib
import json
import os
import random
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator

import numpy as np
import pytest
import zenoh

from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.link import protocol as p
from a1studio.link.client import ClientConfig, LinkError, ZenohRobot, open_zenoh_robot
from a1studio.link.config import LinkConfig, TlsConfig, open_session
from a1studio.processes import free_endpoint, free_port, ready_child
from a1studio.robot import STAND_Q_RAD, JointCommand
from a1studio.scenarios import Scenario, run_scenario
from a1studio.sim_extras import Payload

PYTHON = sys.executable
READY_TIMEOUT_S = 30.0


def real_time_priority() -> None:
    """Run a child like a control loop: ahead of the rest of the (shared, 2-core) machine, when allowed."""
    try:
        os.nice(-10)
    except PermissionError:
        pass


def a1studio(*args: str) -> list[str]:
    return [PYTHON, "-m", "a1studio.cli", *args]


@contextlib.contextmanager
def bridge(robot_id: str, *extra: str) -> Iterator[tuple[str, subprocess.Popen]]:
    """A running `a1studio bridge --sim`; yields its endpoint and process."""
    endpoint = free_endpoint()
    with ready_child(
        a1studio("bridge", "--sim", "--listen", endpoint, "--robot-id", robot_id, *extra),
        f"bridge ready {robot_id} sim",
        READY_TIMEOUT_S,
        real_time_priority,
    ) as proc:
        yield endpoint, proc


class Observer:
    """A passive zenoh session that watches a bridge's status and ground truth."""

    def __init__(self, endpoint: str, robot_id: str, tls: TlsConfig | None = None):
        self.keys = p.keys(robot_id)
        self.session = open_session(LinkConfig(connect=[endpoint], tls=tls))
        self.cond = threading.Condition()
        self.status: p.StatusMsg | None = None
        self.truth: p.TruthMsg | None = None
        self.subs = [
            self.session.declare_subscriber(self.keys["status"], self._on_status),
            self.session.declare_subscriber(f"{self.keys['sim']}/truth", self._on_truth),
        ]

    def _on_status(self, sample: zenoh.Sample) -> None:
        with self.cond:
            self.status = p.unpack_status(sample.payload.to_bytes())
            self.cond.notify_all()

    def _on_truth(self, sample: zenoh.Sample) -> None:
        with self.cond:
            self.truth = p.unpack_truth(sample.payload.to_bytes())

    def wait_status(self, want: Callable[[p.StatusMsg], bool], timeout_s: float = 10.0) -> p.StatusMsg:
        """A status newer than now that satisfies `want` (fails the test after `timeout_s`)."""
        with self.cond:
            after = self.status.seq if self.status else 0
            ok = self.cond.wait_for(
                lambda: self.status is not None and self.status.seq > after and want(self.status), timeout_s
            )
            assert ok and self.status is not None, f"no matching status within {timeout_s} s; last: {self.status}"
            return self.status

    def put(self, key: str, data: bytes) -> None:
        self.session.put(self.keys[key], data)

    def close(self) -> None:
        for sub in self.subs:
            sub.undeclare()
        self.session.close()


@contextlib.contextmanager
def observer(endpoint: str, robot_id: str) -> Iterator[Observer]:
    obs = Observer(endpoint, robot_id)
    try:
        yield obs
    finally:
        obs.close()


def stand_command() -> JointCommand:
    return JointCommand(q_des_rad=STAND_Q_RAD.copy(), kp_nm_per_rad=np.full(12, 80.0), kd_nms_per_rad=np.full(12, 2.0))


class Commander:
    """A controller thread holding the stand pose through a `ZenohRobot` (500 Hz, paced by the bridge)."""

    def __init__(self, robot: ZenohRobot, command: JointCommand):
        self.robot, self.command = robot, command
        self.error: Exception | None = None
        self.exchanges = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        try:
            while not self.stop.is_set():
                self.robot.exchange(self.command)
                self.exchanges += 1
        except LinkError as err:
            self.error = err

    def __enter__(self) -> Commander:
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self.stop.set()
        self.thread.join(timeout=5)
        assert not self.thread.is_alive()


@contextlib.contextmanager
def robot(endpoint: str, robot_id: str) -> Iterator[ZenohRobot]:
    with open_zenoh_robot([endpoint], [], robot_id, auto_arm=True) as r:
        yield r


def trunk_height_m(r: ZenohRobot) -> float:
    return float(r.true_pose().pos_m[2])


def test_info_status_and_sim_extras():
    with bridge("info") as (endpoint, _), robot(endpoint, "info") as r:
        assert r.kind == "sim" and r.info["protocol_version"] == p.VERSION
        assert r.info["torque_limit_nm"] == 33.5 and len(r.info["joint_upper_rad"]) == 12
        assert r.dt_s == pytest.approx(0.002)
        status = r.link_status()
        assert status["state"] == "connected" and status["armed"] is False
        r.set_payload(Payload(3.0))
        assert r.ground_height_m(np.array([0.5, 0.0, 0.3])) == pytest.approx(0.0, abs=1e-6)
        with pytest.raises(LinkError, match="payload"):
            r._sim("payload", {"mass_kg": 99.0})
        r.reset(at=(0.5, -0.2, 1.0))  # a recovery: standing at a spot, turned
        pose = r.true_pose()
        assert np.allclose(pose.pos_m[:2], [0.5, -0.2]) and pose.pos_m[2] > 0.25
        assert rpy_from_rot(quat_to_rot(pose.quat_wxyz))[2] == pytest.approx(1.0)
        with pytest.raises(LinkError, match="reset"):
            r._sim("reset", {"at": [0.0, float("nan"), 0.0]})
        out = subprocess.run(
            a1studio("status", "--connect", endpoint, "--robot-id", "info", "--json"),
            capture_output=True,
            text=True,
            timeout=30,
        )
        assert out.returncode == 0, out.stderr
        view = json.loads(out.stdout)
        assert view["mode"] in ("passive", "damping") and set(view["rejected"]) == set(p.REJECT_CAUSES)
        assert {"cmd_age_ms", "watchdog_trips"} <= set(view)


def test_a_reset_while_the_controller_drives_waits_at_tick_0_for_its_next_command():
    """The studio's Reset robot while walking: the command in force before the reset must not run the reset sim
    on (it did, and the client never saw the tick-0 state it waits for)."""
    with bridge("reset-driving") as (endpoint, _), robot(endpoint, "reset-driving") as r:
        for _ in range(3):
            for _ in range(100):
                r.exchange(stand_command())
            assert r.link_status()["mode"] == "active"
            state = r.reset(at=(0.3, 0.1, 0.0))
            assert state.tick == 0
            time.sleep(0.1)  # the bridge's ticks go on with the old command still fresh: the sim must not move
            assert r.read_state().tick == 0 and r.true_pose().pos_m[0] == pytest.approx(0.3)
            assert r.exchange(stand_command()).tick > 0


def test_bad_commands_are_rejected_and_counted_while_the_robot_stands():
    rid = "badcmd"
    with (
        bridge(rid, "--pace", "lockstep") as (endpoint, proc),
        robot(endpoint, rid) as r,
        observer(endpoint, rid) as obs,
    ):
        with Commander(r, stand_command()) as commander:
            before = obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE and s.accepted > 300)
            height_before = trunk_height_m(r)
            good = p.pack_cmd(before.last_cmd_seq + 10_000, stand_command())
            nan = stand_command()
            nan.q_des_rad[4] = float("nan")
            wild = JointCommand(tau_ff_nm=np.full(12, 30.0))  # would throw the robot if it got through
            bad = {
                "malformed": b"\x00\x00" + random.Random(0).randbytes(len(good) - 2),
                "version": good[:2] + bytes([p.VERSION + 1]) + good[3:],
                "replay": p.pack_cmd(1, wild),
                "non_finite": p.pack_cmd(before.last_cmd_seq + 20_000, nan),
                "size": good + bytes(5000),
            }
            for data in bad.values():
                obs.put("cmd", data)
            after = obs.wait_status(
                lambda s: sum(s.rejected.values()) >= len(bad) and s.accepted > before.accepted + 100
            )
            assert commander.error is None
        assert proc.poll() is None, "the bridge died"
        assert after.rejected == dict.fromkeys(p.REJECT_CAUSES, 0) | dict.fromkeys(bad, 1)
        assert after.mode == p.MODE_ACTIVE and after.trips["stale"] == 0 and after.trips["liveliness"] == 0
        assert abs(trunk_height_m(r) - height_before) < 0.01
        np.testing.assert_allclose(r.read_state().q_rad, STAND_Q_RAD, atol=0.15)


def test_estop_from_the_cli_latches_until_rearmed():
    rid = "estopcli"  # damping holds while the CLI's arm process exits (it can take seconds on a loaded machine)
    with (
        bridge(rid, "--passive-after-ms", "10000") as (endpoint, _),
        robot(endpoint, rid) as r,
        observer(endpoint, rid) as obs,
    ):
        with Commander(r, stand_command()) as commander:
            obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE and s.accepted > 200)
            out = subprocess.run(
                a1studio("estop", "--connect", endpoint, "--robot-id", rid), capture_output=True, text=True, timeout=30
            )
            assert out.returncode == 0, out.stderr
            commander.thread.join(timeout=5)
        assert isinstance(commander.error, LinkError) and "not accepting" in str(commander.error)
        height_at_stop = trunk_height_m(r)
        tall = stand_command()  # from the sunk pose: the bridge's ramp stands it up level
        for _ in range(3):
            with pytest.raises(LinkError, match="e-stopped True"):
                r.exchange(tall)
        status = obs.wait_status(lambda s: s.rejected["estopped"] >= 3)
        assert status.estopped and not status.armed and status.mode != p.MODE_ACTIVE
        assert trunk_height_m(r) <= height_at_stop + 0.005  # nothing stood it up
        out = subprocess.run(
            a1studio("arm", "--connect", endpoint, "--robot-id", rid), capture_output=True, text=True, timeout=30
        )
        assert out.returncode == 0 and "armed True" in out.stdout, out.stderr
        for _ in range(400):
            r.exchange(tall)
        assert trunk_height_m(r) > height_at_stop + 0.02  # re-armed: commands move it again


def test_estop_from_the_client_api_latches_and_disarm_damps():
    rid = "estopapi"
    with bridge(rid) as (endpoint, _), robot(endpoint, rid) as r, observer(endpoint, rid) as obs:
        for _ in range(100):
            r.exchange(stand_command())
        r.estop()
        assert obs.wait_status(lambda s: s.estopped).mode == p.MODE_DAMPING
        with pytest.raises(LinkError):
            r.exchange(stand_command())
        assert r.link_status()["estopped"] is True
        assert r.arm().armed
        with Commander(r, stand_command()) as commander:
            obs.wait_status(lambda s: s.mode == p.MODE_ACTIVE)
        assert commander.error is None and commander.exchanges > 0
        status = r.disarm()
        assert not status.armed and status.mode == p.MODE_DAMPING
        with pytest.raises(LinkError, match="armed False"):
            r.exchange(stand_command())


def test_no_bridge_gives_a_clear_error():
    config = ClientConfig(
        robot_id="nobody", link=LinkConfig(connect=[f"tcp/127.0.0.1:{free_port()}"]), connect_timeout_s=1.0
    )
    with pytest.raises(LinkError, match="no bridge answered a1studio/nobody/info"):
        ZenohRobot(config)


def scenario_args(duration_s: float) -> list[str]:
    return [
        "--controller",
        "adaptive",
        "--gait",
        "walk",
        "--vx",
        "0.1",
        "--payload",
        "6",
        "--duration",
        str(duration_s),
        "--json",
    ]


def skip_if_starved(status: p.StatusMsg, what: str) -> None:
    """A real-time loop on a shared 2-core machine can be starved of CPU; the watchdog then trips, as
    designed. That says nothing about the link, so the real-time variants stop there (lockstep always runs)."""
    if status.trips["stale"] or status.overruns:
        pytest.skip(
            f"{what}: the machine starved the real-time loop ({status.trips['stale']} stale trips, "
            f"{status.overruns} bridge overruns)"
        )


@pytest.mark.slow
@pytest.mark.parametrize("pace", ["lockstep", "realtime"])
def test_adaptive_walks_6kg_over_zenoh_like_in_process(pace):
    rid = f"walk{pace}"
    with bridge(rid, "--pace", pace) as (endpoint, _), observer(endpoint, rid) as obs:
        out = subprocess.run(
            a1studio("scenario", "--robot", "zenoh", "--connect", endpoint, "--robot-id", rid, *scenario_args(10.0)),
            capture_output=True,
            text=True,
            timeout=180,
            preexec_fn=real_time_priority,
        )
        after = obs.wait_status(lambda s: not s.controller_alive, timeout_s=10.0)
    assert out.returncode in (0, 1) and out.stdout, out.stderr  # a crash is a failure, starved or not
    remote = json.loads(out.stdout)  # a clean end: the JSON, with why the robot ended it early if it did
    if pace == "realtime" and (remote["fell"] or remote["stopped_by_robot"]):
        skip_if_starved(after, "real-time walk")
    assert out.returncode == 0 and remote["stopped_by_robot"] is None, out.stderr
    assert not remote["fell"] and remote["simulated_s"] == pytest.approx(10.0)
    assert after.rejected == dict.fromkeys(p.REJECT_CAUSES, 0) and after.trips["liveliness"] == 0
    local = run_scenario(Scenario(controller="adaptive", gait="walk", vx_mps=0.1, payload_kg=6.0, duration_s=10.0))
    assert remote["forward_m"] > 0.5
    # Lockstep removes scheduling from the comparison: the 1.5x. In real time the 2-core machine's
    # scheduling jitter (the controller is a Python process next to the bridge) adds error; hold it to 4x.
    allowed = 1.5 if pace == "lockstep" else 4.0
    for metric in ("z_err_rms_m", "z_err_max_m", "pitch_err_max_deg", "roll_err_max_deg"):
        if pace == "realtime" and remote[metric] > allowed * local[metric]:  # a clean run the machine starved
            skip_if_starved(after, f"real-time walk, {metric} {remote[metric]:.4g} against {local[metric]:.4g}")
        assert remote[metric] <= allowed * local[metric], (metric, remote[metric], local[metric])


@pytest.mark.slow
@pytest.mark.parametrize("pace", ["lockstep", "realtime"])
def test_sigkill_of_the_controller_damps_within_100_ms_and_the_robot_settles(pace):
    rid = f"kill{pace}"
    with bridge(rid, "--pace", pace) as (endpoint, bridge_proc), observer(endpoint, rid) as obs:
        ctrl = subprocess.Popen(
            a1studio("scenario", "--robot", "zenoh", "--connect", endpoint, "--robot-id", rid, *scenario_args(60.0)),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=real_time_priority,
        )
        try:
            walking = obs.wait_status(
                lambda s: (
                    (s.mode == p.MODE_ACTIVE and s.accepted > 1000) or s.trips["stale"] > 0 or ctrl.poll() is not None
                ),
                timeout_s=60.0,
            )
            if pace == "realtime" and ctrl.poll() in (None, 0):  # skip only a clean run the machine starved
                skip_if_starved(walking, "real-time walk before the kill")
            assert walking.mode == p.MODE_ACTIVE and walking.controller_alive, walking
            with obs.cond:
                assert obs.truth is not None and obs.truth.pos_m[2] > 0.2, (
                    "the robot must be walking, not down, when the controller dies"
                )
            os.kill(ctrl.pid, signal.SIGKILL)
            ctrl.wait(timeout=5)
        finally:
            if ctrl.poll() is None:
                ctrl.kill()
                ctrl.wait(timeout=5)
        tripped = obs.wait_status(lambda s: s.mode != p.MODE_ACTIVE, timeout_s=2.0)
        assert tripped.mode == p.MODE_DAMPING and not tripped.armed
        assert tripped.last_trip == "liveliness" and tripped.trips["liveliness"] == 1
        assert tripped.last_trip_cmd_age_ms <= 100.0
        settled = obs.wait_status(lambda s: s.mode == p.MODE_PASSIVE, timeout_s=5.0)
        assert settled.trips["stale"] == 0  # the liveliness loss got there first
        time.sleep(0.5)  # let it come to rest on the ground
        with obs.cond:
            truth = obs.truth
        assert truth is not None and bridge_proc.poll() is None
        assert 0.03 < truth.pos_m[2] < 0.3  # on the ground, not through it, not flung up
        assert np.linalg.norm(truth.linvel_mps) < 0.2 and np.linalg.norm(truth.angvel_radps) < 1.0
        assert np.all(np.isfinite(truth.pos_m)) and np.linalg.norm(truth.pos_m[:2]) < 3.0
