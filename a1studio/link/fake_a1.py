"""`a1studio fake-a1`: a MuJoCo A1 behind the A1's own low-level UDP protocol, acting as the robot.

    a1studio fake-a1 [--listen 127.0.0.1:8007] [--pc 127.0.0.1:8080] [--control 127.0.0.1:0]
                     [--pace realtime|lockstep] [--terrain flat] [--seed 0] [--model PATH]
                     [--world ideal|realistic|PATH]

It listens where the A1's low-level controller does (`--listen`), decodes
each 610-byte command with `a1_wire` (CRC checked; bad datagrams are counted
and ignored), and answers with 771-byte states sent to `--pc` (the PC's
port 8080 on a robot) from the listening socket:

* pace realtime: physics at 1 kHz on the monotonic clock; every tick the
  latest valid command is applied and one state is sent.
* pace lockstep: one physics tick per valid command, answered at once by one
  state (for `bridge --hardware --live --pace lockstep`: runs that do not
  depend on scheduling).

The motor law per joint, with the wire's quantisation (tau 1/256 N m, Kp
1/32, Kd 1/16): tau = tau_ff + Kp (q - q_meas) + Kd (dq - dq_meas), clipped
to +-33.5 N m; a q of PosStopF drops the Kp term, a dq of VelStopF the Kd
term, a motor mode other than 0x0A (servo) gives zero torque. Before the
first command every motor is off.

The robot starts (and restarts on `reset`) standing at the stand keyframe,
held still, until the first frame that asks for stiffness or torque (a Kp
or tau not zero): as if someone held it until the controller takes over.
The robot's `tick` counts its own milliseconds in us (u32, wrapping), also
while held.

State: q, dq, tauEst (MuJoCo's actuator torque) per motor, mode of the last
command, temperature (35 degC unless set); IMU quaternion, gyro, accelerometer
(MuJoCo's sensors with the simulation's noise), rpy, temperature 30 degC;
foot force in raw counts, ``round(FOOT_OFFSET_COUNTS + FOOT_COUNTS_PER_N * F)``
with F MuJoCo's touch force [N]; the wireless remote's 40 bytes.

A control socket (`--control`, JSON, one UDP datagram each way) lets tests
and tools see and steer the fake robot; ops (``{"op": NAME, ...}``):
``stats`` (frame counters: received, bad, passive, damping, active,
kp_nonzero, tau_nonzero and the kinds of the last 20 frames), ``truth``
(trunk pose), ``feet`` (true foot forces [N] and their counts), ``info``,
``payload`` (``mass_kg``, ``offset_m``), ``remote`` (``buttons`` list,
``lx ly rx ry l2``), ``temperature`` (``celsius``, optional ``joint``),
``hang`` (``height_m``, ``roll_deg``, ``pitch_deg``: the trunk held in the
air), ``release``, ``reset``. Errors come back as
``{"error": "..."}``; an ``id`` in a request is echoed in its reply.

On start it prints ``fake-a1 ready robot HOST:PORT pc HOST:PORT control HOST:PORT``
and stops cleanly on SIGINT / SIGTERM.
"""

from __future__ import annotations

import argparse
import collections
import json
import math
import select
import signal
import socket
import sys
import threading
import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.link import a1_wire as wire
from a1studio.link.remote import BUTTONS, RemoteState, encode_remote
from a1studio.robot import JOINT_NAMES, NUM_JOINTS, JointCommand
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.sim.options import add_sim_flags, chosen_world, sim_config
from a1studio.sim.world import load_world
from a1studio.sim_extras import Payload

FOOT_OFFSET_COUNTS = np.array([142.0, -37.0, 96.0, 18.0])  # FR, FL, RR, RL: the reading of an unloaded foot
FOOT_COUNTS_PER_N = np.array([2.6, 2.2, 2.9, 2.4])
MOTOR_TEMPERATURE_C = 35
IMU_TEMPERATURE_C = 30
PACES = ("realtime", "lockstep")
FRAME_HISTORY = 20
RESYNC_BEHIND_S = 0.02
BATCH = 20  # datagrams handled per socket before the loop looks at the other one and the clock
_POS_STOP = float(np.float32(wire.POS_STOP_F))
_VEL_STOP = float(np.float32(wire.VEL_STOP_F))


