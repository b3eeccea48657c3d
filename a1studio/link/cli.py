"""`a1studio bridge`, `status`, `estop` and `arm`: the zenoh link from the command line.

    a1studio bridge --sim [--listen tcp/127.0.0.1:7447] [--robot-id a1] [--terrain flat|slope] [--model PATH]
                    [--world ideal|realistic|PATH]
    a1studio bridge --hardware [--robot-ip 192.168.123.10] [--robot-port 8007] [--local-port 8080]
                    [--live] [--feet FILE] [--remote-estop L2+B] [limits ...]
    a1studio status --connect tcp/127.0.0.1:7447 [--robot-id a1] [--json]
    a1studio estop  --connect tcp/127.0.0.1:7447 [--robot-id a1]
    a1studio arm    --connect tcp/127.0.0.1:7447 [--robot-id a1] [--disarm]
    a1studio router --listen tcp/127.0.0.1:7447   (for three or more processes: all connect as clients)

Every one of them takes `--secure DIR --as NAME` (mutual TLS, tls/ endpoints
only; see `certs_cli`); the bridge and the router then enforce the access
control of `acl` on whoever connects to them. `bridge --hardware` refuses
plain endpoints beyond loopback unless `--insecure` is given.

The bridge prints one line ``bridge ready <robot_id> <kind> link <security>``
(kind: ``sim``, ``real dry-run`` or ``real live``; security: ``plain``,
``mtls`` or ``insecure``) on stdout once it serves, the router ``router
ready <endpoints>``; both stop cleanly on SIGINT / SIGTERM. `fake-a1` and
`calibrate-feet` have their own modules (`fake_a1`, `calibrate`). Importing this
module imports no simulator; the parser's `--model` / `--world` flags and `--sim`
do (a1studio.sim.options).
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
import threading
import time
from pathlib import Path

import zenoh

from a1studio.heap import limit_arenas
from a1studio.link import protocol as p
from a1studio.link.acl import AccessControl
from a1studio.link.bridge import LOCKSTEP_WAIT_S, PACES, Bridge, BridgeConfig
from a1studio.link.certs_cli import add_secure_flags, secure_tls
from a1studio.link.config import LinkConfig, open_session
from a1studio.link.flags import add_link_flags, listen_endpoints
from a1studio.link.hardware import HardwarePlant, UdpConfig
from a1studio.link.limits import LimitConfig, roll_pitch_yaw_rad
from a1studio.link.plant import Plant
from a1studio.link.remote import DEFAULT_ESTOP_COMBO, parse_combo
from a1studio.link.safety import SafetyConfig
from a1studio.record.cli import add_record_flags
from a1studio.record.recorder import Recorder, RecordError
from a1studio.robot import JOINT_NAMES

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
DEFAULT_TLS_ENDPOINT = "tls/127.0.0.1:7447"


def _link_config(args: argparse.Namespace, accepting: bool = False) -> LinkConfig:
    """The session of the command line's flags; `accepting` (bridge, router): with --secure, enforce the ACL."""
    tls = secure_tls(args)
    listen = listen_endpoints(args)
    if tls is not None and args.listen is None:
        listen = [e.replace("tcp/", "tls/", 1) for e in listen]  # the default endpoint, over TLS
    return LinkConfig(
        connect=list(args.connect),
        listen=list(listen),
        mode=args.zenoh_mode,
        tls=tls,
        access_control=AccessControl() if tls is not None and accepting else None,
    )


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `bridge`, `status`, `estop`, `arm` and `router` to the command line."""
    from a1studio.sim.options import add_sim_flags  # the simulated robot's flags (imports MuJoCo)

    b = subparsers.add_parser("bridge", help="serve a simulated or real A1 over zenoh, with the safety gate")
    target = b.add_mutually_exclusive_group(required=True)
    target.add_argument("--sim", action="store_true", help="a MuJoCo A1 at 1 kHz, paced to real time")
    target.add_argument(
        "--hardware", action="store_true", help="the real A1 (or fake-a1) over its low-level UDP protocol"
    )
    b.add_argument(
        "--live",
        action="store_true",
        help="with --hardware: send a frame every tick (passive/damping until armed); default: dry run",
    )
    b.add_argument("--robot-ip", default=UdpConfig.robot_ip, help="with --hardware: the robot's low-level controller")
    b.add_argument("--robot-port", type=int, default=UdpConfig.robot_port, help="with --hardware")
    b.add_argument(
        "--local-port",
        type=int,
        default=UdpConfig.local_port,
        help="with --hardware: the UDP port the robot answers to",
    )
    b.add_argument(
        "--feet",
        type=Path,
        help="with --hardware: foot calibration TOML (a1studio calibrate-feet); "
        "without it foot force is published as NaN (uncalibrated)",
    )
    b.add_argument(
        "--remote-estop",
        default="+".join(DEFAULT_ESTOP_COMBO),
        help="buttons of the robot's remote held together that latch the e-stop (or none)",
    )
    b.add_argument(
        "--terrain",
        default="flat",
        help="with --sim: the scene, flat or slope (a studio over zenoh draws the terrain from its "
        "scene file alone, so not `rough`)",
    )
    add_sim_flags(b, "; with --sim")
    b.add_argument("--seed", type=int, default=0, help="with --sim: sensor noise seed")
    b.add_argument(
        "--state-hz",
        type=float,
        default=500.0,
        help="state publish (= control) rate [Hz]: 500 (default) or 1000; physics runs at 1 kHz",
    )
    b.add_argument(
        "--pace",
        choices=PACES,
        default="realtime",
        help="realtime (as the robot), or lockstep (the plant waits for each command while active; "
        "--sim, or --hardware --live against fake-a1 --pace lockstep)",
    )
    b.add_argument(
        "--stale-ms", type=float, default=SafetyConfig.stale_ms, help="no valid command for this long -> damping [ms]"
    )
    b.add_argument(
        "--passive-after-ms",
        type=float,
        default=SafetyConfig.passive_after_ms,
        help="damping this long without a command -> passive [ms]",
    )
    b.add_argument(
        "--ramp-s",
        type=float,
        default=SafetyConfig.ramp_s,
        help="after arming, kp and q_des are blended in over this long [s]",
    )
    lim = LimitConfig()
    b.add_argument(
        "--robot-lost-ms",
        type=float,
        default=lim.robot_lost_ms,
        help="no fresh robot datagram for this long -> damping, robot_lost [ms]",
    )
    b.add_argument(
        "--power-limit-w",
        type=float,
        default=lim.power_limit_w,
        help="sum of |tau dq| over the joints above this [W] ...",
    )
    b.add_argument("--power-hold-ms", type=float, default=lim.power_hold_ms, help="... for this long -> damping [ms]")
    b.add_argument("--dq-limit", type=float, default=lim.dq_limit_radps, help="any joint faster -> damping [rad/s]")
    b.add_argument(
        "--torque-limit",
        type=float,
        default=lim.torque_limit_nm,
        help="any measured joint torque above -> damping [N m]",
    )
    b.add_argument("--tilt-limit", type=float, default=lim.tilt_limit_deg, help="roll or pitch beyond -> damping [deg]")
    b.add_argument(
        "--temperature-limit", type=float, default=lim.temperature_limit_c, help="any motor hotter -> damping [degC]"
    )
    b.add_argument(
        "--insecure",
        action="store_true",
        help="with --hardware: allow plain (unauthenticated, unencrypted) endpoints beyond loopback",
    )
    add_link_flags(b, [DEFAULT_ENDPOINT], default_as="bridge")
    add_record_flags(b)
    b.set_defaults(func=run_bridge)

    s = subparsers.add_parser("status", help="print a bridge's status (mode, command age, trips, rejections)")
    add_link_flags(s)
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--timeout", type=float, default=3.0, help="wait this long for a status [s]")
    s.add_argument(
        "--state",
        action="store_true",
        help="also the robot's latest state (joints, roll/pitch/yaw, feet); none while it is lost",
    )
    s.set_defaults(func=run_status)

    e = subparsers.add_parser("estop", help="latch a bridge's e-stop (damping until re-armed)")
    add_link_flags(e)
    e.add_argument("--timeout", type=float, default=3.0, help="wait this long for the bridge to confirm [s]")
    e.set_defaults(func=run_estop)

    a = subparsers.add_parser("arm", help="arm a bridge (clears a latched e-stop), or --disarm it")
    add_link_flags(a)
    a.add_argument("--disarm", action="store_true", help="disarm instead: the bridge holds damping")
    a.add_argument("--timeout", type=float, default=3.0, help="wait this long for the bridge to answer [s]")
    a.set_defaults(func=run_arm)

    r = subparsers.add_parser("router", help="a zenoh router for three or more processes (they connect as clients)")
    r.add_argument(
        "--listen",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="endpoint to serve, e.g. tcp/127.0.0.1:7447 (repeatable)",
    )
    add_secure_flags(r, "router")
    r.set_defaults(func=run_router)


def run_router(args: argparse.Namespace) -> int:
    """A zenoh router on `--listen`: peers do not relay for each other, so with three or more
    processes (bridge, controller, status, ...) each connects to this router as a client."""
    if not args.listen:
        return _fail("router", "--listen: give the endpoint to serve, e.g. --listen tcp/127.0.0.1:7447")
    try:
        tls = secure_tls(args)
        session = open_session(
            LinkConfig(
                listen=list(args.listen),
                mode="router",
                tls=tls,
                access_control=AccessControl() if tls is not None else None,
            )
        )
    except ValueError as err:
        return _fail("router", str(err))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        print(f"router ready {' '.join(args.listen)}", flush=True)
        stop.wait()
    finally:
        session.close()
    return 0


def _fail(command: str, message: str, code: int = 2) -> int:
    sys.stderr.write(f"a1studio {command}: {message}\n")
    return code


def _safety_config(args: argparse.Namespace) -> SafetyConfig:
    limits = LimitConfig(
        robot_lost_ms=args.robot_lost_ms,
        power_limit_w=args.power_limit_w,
        power_hold_ms=args.power_hold_ms,
        dq_limit_radps=args.dq_limit,
        torque_limit_nm=args.torque_limit,
        tilt_limit_deg=args.tilt_limit,
        temperature_limit_c=args.temperature_limit,
    )
    return SafetyConfig(
        stale_ms=args.stale_ms, passive_after_ms=args.passive_after_ms, ramp_s=args.ramp_s, limits=limits
    )


def _plant(args: argparse.Namespace, safety: SafetyConfig) -> Plant:
    if args.sim:
        from a1studio.link.sim_plant import SimPlant
        from a1studio.sim.model_loader import TERRAINS
        from a1studio.sim.options import chosen_world, sim_config
        from a1studio.sim.world import load_world

        if args.live or args.feet is not None:
            raise ValueError("--live / --feet: only with --hardware")
        bridge_terrains = [t for t in TERRAINS if t != "rough"]  # a studio draws them from the scene file alone
        if args.terrain not in bridge_terrains:
            raise ValueError(
                f"--terrain: expected {' or '.join(bridge_terrains)} (a studio over zenoh draws the "
                f"terrain from its scene file alone), got {args.terrain!r}"
            )
        return SimPlant(sim_config(args.terrain, args.seed, load_world(chosen_world(args)), args.model))
    if args.model is not None:
        raise ValueError("--model: only with --sim (the real A1 is what it is)")
    if args.world is not None:
        raise ValueError("--world: only with --sim")
    from a1studio.link.feet import load_calibration

    feet = load_calibration(args.feet) if args.feet is not None else None
    udp = UdpConfig(
        robot_ip=args.robot_ip,
        robot_port=args.robot_port,
        local_port=args.local_port,
        live=args.live,
        reply_wait_s=LOCKSTEP_WAIT_S if args.pace == "lockstep" else 0.0,
        reply_retries=math.ceil(safety.limits.robot_lost_ms / 1000.0 / HardwarePlant.dt_s),
        damping_kd=safety.damping_kd,
    )
    return HardwarePlant(udp, feet)


def run_bridge(args: argparse.Namespace) -> int:
    """`a1studio bridge`: serve a simulated or real A1 until SIGINT / SIGTERM."""
    limit_arenas()  # it runs for hours beside a robot
    try:
        safety = _safety_config(args)
        link = _link_config(args, accepting=True)
        exposed(args, link)
        config = BridgeConfig(
            robot_id=args.robot_id,
            link=link,
            state_hz=args.state_hz,
            pace=args.pace,
            safety=safety,
            remote_estop=parse_combo(args.remote_estop),
        )
        safety.validate()
        plant = _plant(args, safety)
    except ValueError as err:
        return _fail("bridge", str(err))
    recorder: Recorder | None = None
    try:
        recorder = bridge_recorder(args, plant, config)
        if recorder is None:
            bridge = Bridge(plant, config)
        else:
            from a1studio.link.bridge_record import RecordingBridge

            bridge = RecordingBridge(plant, config, recorder)
    except (ValueError, RecordError) as err:
        if recorder is not None:
            recorder.close()
        plant.close()
        return _fail("bridge", str(err))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    mode = plant.kind + ("" if plant.kind == "sim" else " live" if args.live else " dry-run")

    def ready() -> None:
        if link.security == "insecure":
            sys.stderr.write(
                "a1studio bridge: WARNING: plain zenoh beyond loopback: anyone on the network can "
                "arm and drive this robot (--secure DIR to authenticate)\n"
            )
        print(f"bridge ready {args.robot_id} {mode} link {link.security}", flush=True)

    try:
        bridge.run(stop, on_ready=ready)
    except ValueError as err:
        return _fail("bridge", str(err), 1)
    finally:
        plant.close()
        if recorder is not None:
            recorder.close()
    return 0


def exposed(args: argparse.Namespace, link: LinkConfig) -> None:
    """A real robot on plain endpoints beyond loopback needs --insecure (ValueError otherwise)."""
    if args.insecure and not args.hardware:
        raise ValueError("--insecure: only with --hardware (a sim bridge may listen anywhere)")
    if args.insecure and link.tls is not None:
        raise ValueError("--insecure: not with --secure")
    if args.hardware and link.security == "insecure" and not args.insecure:
        raise ValueError(
            "--hardware: plain endpoints beyond loopback let anyone on the network drive the robot; "
            "use --secure DIR (a1studio certs init), or --insecure to accept that"
        )


def bridge_recorder(args: argparse.Namespace, plant: Plant, config: BridgeConfig) -> Recorder | None:
    """The recorder of `bridge --record FILE` (None without it)."""
    if args.record is None:
        return None
    from a1studio.record.header import model_attachments, run_header
    from a1studio.record.recorder import RecordConfig

    sim = None
    if plant.kind == "sim":  # the simulator is loaded already: a real robot's bridge never imports it
        from a1studio.link.sim_plant import SimPlant

        sim = plant.robot.config if isinstance(plant, SimPlant) else None
    header = run_header(
        "bridge",
        plant.dt_s,
        plant.kind,
        {},
        sim=sim,
        embedded=False,
        record_every=args.record_every,
        robot_id=config.robot_id,
        state_hz=config.state_hz,
        pace=config.pace,
    )
    # the bridge's loop is real time: its writer yields the CPU, a full ring drops rows
    return Recorder(
        RecordConfig(args.record, every_ticks=args.record_every, real_time=True),
        header,
        plant.dt_s,
        model_attachments(sim),
    )


def _session(args: argparse.Namespace) -> zenoh.Session:
    if not args.connect and not args.listen:
        raise ValueError("--connect: give the bridge's endpoint, e.g. --connect tcp/127.0.0.1:7447")
    p.keys(args.robot_id)
    return open_session(_link_config(args))


def _wait_message(session: zenoh.Session, key: str, unpack, timeout_s: float, want=lambda m: True):
    """The first message on `key` that unpacks and satisfies `want`, or None after `timeout_s`."""
    found: list = []
    cond = threading.Condition()

    def on_sample(sample: zenoh.Sample) -> None:
        try:
            msg = unpack(sample.payload.to_bytes())
        except p.ProtocolError:
            return
        with cond:
            if want(msg):
                found.append(msg)
                cond.notify_all()

    subscriber = session.declare_subscriber(key, on_sample)
    try:
        with cond:
            cond.wait_for(lambda: bool(found), timeout_s)
        return found[0] if found else None
    finally:
        subscriber.undeclare()


def _wait_status(session: zenoh.Session, robot_id: str, timeout_s: float, want=lambda s: True) -> p.StatusMsg | None:
    """The first status from the bridge that satisfies `want`, or None after `timeout_s`."""
    return _wait_message(session, p.keys(robot_id)["status"], p.unpack_status, timeout_s, want)


def state_view(msg: p.StateMsg) -> dict:
    """JSON-ready view of one state message: joints by name, roll/pitch/yaw, feet (None while uncalibrated)."""
    s = msg.state
    rpy = roll_pitch_yaw_rad(s.quat_wxyz)
    return {
        "tick": s.tick,
        "robot_tick": msg.robot_tick,
        "q_rad": dict(zip(JOINT_NAMES, s.q_rad.round(4).tolist(), strict=True)),
        "dq_radps": dict(zip(JOINT_NAMES, s.dq_radps.round(3).tolist(), strict=True)),
        "tau_est_nm": dict(zip(JOINT_NAMES, s.tau_est_nm.round(3).tolist(), strict=True)),
        "rpy_deg": [round(math.degrees(a), 2) for a in rpy],
        "foot_force_n": s.foot_force_n.round(1).tolist() if msg.feet_calibrated else None,
        "foot_raw": list(msg.foot_raw),
        "feet_calibrated": msg.feet_calibrated,
    }


def run_status(args: argparse.Namespace) -> int:
    """`a1studio status`: print one status of a bridge (and with `--state` its latest state)."""
    try:
        session = _session(args)
    except ValueError as err:
        return _fail("status", str(err))
    try:
        status = _wait_status(session, args.robot_id, args.timeout)
        state = (
            _wait_message(session, p.keys(args.robot_id)["state"], p.unpack_state, args.timeout)
            if args.state and status is not None
            else None
        )
    finally:
        session.close()
    if status is None:
        return _fail("status", f"no status on {p.keys(args.robot_id)['status']} within {args.timeout:g} s", 1)
    view = status.as_dict()
    if args.state:
        view["state"] = state_view(state) if state is not None else None
    if args.json:
        print(json.dumps(view))
    else:
        rejected = ", ".join(f"{k} {v}" for k, v in view["rejected"].items() if v) or "none"
        trip = view["last_trip"]
        if view["last_trip_value"] is not None:
            trip += f" ({view['last_trip_value']:.1f} {view['last_trip_unit']}" + (
                f" on {view['last_trip_joint']})" if view["last_trip_joint"] else ")"
            )
        print(
            f"mode {view['mode']}  armed {view['armed']}  e-stopped {view['estopped']}  "
            f"robot_lost {view['robot_lost']}  cmd_age_ms {view['cmd_age_ms']}  last trip {trip}  "
            f"rejected: {rejected}  link {view['link_security']}"
        )
        if args.state:
            print(f"state: {json.dumps(view['state'])}")
    return 0


def run_estop(args: argparse.Namespace) -> int:
    """`a1studio estop`: latch a bridge's e-stop, re-sent until the bridge confirms it."""
    try:
        session = _session(args)
    except ValueError as err:
        return _fail("estop", str(err))
    try:
        key = p.keys(args.robot_id)["estop"]
        deadline = time.monotonic() + args.timeout
        status = None
        while status is None and time.monotonic() < deadline:  # re-send until the bridge confirms
            session.put(
                key,
                p.pack_estop(1, "cli"),
                congestion_control=zenoh.CongestionControl.BLOCK,
                priority=zenoh.Priority.REAL_TIME,
            )
            status = _wait_status(session, args.robot_id, 0.3, want=lambda s: s.estopped)
    finally:
        session.close()
    if status is None:
        return _fail("estop", f"the bridge did not confirm the e-stop within {args.timeout:g} s", 1)
    print(f"e-stop latched on {args.robot_id}: mode {p.MODES[status.mode]}")
    return 0


