"""The real A1 as a bridge plant: low-level UDP with the `a1_wire` codec, no vendor binding.

The socket is bound to `local_port` (8080, as the A1 expects) and connected
to the robot's low-level controller (192.168.123.10:8007), so the kernel
delivers only the robot's datagrams; it never blocks. Each tick:

* `sense()` drains every datagram that arrived; the last valid one is the
  state (bad sizes and CRCs are counted and dropped). A reading is fresh
  when a valid datagram came whose tick advanced (modulo 2^32).
* `step(cmd, mode)` sends one 610-byte command, only when `live`. Passive is
  the SDK's idle form (servo mode, no position or velocity target, zero
  gains and torque); damping and active carry the gate's q, dq, kp, kd, tau.
  With `reply_wait_s` > 0 (lockstep, for `fake-a1 --pace lockstep`) it then
  waits up to that long for the robot's answer, one frame in flight at a
  time; after `reply_retries` unanswered frames in a row (the gate has
  declared the robot lost by then) it stops waiting until the robot answers
  again.

Without `live` nothing is ever sent: a dry run that shows the robot's state.
`close()` sends `close_frames` damping frames one tick apart (when live)
before it closes the socket. Foot force is published in newtons with a
complete `FootCalibration`, else as NaN (and the raw counts always).
Motor i of the wire (FR_0 = 0 ... RL_2 = 11) is joint i of `a1studio.robot`.
"""

from __future__ import annotations

import errno
import ipaddress
import select
import socket
import time
from dataclasses import dataclass

import numpy as np

from a1studio.link import a1_wire as wire
from a1studio.link import protocol as p
from a1studio.link.feet import FootCalibration
from a1studio.link.plant import LinkCounters, Sensed
from a1studio.link.remote import decode_remote
from a1studio.robot import NUM_JOINTS, JointCommand, RobotState

TICK_MODULO = 2**32


@dataclass(frozen=True)
class UdpConfig:
    """The robot's address and the PC's port, whether frames are sent, lockstep waiting, close frames."""

    robot_ip: str = "192.168.123.10"
    robot_port: int = 8007
    local_port: int = 8080
    live: bool = False
    reply_wait_s: float = 0.0  # > 0: after each frame, wait this long for the robot's answer (lockstep)
    reply_retries: int = 10  # lockstep: unanswered frames in a row before it stops waiting
    damping_kd: float = 1.5  # N m s/rad, of the damping frames sent on close
    close_frames: int = 10

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad setting."""
        try:
            ipaddress.IPv4Address(self.robot_ip)
        except ValueError:
            raise ValueError(
                f"--robot-ip: expected an IPv4 address like 192.168.123.10, got {self.robot_ip!r}"
            ) from None
        for flag, port in (("--robot-port", self.robot_port), ("--local-port", self.local_port)):
            if not 0 < port < 65536:
                raise ValueError(f"{flag}: expected a port in 1..65535, got {port}")
        if self.reply_wait_s and not self.live:
            raise ValueError("--pace lockstep with --hardware: needs --live (a dry run sends nothing to answer)")


def tick_advanced(new: int, old: int | None) -> bool:
    """The robot's u32 tick moved forward (by less than half its range, so a wrap counts)."""
    return old is None or 0 < (new - old) % TICK_MODULO < TICK_MODULO // 2


