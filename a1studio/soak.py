"""`a1studio soak`: the studio on the embedded simulation, driven by a fuzzer through the page's own paths.

One process runs a `Session` and its `Studio`; a fuzzer, speaking viser's
websocket protocol as a browser does (`ui.headless.HeadlessClient`), sends
random parameter values (a share far out of range), gait, drive, push,
payload and preset actions, presses E-STOP and re-arms, and lets browsers
connect and leave. A fall (the one fall rule, `fall_watch.is_fallen`, at its
default limits) is counted and followed by the operator's recovery through
the page: load the preset, Stop, Reset robot, Arm; a recovery counts once
the robot then stands upright for `UPRIGHT_S`.

Report (JSON with --json): minutes, ticks, overrun_frac (overrun events of
the pacer per control tick), rss_growth_mb (resident set size at the end
minus after the warm-up, MiB), exceptions (logged exceptions in the loop,
the streamer and callbacks, asyncio errors, uncaught thread exceptions),
loop_alive, fuzz_inputs, bad_inputs_rejected (out-of-range values sent that
the store clamped into range), link_flaps and link_recoveries, falls,
recoveries.

With `--zenoh` the robot is a simulated A1 behind `a1studio bridge --sim` in
another process (`soak_link.BridgeChild`), and the fuzzer also flaps the
link: in turn it kills the bridge and starts a new one on the same endpoint
(`link_kills`), or pauses it with SIGSTOP / SIGCONT (`link_pauses`). Each
flap is followed by the operator's recovery through the page: wait for the
link, put a fallen robot back up, arm; it counts in `link_recoveries` once
the bridge has taken commands for `UPRIGHT_S`. `bridge_exceptions` are the
tracebacks the bridges wrote, `link_failures` the failed exchanges the
session rode out. The studio starts disarmed over a link: the operator arms
it first. Without `--zenoh` there is no link and the link figures stay 0.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import json
import logging
import math
import random
import sys
import tempfile
import threading
import time
import tomllib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import mujoco

from a1studio.control.model_facts import RobotFacts
from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.fall_watch import is_fallen
from a1studio.heap import limit_arenas, rss_mb
from a1studio.params import DEFAULT_WORLD, ParamStore, load_preset, spec
from a1studio.processes import free_port
from a1studio.robot import RobotBackend
from a1studio.scenarios import warm_up
from a1studio.session import Session, SessionConfig
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim.options import sim_config
from a1studio.sim.world import load_world, robot_calibration
from a1studio.soak_link import ROBOT_ID, BridgeChild
from a1studio.ui.app import Studio, StudioConfig
from a1studio.ui.headless import HeadlessClient
from a1studio.ui.panel_spec import PANELS_DIR

PRESET = "iros2021"
UPRIGHT_S = 2.0  # standing this long after a recovery counts it [s, wall clock]
RECOVERY_TIMEOUT_S = 20.0  # a recovery that has not stood by then failed [s]
FAR_OUT_SHARE = 0.3  # share of fuzzed numbers far outside their range
ACTION_PERIOD_S = (0.05, 0.4)  # pause between fuzz inputs [s]
MAX_BROWSERS = 4
LINK_RECOVERY_TIMEOUT_S = 60.0  # a link not driving again by then failed to recover [s]
ARM_RETRY_S = 1.0  # press Arm again after this long without the session armed [s]
KILLED_S = (0.2, 3.0)  # how long a killed bridge's endpoint stays dead [s]
PAUSED_S = (0.2, 4.0)  # how long a bridge stays stopped [s]


def push_labels() -> tuple[str, ...]:
    """The page's push buttons: `Push` and one per preset of web_panels/push.toml."""
    tables = (PANELS_DIR / "push.toml").read_text()
    return ("Push", *(t["label"] for t in tomllib.loads(tables).get("push_presets", [])))


class ExceptionCount(logging.Handler):
    """Counts logged exceptions (records with exc_info) and errors of asyncio, plus uncaught thread exceptions."""

    def __init__(self) -> None:
        super().__init__(logging.ERROR)
        self.texts: list[str] = []

    def emit(self, record: logging.LogRecord) -> None:
        """Count `record` if it carries an exception or comes from asyncio."""
        if record.exc_info is not None or record.name.startswith("asyncio"):
            self.texts.append(f"{record.name}: {record.getMessage()}: {record.exc_info and record.exc_info[1]}")

    def thread_hook(self, args: threading.ExceptHookArgs) -> None:
        """`threading.excepthook`: count an exception that ended a thread."""
        self.texts.append(f"thread {args.thread.name if args.thread else '?'}: {args.exc_value!r}")