def parse_address(text: str, flag: str) -> tuple[str, int]:
    """ "127.0.0.1:8007" -> ("127.0.0.1", 8007); raises ValueError naming the flag."""
    host, sep, port = text.rpartition(":")
    try:
        number = int(port)
        socket.inet_aton(host)
    except (ValueError, OSError):
        number = -1
    if not sep or not 0 <= number < 65536:
        raise ValueError(f"{flag}: expected HOST:PORT like 127.0.0.1:8007, got {text!r}")
    return host, number


@dataclass(frozen=True)
class FakeA1Config:
    """Where fake-a1 listens (robot protocol, control) and sends its states, its pace, its simulation."""

    listen: tuple[str, int] = ("127.0.0.1", 8007)
    pc: tuple[str, int] = ("127.0.0.1", 8080)
    control: tuple[str, int] = ("127.0.0.1", 0)  # port 0: any free port (printed on the ready line)
    pace: str = "realtime"
    sim: SimConfig = SimConfig()

    def validate(self) -> None:
        """Raise ValueError naming the flag of a bad setting."""
        if self.pace not in PACES:
            raise ValueError(f"--pace: expected one of {', '.join(PACES)}, got {self.pace!r}")


def frame_kind(motors: list[dict]) -> str:
    """ "active" (stiffness or torque asked of a servo motor), "damping" (only Kd), or "passive"."""
    servo = [m for m in motors[:NUM_JOINTS] if m["mode"] == wire.MODE_SERVO]
    if any(m["Kp"] != 0.0 or m["tau"] != 0.0 for m in servo):
        return "active"
    return "damping" if any(m["Kd"] != 0.0 for m in servo) else "passive"


def motor_command(motors: list[dict]) -> JointCommand:
    """The per-joint law the fake motors apply for one decoded command (see module docstring)."""
    cmd = JointCommand()
    for i, m in enumerate(motors[:NUM_JOINTS]):
        if m["mode"] != wire.MODE_SERVO:
            continue
        if m["q"] != _POS_STOP:
            cmd.q_des_rad[i], cmd.kp_nm_per_rad[i] = m["q"], m["Kp"]
        if m["dq"] != _VEL_STOP:
            cmd.dq_des_radps[i], cmd.kd_nms_per_rad[i] = m["dq"], m["Kd"]
        cmd.tau_ff_nm[i] = m["tau"]
    return cmd


@dataclass
class FrameStats:
    """Counters of the command datagrams fake-a1 received (what the tests read through ``stats``)."""

    received: int = 0
    bad: int = 0
    kinds: dict[str, int] = field(default_factory=lambda: {"passive": 0, "damping": 0, "active": 0})
    kp_nonzero: int = 0
    tau_nonzero: int = 0
    last: collections.deque = field(default_factory=lambda: collections.deque(maxlen=FRAME_HISTORY))
    last_error: str = ""

    def count(self, motors: list[dict]) -> str:
        """Count one valid frame; returns its kind."""
        kind = frame_kind(motors)
        self.received += 1
        self.kinds[kind] += 1
        self.kp_nonzero += any(m["Kp"] != 0.0 for m in motors[:NUM_JOINTS])
        self.tau_nonzero += any(m["tau"] != 0.0 for m in motors[:NUM_JOINTS])
        self.last.append(kind)
        return kind

    def as_dict(self) -> dict:
        """The ``stats`` reply."""
        return {
            "received": self.received,
            "bad": self.bad,
            **self.kinds,
            "kp_nonzero": self.kp_nonzero,
            "tau_nonzero": self.tau_nonzero,
            "last_frames": list(self.last),
            "last_error": self.last_error,
        }


