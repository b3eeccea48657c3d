"""`a1studio bridge`, `status`, `estop` and `arm`: the zenoh link from the command line.

    a1studio bridge --sim [--listen tcp/127.0.0.1:7447] [--robot-id a1] [--terrain flat|slope] [--model PATH]
                    [--world ideal|realistic|PATH]
    a1studio bridge --hardware [--live] ...
    a1studio status --connect tcp/127.0.0.1:7447 [--robot-id a1] [--json]
    a1studio estop  --connect tcp/127.0.0.1:7447 [--robot-id a1]
    a1studio arm    --connect tcp/127.0.0.1:7447 [--robot-id a1] [--disarm]
    a1studio router --listen tcp/127.0.0.1:7447   (for three or more processes: all connect as clients)

The bridge prints one line ``bridge ready <robot_id> <kind>`` on stdout once it
serves, the router ``router ready <endpoints>``; both stop cleanly on SIGINT / SIGTERM.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time

import zenoh

from a1studio.link import protocol as p
from a1studio.link.config import LinkConfig, open_session
from a1studio.link.safety import SafetyConfig
from a1studio.sim.model_loader import TERRAINS
from a1studio.sim.options import add_sim_flags, chosen_world, sim_config

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
BRIDGE_TERRAINS = tuple(t for t in TERRAINS if t != "rough")  # a studio draws them from the scene file alone


def _link_flags(parser: argparse.ArgumentParser, listen_default: list[str] | None = None) -> None:
    parser.add_argument("--connect", action="append", default=[], metavar="ENDPOINT",
                        help="zenoh endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable)")
    parser.add_argument("--listen", action="append", default=None, metavar="ENDPOINT",
                        help=f"zenoh endpoint to listen on (repeatable; default {listen_default or 'none'})")
    parser.add_argument("--robot-id", default="a1", help="robot id in the key expressions a1studio/<id>/...")
    parser.add_argument("--zenoh-mode", choices=("peer", "client"), default="peer",
                        help="peer to peer (two processes) or client of a zenohd router (more)")
    parser.set_defaults(listen_default=listen_default or [])


def _link_config(args: argparse.Namespace) -> LinkConfig:
    listen = args.listen if args.listen is not None else args.listen_default
    return LinkConfig(connect=list(args.connect), listen=list(listen), mode=args.zenoh_mode)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `bridge`, `status`, `estop`, `arm` and `router` to the command line."""
    b = subparsers.add_parser("bridge", help="serve a simulated or real A1 over zenoh, with the safety gate")
    target = b.add_mutually_exclusive_group(required=True)
    target.add_argument("--sim", action="store_true", help="a MuJoCo A1 at 1 kHz, paced to real time")
    target.add_argument("--hardware", action="store_true", help="the real A1 over unitree_legged_sdk")
    b.add_argument("--live", action="store_true", help="with --hardware: really send torques (default: dry run)")
    b.add_argument("--terrain", choices=BRIDGE_TERRAINS, default="flat",
                   help="with --sim (a studio over zenoh draws the terrain from its scene file, so not `rough`)")
    add_sim_flags(b, "; with --sim")
    b.add_argument("--seed", type=int, default=0, help="with --sim: sensor noise seed")
    b.add_argument("--state-hz", type=float, default=500.0,
                   help="state publish (= control) rate [Hz]: 500 (default) or 1000; physics runs at 1 kHz")
    b.add_argument("--pace", choices=("realtime", "lockstep"), default="realtime",
                   help="with --sim: realtime (as the robot), or lockstep (the sim waits for each command "
                        "while active; for loaded machines and reproducible runs)")
    b.add_argument("--stale-ms", type=float, default=SafetyConfig.stale_ms,
                   help="no valid command for this long -> damping [ms]")
    b.add_argument("--passive-after-ms", type=float, default=SafetyConfig.passive_after_ms,
                   help="damping this long without a command -> passive [ms]")
    _link_flags(b, [DEFAULT_ENDPOINT])
    b.set_defaults(func=run_bridge)

    s = subparsers.add_parser("status", help="print a bridge's status (mode, command age, trips, rejections)")
    _link_flags(s)
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--timeout", type=float, default=3.0, help="wait this long for a status [s]")
    s.set_defaults(func=run_status)

    e = subparsers.add_parser("estop", help="latch a bridge's e-stop (damping until re-armed)")
    _link_flags(e)
    e.add_argument("--timeout", type=float, default=3.0, help="wait this long for the bridge to confirm [s]")
    e.set_defaults(func=run_estop)

    a = subparsers.add_parser("arm", help="arm a bridge (clears a latched e-stop), or --disarm it")
    _link_flags(a)
    a.add_argument("--disarm", action="store_true", help="disarm instead: the bridge holds damping")
    a.add_argument("--timeout", type=float, default=3.0, help="wait this long for the bridge to answer [s]")
    a.set_defaults(func=run_arm)

    r = subparsers.add_parser("router", help="a zenoh router for three or more processes (they connect as clients)")
    r.add_argument("--listen", action="append", default=[], metavar="ENDPOINT",
                   help="endpoint to serve, e.g. tcp/127.0.0.1:7447 (repeatable)")
    r.set_defaults(func=run_router)


