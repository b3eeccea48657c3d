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
the store clamped into range), link_flaps and link_recoveries (0: no link in
this soak; `--zenoh` is not implemented), falls, recoveries.
"""

from __future__ import annotations

import argparse
import collections
import json
import logging
import math
import random
import threading
import time
import tomllib
from dataclasses import dataclass, field

from a1studio.control.rotation import quat_to_rot, rpy_from_rot
from a1studio.fall_watch import is_fallen
from a1studio.params import DEFAULT_WORLD, ParamStore, load_preset, spec
from a1studio.processes import free_port
from a1studio.scenarios import warm_up
from a1studio.session import Session, SessionConfig
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim.options import sim_config
from a1studio.sim.world import load_world, robot_calibration
from a1studio.ui.app import Studio, StudioConfig
from a1studio.ui.headless import HeadlessClient
from a1studio.ui.panel_spec import PANELS_DIR

PRESET = "iros2021"
UPRIGHT_S = 2.0  # standing this long after a recovery counts it [s, wall clock]
RECOVERY_TIMEOUT_S = 20.0  # a recovery that has not stood by then failed [s]
FAR_OUT_SHARE = 0.3  # share of fuzzed numbers far outside their range
ACTION_PERIOD_S = (0.05, 0.4)  # pause between fuzz inputs [s]
MAX_BROWSERS = 4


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
    falls: int = 0
    recoveries: int = 0
    failed_recoveries: int = 0
    browsers_connected: int = 0
    exception_texts: list[str] = field(default_factory=list)


def rss_mb() -> float:
    """This process's resident set size [MiB]."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * 4096 / 2**20


def fallen(session: Session) -> bool:
    """Whether the simulated trunk is down (the one fall rule, `fall_watch.is_fallen`, on flat ground)."""
    qpos = session.frame.qpos
    return is_fallen(float(qpos[2]), rpy_from_rot(quat_to_rot(qpos[3:7])))


class Fuzzer:
    """Random page inputs from headless browsers, and the operator's recovery after a fall."""

    def __init__(self, studio: Studio, rng: random.Random, report: SoakReport):
        self.studio, self.session, self.rng, self.report = studio, studio.session, rng, report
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
            ("param", "gait", "push", "payload", "preset", "estop", "browser", "reset"), (60, 6, 8, 4, 4, 3, 6, 2)
        )[0]
        op = self.operator
        if kind == "param":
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

    def recover(self) -> bool:
        """The operator's recovery through the page: preset, stop, reset, arm; True once it stands upright."""
        self._load_preset()
        self.operator.send_gui_value("Gait", "stand")
        self.operator.send_gui_value("Stop (Space)", True)
        self.operator.send_gui_value("Reset robot", True)
        self.operator.send_gui_value("Arm", True)
        deadline, upright_since = time.monotonic() + RECOVERY_TIMEOUT_S, None
        while time.monotonic() < deadline:
            now = time.monotonic()
            if fallen(self.session) or not self.session.arming.armed:
                upright_since = None
                if fallen(self.session) and now > deadline - RECOVERY_TIMEOUT_S + 1.0:
                    self.operator.send_gui_value("Reset robot", True)  # it fell again before the preset applied
                    self.operator.send_gui_value("Arm", True)
            elif upright_since is None:
                upright_since = now
            elif now - upright_since >= UPRIGHT_S:
                return True
            time.sleep(0.05)
        return False


def run_soak(minutes: float, seed: int = 0) -> SoakReport:
    """Run the soak for `minutes` of wall-clock time and return its report."""
    report = SoakReport(minutes=minutes)
    counter = ExceptionCount()
    logging.getLogger().addHandler(counter)
    hook, threading.excepthook = threading.excepthook, counter.thread_hook
    rng = random.Random(seed)
    world = load_world(DEFAULT_WORLD)
    preset = load_preset(PRESET)
    robot = MujocoRobot(sim_config("flat", seed, world | preset, None))
    try:
        base = world | robot_calibration(world, robot.facts.mass_kg) | robot.facts.nominal_values()
        session = Session(robot, ParamStore(base | preset), SessionConfig(), robot.facts, base)
        studio = Studio(session, load_scene().model, StudioConfig(port=free_port(), preset=PRESET), base | preset)
        fuzzer = None
        try:
            session.start()
            fuzzer = Fuzzer(studio, rng, report)
            start = time.monotonic()
            end, warm_until = start + 60.0 * minutes, start + min(60.0, 0.1 * 60.0 * minutes)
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
            tick = session.tick
            time.sleep(0.5)
            report.loop_alive = session.running and session.tick > tick
            report.ticks = session.tick
            report.overrun_frac = session.overruns / max(session.tick, 1)
            report.rss_growth_mb = rss_mb() - (rss_start if rss_start is not None else rss_mb())
        finally:
            if fuzzer is not None:
                fuzzer.close()
            session.stop()
            studio.close()
    finally:
        robot.close()
        threading.excepthook = hook
        logging.getLogger().removeHandler(counter)
    report.exceptions = len(counter.texts)
    report.exception_texts = counter.texts[:20]
    return report


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add `a1studio soak` to the command line."""
    p = subparsers.add_parser("soak", help="run the studio under a fuzzer for a while and report its health")
    p.add_argument("--minutes", type=float, default=5.0, help="wall-clock minutes (default 5)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run `a1studio soak`; exit code 1 when the loop died, an exception happened or a fall was not recovered."""
    warm_up()
    report = run_soak(args.minutes, args.seed)
    figures = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in report.__dict__.items()}
    if args.json:
        print(json.dumps(figures))
    else:
        for k, v in figures.items():
            print(f"{k}: {v}")
    healthy = report.loop_alive and report.exceptions == 0 and report.recoveries == report.falls
    return 0 if healthy else 1