class FakeA1:
    """The fake robot: one thread, two sockets (robot protocol, control), one MuJoCo A1."""

    def __init__(self, config: FakeA1Config):
        config.validate()
        self.config = config
        self.robot = MujocoRobot(config.sim)
        self.dt_s = self.robot.dt_s
        self.stats = FrameStats()
        self.remote = RemoteState()
        self.temperature_c = np.full(NUM_JOINTS, MOTOR_TEMPERATURE_C)
        self.ticks = 0
        self.held = True
        self.hang: tuple[np.ndarray, np.ndarray] | None = None  # (trunk position [m], quaternion wxyz)
        self._modes = [wire.MODE_STOP] * NUM_JOINTS
        self.robot.command = JointCommand()
        self._state_bytes()  # compiles (or loads) the numba kernels before the robot answers
        self.sock = self._bind(config.listen, "--listen")
        self.control = self._bind(config.control, "--control")

    @staticmethod
    def _bind(address: tuple[str, int], flag: str) -> socket.socket:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind(address)
        except OSError as err:
            sock.close()
            raise ValueError(f"{flag} {address[0]}:{address[1]}: {err.strerror or err}") from None
        sock.setblocking(False)
        return sock

    @property
    def control_address(self) -> tuple[str, int]:
        """The bound (host, port) of the control socket (a port 0 request gets a free one)."""
        return self.control.getsockname()

    # -- the robot protocol ---------------------------------------------------------------
    def _receive_commands(self) -> int:
        """Apply up to BATCH waiting commands (the latest valid one wins); returns how many applied."""
        applied = 0
        for _ in range(BATCH):
            try:
                data = self.sock.recv(2048)
            except (BlockingIOError, ConnectionRefusedError):
                return applied
            try:
                motors = wire.decode_cmd(data)["motorCmd"]
            except wire.WireError as err:
                self.stats.bad += 1
                self.stats.last_error = str(err)
                continue
            kind = self.stats.count(motors)
            self.robot.command = motor_command(motors)
            self._modes = [m["mode"] for m in motors[:NUM_JOINTS]]
            if kind == "active":
                self.held = False
            applied += 1
            if self.config.pace == "lockstep":
                self._tick()
        return applied

    def _tick(self) -> None:
        """One millisecond of the robot: physics (unless held), then one state to the PC."""
        if not self.held:
            self.robot.step_physics()
            if self.hang is not None:
                self._hold_trunk()
        self.ticks += 1
        try:
            self.sock.sendto(self._state_bytes(), self.config.pc)
        except OSError:
            pass  # nobody listens on the PC side yet

    def _state_bytes(self) -> bytes:
        s = self.robot.read_state()
        raw = np.round(FOOT_OFFSET_COUNTS + FOOT_COUNTS_PER_N * s.foot_force_n)
        rpy = rpy_from_rot(quat_to_rot(s.quat_wxyz))
        motors = [
            {
                "mode": self._modes[i],
                "q": float(s.q_rad[i]),
                "dq": float(s.dq_radps[i]),
                "tauEst": float(s.tau_est_nm[i]),
                "q_raw": float(s.q_rad[i]),
                "dq_raw": float(s.dq_radps[i]),
                "temperature": int(self.temperature_c[i]),
            }
            for i in range(NUM_JOINTS)
        ]
        return wire.encode_state(
            {
                "levelFlag": wire.LOWLEVEL,
                "imu": {
                    "quaternion": s.quat_wxyz.tolist(),
                    "gyroscope": s.gyro_radps.tolist(),
                    "accelerometer": s.acc_mps2.tolist(),
                    "rpy": rpy.tolist(),
                    "temperature": IMU_TEMPERATURE_C,
                },
                "motorState": motors,
                "footForce": raw.tolist(),
                "tick": (self.ticks * 1000) % 2**32,
                "wirelessRemote": list(encode_remote(self.remote)),
            }
        )

    def _hold_trunk(self) -> None:
        if self.hang is None:
            return
        d = self.robot.data
        d.qpos[0:3], d.qpos[3:7] = self.hang
        d.qvel[0:6] = 0.0
        mujoco.mj_forward(self.robot.model, d)

    # -- the control socket -------------------------------------------------------------------
    def _serve_control(self) -> None:
        for _ in range(BATCH):
            try:
                data, sender = self.control.recvfrom(65536)
            except (BlockingIOError, ConnectionRefusedError):
                return
            request: dict = {}
            try:
                request = json.loads(data)
                reply = self._control({k: v for k, v in request.items() if k != "id"})
            except (ValueError, TypeError, KeyError, AttributeError) as err:
                reply = {"error": f"{type(err).__name__}: {err}"}
            if isinstance(request, dict) and "id" in request:
                reply["id"] = request["id"]
            self.control.sendto(json.dumps(reply).encode(), sender)

    def _control(self, r: dict) -> dict:
        op = r.get("op")
        if op == "stats":
            return self.stats.as_dict() | {"held": self.held, "tick": self.ticks, "sim_time_s": self.robot.data.time}
        if op == "truth":
            pose = self.robot.true_pose()
            return {
                "pos_m": pose.pos_m.tolist(),
                "quat_wxyz": pose.quat_wxyz.tolist(),
                "linvel_mps": pose.linvel_mps.tolist(),
                "angvel_radps": pose.angvel_radps.tolist(),
                "sim_time_s": self.robot.data.time,
                "tick": self.ticks,
                "held": self.held,
            }
        if op == "feet":
            force = self.robot.read_state().foot_force_n
            return {
                "foot_force_n": force.tolist(),
                "raw_counts": np.round(FOOT_OFFSET_COUNTS + FOOT_COUNTS_PER_N * force).tolist(),
            }
        if op == "info":
            return {
                "mass_kg": float(mujoco.mj_getTotalmass(self.robot.model)),
                "dt_s": self.dt_s,
                "pace": self.config.pace,
                "foot_offset_counts": FOOT_OFFSET_COUNTS.tolist(),
                "foot_counts_per_n": FOOT_COUNTS_PER_N.tolist(),
            }
        if op == "payload":
            ox, oy, oz = (float(x) for x in r.get("offset_m", (0.0, 0.0, 0.0)))
            payload = Payload(float(r["mass_kg"]), (ox, oy, oz))
            if not (0.0 <= payload.mass_kg <= 15.0 and np.all(np.isfinite(payload.offset_m))):
                raise ValueError(f"payload: expected 0 to 15 kg and a finite offset, got {r}")
            self.robot.set_payload(payload)
            return {"mass_kg": payload.mass_kg}
        if op == "remote":
            buttons = frozenset(r.get("buttons", ()))
            if not buttons <= set(BUTTONS):
                raise ValueError(f"remote: unknown buttons {sorted(buttons - set(BUTTONS))}")
            axes = {k: float(r.get(k, 0.0)) for k in ("lx", "ly", "rx", "ry", "l2")}
            self.remote = RemoteState(buttons, **axes)
            return {"buttons": sorted(buttons), **axes}
        if op == "temperature":
            celsius = int(r["celsius"])
            if not -128 <= celsius <= 127:
                raise ValueError(f"temperature: expected -128..127 degC (int8), got {celsius}")
            joints = [JOINT_NAMES.index(r["joint"])] if "joint" in r else list(range(NUM_JOINTS))
            self.temperature_c[joints] = celsius
            return {"temperature_c": self.temperature_c.tolist()}
        if op == "hang":
            roll, pitch = math.radians(float(r.get("roll_deg", 0.0))), math.radians(float(r.get("pitch_deg", 0.0)))
            quat = np.zeros(4)
            mujoco.mju_euler2Quat(quat, np.array([roll, pitch, 0.0]), "xyz")
            self.hang = (np.array([0.0, 0.0, float(r.get("height_m", 0.6))]), quat)
            self._hold_trunk()
            return {"hang": True}
        if op == "release":
            self.hang = None
            return {"hang": False}
        if op == "reset":
            self.robot.set_payload(Payload())
            self.robot.reset()
            self.robot.command = JointCommand()
            self.held, self.hang = True, None
            return {"held": True}
        raise ValueError(
            f"unknown op {op!r} (stats, truth, feet, info, payload, remote, temperature, hang, release, reset)"
        )

    # -- the loop --------------------------------------------------------------------------------
    def serve(self, stop: threading.Event) -> None:
        """Run the robot until `stop` is set (one thread: both sockets and the physics)."""
        lockstep = self.config.pace == "lockstep"
        next_s = time.monotonic()
        while not stop.is_set():
            wait_s = 0.1 if lockstep else max(next_s - time.monotonic(), 0.0)
            select.select([self.sock, self.control], [], [], wait_s)
            self._receive_commands()
            self._serve_control()
            if lockstep:
                continue
            now = time.monotonic()
            if now >= next_s:
                self._tick()
                next_s += self.dt_s
                if now - next_s > RESYNC_BEHIND_S:
                    next_s = now

    def close(self) -> None:
        """Close both sockets and the simulation."""
        self.sock.close()
        self.control.close()
        self.robot.close()