@dataclass
class SoakReport:
    """The figures of one soak (see the module docstring)."""

    minutes: float
    ticks: int = 0
    overrun_frac: float = 0.0
    rss_growth_mb: float = 0.0
    exceptions: int = 0
    loop_alive: bool = False
    fuzz_inputs: int = 0
    bad_inputs_rejected: int = 0
    link_flaps: int = 0
    link_recoveries: int = 0
    link_kills: int = 0
    link_pauses: int = 0
    failed_link_recoveries: int = 0
    link_failures: int = 0
    bridge_exceptions: int = 0
    falls: int = 0
    recoveries: int = 0
    failed_recoveries: int = 0
    browsers_connected: int = 0
    zenoh: bool = False
    exception_texts: list[str] = field(default_factory=list)

    def healthy(self) -> bool:
        """The loop lives, nothing raised on either side, every fall and every link flap was recovered."""
        return (
            self.loop_alive
            and self.exceptions == 0
            and self.bridge_exceptions == 0
            and self.recoveries == self.falls
            and self.link_recoveries == self.link_flaps
        )


def fallen(session: Session) -> bool:
    """Whether the simulated trunk is down (the one fall rule, `fall_watch.is_fallen`, on flat ground)."""
    qpos = session.frame.qpos
    return is_fallen(float(qpos[2]), rpy_from_rot(quat_to_rot(qpos[3:7])))


class Fuzzer:
    """Random page inputs from headless browsers, link flaps (with a `bridge`), and the operator's recoveries."""

    def __init__(self, studio: Studio, rng: random.Random, report: SoakReport, bridge: BridgeChild | None = None):
        self.studio, self.session, self.rng, self.report = studio, studio.session, rng, report
        self.bridge = bridge
        self.operator = HeadlessClient(studio.url)
        self.browsers: collections.deque[HeadlessClient] = collections.deque()
        self.widgets = [(name, handle) for name, handles in studio.binder.handles.items() for handle in handles]

    def close(self) -> None:
        """Every browser leaves."""
        for client in [self.operator, *self.browsers]:
            client.close()

    def step(self) -> None:
        """One random input."""
        kind = self.rng.choices(
            ("param", "gait", "push", "payload", "preset", "estop", "browser", "reset", "link"),
            (60, 6, 8, 4, 4, 3, 6, 2, 0 if self.bridge is None else 1),
        )[0]
        op = self.operator
        if kind == "link":
            self.flap_link()
        elif kind == "param":
            self._param()
        elif kind == "gait":
            op.send_gui_value("Gait", self.rng.choice(spec("command.gait").choices))
        elif kind == "push":
            op.send_gui_value(self.rng.choice(push_labels()), True)
        elif kind == "payload":
            op.send_gui_value("Load on the back", self.rng.random() < 0.5)
        elif kind == "preset":
            self._load_preset()
        elif kind == "estop":
            op.send_gui_value("E-STOP", True)
            time.sleep(self.rng.uniform(0.05, 0.5))
            op.send_gui_value("Arm", True)
        elif kind == "browser":
            if self.browsers and (len(self.browsers) >= MAX_BROWSERS or self.rng.random() < 0.5):
                self.browsers.popleft().close()
            else:
                self.browsers.append(HeadlessClient(self.studio.url))
                self.report.browsers_connected += 1
        else:
            op.send_gui_value("Reset robot", True)
        self.report.fuzz_inputs += 1

    def _param(self) -> None:
        name, handle = self.rng.choice(self.widgets)
        s = spec(name)
        value: object
        if s.kind == "bool":
            value = self.rng.random() < 0.5
        elif s.kind == "choice":
            value = self.rng.choice(s.choices)
        elif self.rng.random() < FAR_OUT_SHARE:
            span = (s.hi - s.lo) if math.isfinite(s.hi - s.lo) else 1e3
            far = self.rng.uniform(0.1, 100.0) * span
            value = self.rng.choice((s.lo - far, s.hi + far))
        else:
            value = self.rng.uniform(s.lo, s.hi)
        self.operator.send_gui_value_to(handle._impl.uuid, value)
        if s.kind == "float" and not s.lo <= float(value) <= s.hi:
            deadline = time.monotonic() + 1.0
            while time.monotonic() < deadline and float(self.session.params[name]) not in (s.lo, s.hi):
                time.sleep(0.01)
            if float(self.session.params[name]) in (s.lo, s.hi):
                self.report.bad_inputs_rejected += 1

    def _load_preset(self) -> None:
        self.operator.send_gui_value("Preset", PRESET)
        self.operator.send_gui_value("Load preset", True)

    def flap_link(self) -> None:
        """Kill and restart the bridge, or pause it (in turn), then recover as the operator would."""
        assert self.bridge is not None  # only drawn with a bridge
        if self.report.link_flaps % 2 == 0:
            self.bridge.kill_and_restart(self.rng.uniform(*KILLED_S))
            self.report.link_kills += 1
        else:
            self.bridge.pause(self.rng.uniform(*PAUSED_S))
            self.report.link_pauses += 1
        self.report.link_flaps += 1
        if self.recover_link():
            self.report.link_recoveries += 1
        else:
            self.report.failed_link_recoveries += 1

    def recover_link(self) -> bool:
        """Wait for the link, put a fallen robot back up, reset and arm; True once the bridge has taken commands for
        `UPRIGHT_S` (also how the soak over zenoh starts: the studio starts disarmed over a link)."""
        session = self.session
        deadline, armed_at, driving = time.monotonic() + LINK_RECOVERY_TIMEOUT_S, -ARM_RETRY_S, Holds(UPRIGHT_S)
        while time.monotonic() < deadline:
            now, status = time.monotonic(), session.link_status() or {}
            connected = status.get("state") == "connected"
            if connected and (fallen(session) or session.fall_watch.fallen):
                self.report.falls += 1
                if self.recover():
                    self.report.recoveries += 1
                else:
                    self.report.failed_recoveries += 1
                driving.update(False, now)
                continue
            if connected and not session.arming.armed and now - armed_at >= ARM_RETRY_S:
                # the robot may lie tilted after the pause (the bridge trips on its tilt limit before the fall
                # rule calls it down): the operator puts it back up, then arms
                self.operator.send_gui_value("Reset robot", True)
                self.operator.send_gui_value("Arm", True)
                armed_at = now
            flowing = connected and session.arming.armed and bool(status.get("armed")) and not session.link_error
            if driving.update(flowing, now):
                return True
            time.sleep(0.05)
        return False

    def recover(self) -> bool:
        """The operator's recovery through the page: preset, stop, reset, arm; True once it stands upright.
        While it is down (it fell again before the preset applied) or not armed (the link refused the arm, the
        bridge tripped), the operator presses Reset robot and Arm again, once per `ARM_RETRY_S`."""
        self._load_preset()
        self.operator.send_gui_value("Gait", "stand")
        self.operator.send_gui_value("Stop (Space)", True)
        self.operator.send_gui_value("Reset robot", True)
        self.operator.send_gui_value("Arm", True)
        pressed_s = time.monotonic()
        deadline, upright = pressed_s + RECOVERY_TIMEOUT_S, Holds(UPRIGHT_S)
        while time.monotonic() < deadline:
            now, down = time.monotonic(), fallen(self.session)
            standing = not down and self.session.arming.armed
            if not standing and now - pressed_s >= ARM_RETRY_S:
                if down:
                    self.operator.send_gui_value("Reset robot", True)
                self.operator.send_gui_value("Arm", True)
                pressed_s = now
            if upright.update(standing, now):
                return True
            time.sleep(0.05)
        return False