def run_arm(args: argparse.Namespace) -> int:
    """`a1studio arm`: arm (or `--disarm`) a bridge."""
    try:
        session = _session(args)
    except ValueError as err:
        return _fail("arm", str(err))
    key = p.keys(args.robot_id)["arm"]
    ok: list = []
    refused: list[str] = []
    try:
        tls = secure_tls(args)
        deadline = time.monotonic() + args.timeout
        while not ok and not refused and time.monotonic() < deadline:  # the link may still be coming up
            for reply in session.get(key, payload=p.pack_arm(1, not args.disarm), timeout=0.5):
                if reply.ok is not None:
                    ok.append(reply.ok)
                elif reply.err is not None:
                    refused.append(reply.err.payload.to_string())
            if not ok and not refused and tls is not None and _wait_status(session, args.robot_id, 0.3):
                # the bridge is up and talks to us, yet the query went unanswered: its access control dropped it
                refused.append(f"the link's access control (this certificate's role {tls.role!r} may not arm)")
    finally:
        session.close()
    if refused:
        return _fail("arm", f"the bridge refused: {refused[0]}", 1)
    if not ok:
        return _fail("arm", f"no reply from {key} (is the bridge running?)", 1)
    status = p.unpack_status(ok[0].payload.to_bytes())
    print(f"{args.robot_id}: armed {status.armed}, mode {p.MODES[status.mode]}")
    return 0