class FakeA1Control:
    """A client of fake-a1's control socket: `query("stats")` -> dict (raises RuntimeError).

    Thread-safe; each request carries an ``id`` that the reply echoes, so a late
    reply to an earlier, timed-out request is never taken for the current one.
    """

    def __init__(self, address: tuple[str, int], timeout_s: float = 5.0):
        self.address, self.timeout_s = address, timeout_s
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._lock = threading.Lock()
        self._id = 0

    def query(self, op: str, **fields) -> dict:
        """Send one request (``{"op": op, **fields}``) and return its reply."""
        with self._lock:
            self._id += 1
            self.sock.sendto(json.dumps({"op": op, "id": self._id, **fields}).encode(), self.address)
            deadline = time.monotonic() + self.timeout_s
            while True:
                self.sock.settimeout(max(deadline - time.monotonic(), 1e-3))
                try:
                    reply = json.loads(self.sock.recv(65536))
                except TimeoutError:
                    raise RuntimeError(
                        f"fake-a1 at {self.address[0]}:{self.address[1]} did not answer {op!r} "
                        f"within {self.timeout_s:g} s"
                    ) from None
                if reply.pop("id", None) == self._id:
                    break
        if "error" in reply:
            raise RuntimeError(f"fake-a1 {op}: {reply['error']}")
        return reply

    def close(self) -> None:
        """Close the client's socket."""
        self.sock.close()


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `fake-a1` to the command line."""
    f = subparsers.add_parser("fake-a1", help="a MuJoCo A1 behind the A1's low-level UDP protocol (for tests)")
    f.add_argument("--listen", default="127.0.0.1:8007", help="HOST:PORT of the robot's low-level controller")
    f.add_argument("--pc", default="127.0.0.1:8080", help="HOST:PORT the states go to (the bridge's --local-port)")
    f.add_argument("--control", default="127.0.0.1:0", help="HOST:PORT of the JSON control socket (0: any port)")
    f.add_argument(
        "--pace",
        choices=PACES,
        default="realtime",
        help="realtime (1 kHz, like the robot) or lockstep (one tick per command, answered at once)",
    )
    f.add_argument("--terrain", default="flat", help="the simulated scene (flat, slope)")
    f.add_argument("--seed", type=int, default=0, help="sensor noise seed")
    add_sim_flags(f)
    f.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """`a1studio fake-a1`: serve the fake robot until SIGINT / SIGTERM."""
    try:
        config = FakeA1Config(
            parse_address(args.listen, "--listen"),
            parse_address(args.pc, "--pc"),
            parse_address(args.control, "--control"),
            args.pace,
            sim_config(args.terrain, args.seed, load_world(chosen_world(args)), args.model),
        )
        fake = FakeA1(config)
    except ValueError as err:
        sys.stderr.write(f"a1studio fake-a1: {err}\n")
        return 2
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        host, port = fake.control_address
        print(
            f"fake-a1 ready robot {':'.join(map(str, config.listen))} pc {':'.join(map(str, config.pc))} "
            f"control {host}:{port}",
            flush=True,
        )
        fake.serve(stop)
    finally:
        fake.close()
    return 0