class Holds:
    """Whether a condition has held for `seconds` [s, wall clock] without a break."""

    def __init__(self, seconds: float):
        self.seconds = seconds
        self.since: float | None = None

    def update(self, holding: bool, now: float) -> bool:
        """The condition's value at `now` [s, monotonic]; True once it has held for `seconds`."""
        if not holding:
            self.since = None
            return False
        if self.since is None:
            self.since = now
        return now - self.since >= self.seconds


@contextlib.contextmanager
def soak_robot(seed: int, bridge: BridgeChild | None) -> Iterator[tuple[RobotBackend, RobotFacts, mujoco.MjModel]]:
    """The robot of the soak, its facts and the page's model: the embedded simulation, or the `bridge`'s."""
    if bridge is None:
        robot = MujocoRobot(sim_config("flat", seed, load_world(DEFAULT_WORLD) | load_preset(PRESET), None))
        try:
            yield robot, robot.facts, load_scene().model
        finally:
            robot.close()
        return
    from a1studio.link.client import open_zenoh_robot  # zenoh's client: only for the soak over a link

    scene = load_scene()
    bridge.start()
    try:
        with open_zenoh_robot([bridge.endpoint], [], ROBOT_ID, auto_arm=False) as linked:
            yield linked, scene.facts, scene.model
    finally:
        bridge.close()