def run_router(args: argparse.Namespace) -> int:
    """A zenoh router on `--listen`: peers do not relay for each other, so with three or more
    processes (bridge, controller, status, ...) each connects to this router as a client."""
    if not args.listen:
        return _fail("router", "--listen: give the endpoint to serve, e.g. --listen tcp/127.0.0.1:7447")
    try:
        session = open_session(LinkConfig(listen=list(args.listen), mode="router"))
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


def run_bridge(args: argparse.Namespace) -> int:
    """`a1studio bridge`: serve a simulated or real A1 until SIGINT / SIGTERM."""
    from a1studio.link.bridge import Bridge, BridgeConfig, Plant, SimPlant
    from a1studio.sim.world import load_world

    try:
        config = BridgeConfig(robot_id=args.robot_id, link=_link_config(args), state_hz=args.state_hz, pace=args.pace,
                              safety=SafetyConfig(stale_ms=args.stale_ms, passive_after_ms=args.passive_after_ms))
        plant: Plant
        if args.sim:
            if args.live:
                raise ValueError("--live: only with --hardware")
            plant = SimPlant(sim_config(args.terrain, args.seed, load_world(chosen_world(args)), args.model))
        else:
            if args.model:
                raise ValueError("--model: only with --sim (the real A1 is what it is)")
            if args.world is not None:
                raise ValueError("--world: only with --sim")
            from a1studio.link.hardware import HardwarePlant

            plant = HardwarePlant.open(live=args.live)
        bridge = Bridge(plant, config)
    except (ValueError, ImportError) as err:
        return _fail("bridge", str(err))
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    mode = plant.kind + ("" if plant.kind == "sim" else " live" if args.live else " dry-run")

    def ready() -> None:
        print(f"bridge ready {args.robot_id} {mode}", flush=True)

    try:
        bridge.run(stop, on_ready=ready)
    except ValueError as err:
        return _fail("bridge", str(err), 1)
    finally:
        plant.close()
    return 0


def _session(args: argparse.Namespace) -> zenoh.Session:
    if not args.connect and not args.listen:
        raise ValueError("--connect: give the bridge's endpoint, e.g. --connect tcp/127.0.0.1:7447")
    p.keys(args.robot_id)
    return open_session(_link_config(args))


def _wait_status(session: zenoh.Session, robot_id: str, timeout_s: float, want=lambda s: True) -> p.StatusMsg | None:
    """The first status from the bridge that satisfies `want`, or None after `timeout_s`."""
    found: list[p.StatusMsg] = []
    cond = threading.Condition()

    def on_status(sample: zenoh.Sample) -> None:
        try:
            msg = p.unpack_status(sample.payload.to_bytes())
        except p.ProtocolError:
            return
        with cond:
            if want(msg):
                found.append(msg)
                cond.notify_all()

    subscriber = session.declare_subscriber(p.keys(robot_id)["status"], on_status)
    try:
        with cond:
            cond.wait_for(lambda: bool(found), timeout_s)
        return found[0] if found else None
    finally:
        subscriber.undeclare()


def run_status(args: argparse.Namespace) -> int:
    """`a1studio status`: print one status of a bridge."""
    try:
        session = _session(args)
    except ValueError as err:
        return _fail("status", str(err))
    try:
        status = _wait_status(session, args.robot_id, args.timeout)
    finally:
        session.close()
    if status is None:
        return _fail("status", f"no status on {p.keys(args.robot_id)['status']} within {args.timeout:g} s", 1)
    view = status.as_dict()
    if args.json:
        print(json.dumps(view))
    else:
        rejected = ", ".join(f"{k} {v}" for k, v in view["rejected"].items() if v) or "none"
        print(f"mode {view['mode']}  armed {view['armed']}  e-stopped {view['estopped']}  "
              f"cmd_age_ms {view['cmd_age_ms']}  watchdog_trips {view['watchdog_trips']}  rejected: {rejected}")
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
            session.put(key, p.pack_estop(1, "cli"), congestion_control=zenoh.CongestionControl.BLOCK,
                        priority=zenoh.Priority.REAL_TIME)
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
    try:
        deadline = time.monotonic() + args.timeout
        while not ok and time.monotonic() < deadline:  # the link may still be coming up
            replies = session.get(key, payload=p.pack_arm(1, not args.disarm), timeout=0.5)
            ok = [r.ok for r in replies if r.ok is not None]
    finally:
        session.close()
    if not ok:
        return _fail("arm", f"no reply from {key} (is the bridge running?)", 1)
    status = p.unpack_status(ok[0].payload.to_bytes())
    print(f"{args.robot_id}: armed {status.armed}, mode {p.MODES[status.mode]}")
    return 0