class HardwarePlant:
    """The real A1 (or `fake-a1`) behind the bridge; a dry run unless `live`."""

    kind = "real"
    dt_s = 0.001

    def __init__(self, config: UdpConfig, feet: FootCalibration | None = None):
        config.validate()
        if feet is not None and not feet.complete:
            raise ValueError("--feet: the calibration has zeros but no scale (run a1studio calibrate-feet scale)")
        self.config, self.feet = config, feet
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind(("0.0.0.0", config.local_port))
            self.sock.connect((config.robot_ip, config.robot_port))
        except OSError as err:
            self.sock.close()
            raise ValueError(
                f"--local-port {config.local_port} / --robot-ip {config.robot_ip}:{config.robot_port}: "
                f"{err.strerror or err} (is another bridge running?)"
            ) from None
        self.sock.setblocking(False)
        self.tick = 0
        self.rx_valid = self.rx_bad = self.tx_frames = self.tx_errors = 0
        self.last_error = ""
        self._frame = wire.init_cmd()
        self._robot_tick: int | None = None
        self._latest: dict | None = None
        self._unanswered = 0  # lockstep: frames in a row the robot did not answer
        self._closed = False

    @property
    def supports_lockstep(self) -> bool:
        """Live and waiting for each answer (only `fake-a1 --pace lockstep` answers that way)."""
        return self.config.live and self.config.reply_wait_s > 0

    def describe(self) -> dict:
        """The link's settings and the feet calibration, for `info`."""
        c = self.config
        return {
            "live": c.live,
            "robot_address": f"{c.robot_ip}:{c.robot_port}",
            "local_port": c.local_port,
            "feet_calibrated": self.feet is not None,
            "feet_robot": self.feet.robot if self.feet else "",
        }

    def counters(self) -> LinkCounters:
        """Datagrams received (valid, bad) and sent."""
        return LinkCounters(self.rx_valid, self.rx_bad, self.tx_frames)

    # -- receiving ---------------------------------------------------------------------------
    def sense(self) -> Sensed:
        """Drain the socket; the latest valid state (fresh if its tick advanced)."""
        fresh = False
        while True:
            try:
                data = self.sock.recv(2048)
            except BlockingIOError:
                break
            except ConnectionRefusedError:  # the robot's port is closed (ICMP): nothing to read
                self.last_error = "robot port unreachable"
                break
            try:
                decoded = wire.decode_state(data)
            except wire.WireError as err:
                self.rx_bad += 1
                self.last_error = str(err)
                continue
            self.rx_valid += 1
            self._latest = decoded
            if tick_advanced(decoded["tick"], self._robot_tick):
                self._robot_tick = decoded["tick"]
                fresh = True
        if fresh:
            self._unanswered = 0
        return self._sensed(fresh)

    def _sensed(self, fresh: bool) -> Sensed:
        d = self._latest
        if d is None:  # nothing heard yet: a placeholder the gate never acts on (the robot is lost)
            return Sensed(
                RobotState(time_s=self.tick * self.dt_s, tick=self.tick),
                fresh=False,
                feet_calibrated=self.feet is not None,
            )
        motors = d["motorState"][:NUM_JOINTS]
        imu = d["imu"]
        fr, fl, rr, rl = d["footForce"]
        raw = (fr, fl, rr, rl)
        force = self.feet.newtons(raw) if self.feet is not None else np.full(4, np.nan)
        state = RobotState(
            time_s=self.tick * self.dt_s,
            tick=self.tick,
            q_rad=np.array([m["q"] for m in motors]),
            dq_radps=np.array([m["dq"] for m in motors]),
            tau_est_nm=np.array([m["tauEst"] for m in motors]),
            quat_wxyz=np.array(imu["quaternion"], dtype=float),
            gyro_radps=np.array(imu["gyroscope"], dtype=float),
            acc_mps2=np.array(imu["accelerometer"], dtype=float),
            foot_force_n=force,
        )
        return Sensed(
            state,
            fresh,
            np.array([m["temperature"] for m in motors], dtype=float),
            d["tick"],
            self.feet is not None,
            raw,
            decode_remote(d["wirelessRemote"]),
        )

    # -- sending -------------------------------------------------------------------------------
    def _encode(self, cmd: JointCommand, mode: int) -> bytes:
        motors = self._frame["motorCmd"]
        for i in range(NUM_JOINTS):
            m = motors[i]
            m["mode"] = wire.MODE_SERVO
            if mode == p.MODE_PASSIVE:
                m["q"], m["dq"], m["tau"], m["Kp"], m["Kd"] = wire.POS_STOP_F, wire.VEL_STOP_F, 0.0, 0.0, 0.0
            else:
                m["q"], m["dq"] = float(cmd.q_des_rad[i]), float(cmd.dq_des_radps[i])
                m["tau"], m["Kp"], m["Kd"] = (
                    float(cmd.tau_ff_nm[i]),
                    float(cmd.kp_nm_per_rad[i]),
                    float(cmd.kd_nms_per_rad[i]),
                )
        return wire.encode_cmd(self._frame)

    def _send(self, data: bytes) -> None:
        try:
            self.sock.send(data)
            self.tx_frames += 1
        except OSError as err:  # refused (nobody listens yet), no route, buffer full: counted, never fatal
            self.tx_errors += 1
            self.last_error = f"send: {errno.errorcode.get(err.errno or 0, str(err))}"

    def step(self, cmd: JointCommand, mode: int) -> None:
        """One tick: send the gate's command when live (and, in lockstep, wait for the answer)."""
        self.tick += 1
        if not self.config.live:
            return
        self._send(self._encode(cmd, mode))
        if self.config.reply_wait_s > 0 and self._unanswered < self.config.reply_retries:
            readable, _, _ = select.select([self.sock], [], [], self.config.reply_wait_s)
            self._unanswered += not readable

    def close(self) -> None:
        """Damping frames first (when live), then the socket; safe to call twice."""
        if self._closed:
            return
        self._closed = True
        if self.config.live:
            q = self._sensed(False).state.q_rad
            frame = self._encode(JointCommand.damping(q, self.config.damping_kd), p.MODE_DAMPING)
            for _ in range(self.config.close_frames):
                self._send(frame)
                time.sleep(self.dt_s)
        self.sock.close()