def run_soak(
    minutes: float, seed: int = 0, zenoh: bool = False, progress: Callable[[str], None] | None = None
) -> SoakReport:
    """Run the soak for `minutes` of wall-clock time and return its report (`zenoh`: the robot behind a bridge;
    `progress`: gets a line each minute)."""
    report = SoakReport(minutes=minutes, zenoh=zenoh)
    counter = ExceptionCount()
    logging.getLogger().addHandler(counter)
    hook, threading.excepthook = threading.excepthook, counter.thread_hook
    rng = random.Random(seed)
    world, preset = load_world(DEFAULT_WORLD), load_preset(PRESET)
    with tempfile.TemporaryDirectory(prefix="a1studio-soak-") as logs:
        bridge = BridgeChild(Path(logs) / "bridge.stderr", seed) if zenoh else None
        try:
            with contextlib.ExitStack() as stack:
                robot, facts, model = stack.enter_context(soak_robot(seed, bridge))
                base = world | robot_calibration(world, facts.mass_kg) | facts.nominal_values()
                session = Session(robot, ParamStore(base | preset), SessionConfig(), facts, base)
                studio = Studio(session, model, StudioConfig(port=free_port(), preset=PRESET), base | preset)
                stack.callback(studio.close)
                stack.callback(session.stop)
                session.start()
                fuzzer = Fuzzer(studio, rng, report, bridge)
                stack.callback(fuzzer.close)
                soak_loop(fuzzer, minutes, progress)
        finally:
            threading.excepthook = hook
            logging.getLogger().removeHandler(counter)
        bridge_texts = bridge.tracebacks() if bridge is not None else []
    report.bridge_exceptions = len(bridge_texts)
    report.exceptions = len(counter.texts)
    report.exception_texts = (counter.texts + [f"bridge: {text}" for text in bridge_texts])[:20]
    return report


def loop_answers(session: Session, timeout_s: float = 2.0) -> bool:
    """Whether the session's loop is running and carries out a posted action within `timeout_s` (it takes actions
    at tick boundaries, and while a linked robot is disarmed or unreachable between polls)."""
    done = threading.Event()
    session.post("soak liveness check", done.set)
    return session.running and done.wait(timeout_s)


def soak_loop(fuzzer: Fuzzer, minutes: float, progress: Callable[[str], None] | None = None) -> None:
    """Fuzz for `minutes`, recovering from every fall; fill the loop's figures of the fuzzer's report;
    `progress` gets a line each minute."""
    session, report, rng = fuzzer.session, fuzzer.report, fuzzer.rng
    start = time.monotonic()
    next_progress_s = start + 60.0
    end, warm_until = start + 60.0 * minutes, start + min(60.0, 0.1 * 60.0 * minutes)
    if fuzzer.bridge is not None and not fuzzer.recover_link():  # the operator arms the linked robot first
        report.failed_link_recoveries += 1
    rss_start: float | None = None
    while time.monotonic() < end:
        if rss_start is None and time.monotonic() >= warm_until:
            rss_start = rss_mb()
        if fallen(session):
            report.falls += 1
            if fuzzer.recover():
                report.recoveries += 1
            else:
                report.failed_recoveries += 1
            continue
        fuzzer.step()
        time.sleep(rng.uniform(*ACTION_PERIOD_S))
        if progress is not None and time.monotonic() >= next_progress_s:
            next_progress_s += 60.0
            progress(
                f"soak: {(time.monotonic() - start) / 60.0:.0f}/{minutes:g} min, {session.tick} ticks, "
                f"{report.fuzz_inputs} inputs, falls {report.recoveries}/{report.falls} recovered, "
                f"link flaps {report.link_recoveries}/{report.link_flaps} recovered, {session.overruns} overruns"
            )
    report.loop_alive = loop_answers(session)
    report.ticks = session.tick
    report.overrun_frac = session.overruns / max(session.tick, 1)
    report.rss_growth_mb = rss_mb() - (rss_start if rss_start is not None else rss_mb())
    report.link_failures = session.link_failures


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio soak` to the command line."""
    p = subparsers.add_parser("soak", help="run the studio under a fuzzer for a while and report its health")
    p.add_argument("--minutes", type=float, default=5.0, help="wall-clock minutes (default 5)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--zenoh",
        action="store_true",
        help="drive a simulated A1 behind a bridge in another process, and kill, restart and pause the bridge",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run `a1studio soak`; exit code 1 when the loop died, an exception happened, or a fall or a link flap
    was not recovered."""
    limit_arenas()  # as `a1studio serve` does
    warm_up()
    report = run_soak(args.minutes, args.seed, args.zenoh, lambda line: print(line, file=sys.stderr, flush=True))
    figures = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in report.__dict__.items()}
    if args.json:
        print(json.dumps(figures))
    else:
        for k, v in figures.items():
            print(f"{k}: {v}")
    return 0 if report.healthy() else 1
