"""Benchmarks of the zenoh link, each across two processes on 127.0.0.1.

* `zenoh_rtt_us`: 200-byte ping-pong between this process and an echo
  process (`python -m a1studio.link.bench echo --listen EP`); round trip in
  microseconds, (p50, p99). With `secure`, over the secure link: mutual TLS
  with certificates made for the run (`certs.init_certs` in a temporary
  folder), the echo process enforcing the bridge's access control, this
  process an operator.
* `zenoh_loop_cmd_age_ms_p99`: the baseline controller standing the robot
  against `a1studio bridge --sim` at 500 Hz for `duration_s`; the command age
  of one tick is the time from publishing a command to receiving the state
  that acknowledges it (the bridge applied it), measured on this process's
  clock; returns its 99th percentile in milliseconds.

Numbers, not pass/fail: `a1studio bench` reports them through `bench_figures`.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import zenoh

from a1studio.link.acl import AccessControl
from a1studio.link.config import LinkConfig, open_session
from a1studio.processes import free_endpoint, ready_child

PING_KEY, PONG_KEY = "a1studio/bench/ping", "a1studio/bench/pong"
PAYLOAD_BYTES = 200
READY_TIMEOUT_S = 30.0
REPLY_TIMEOUT_S = 1.0


def _echo(listen: str, secure: Path | None) -> int:
    """The far end of the ping-pong: republish every ping as a pong (`secure`: as the bridge of that folder)."""
    from a1studio.link.certs import tls_config

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    link = (
        LinkConfig(listen=[listen])
        if secure is None
        else LinkConfig(listen=[listen], tls=tls_config(secure, "bridge"), access_control=AccessControl())
    )
    session = open_session(link)
    try:
        pong = session.declare_publisher(PONG_KEY, priority=zenoh.Priority.REAL_TIME, express=True)
        sub = session.declare_subscriber(PING_KEY, lambda sample: pong.put(sample.payload.to_bytes()))
        print("echo ready", flush=True)
        stop.wait()
        sub.undeclare()
        pong.undeclare()
    finally:
        session.close()
    return 0


@contextlib.contextmanager
def _link(secure: bool) -> Iterator[tuple[list[str], Callable[[str], LinkConfig]]]:
    """The echo process's extra flags and this end's link (to an endpoint), plain or secure (fresh certificates)."""
    if not secure:
        yield [], lambda endpoint: LinkConfig(connect=[endpoint])
        return
    from a1studio.link.certs import init_certs, tls_config

    with tempfile.TemporaryDirectory(prefix="a1studio-bench-certs-") as tmp:
        folder = Path(tmp) / "certs"
        init_certs(folder)
        tls = tls_config(folder, "operator")
        yield ["--secure", str(folder)], lambda endpoint: LinkConfig(connect=[endpoint], tls=tls)


def zenoh_rtt_us(samples: int = 2000, warmup: int = 100, secure: bool = False) -> tuple[float, float]:
    """(p50, p99) round trip of a 200-byte message to another process and back [us] (`secure`: mutual TLS)."""
    with _link(secure) as (echo_flags, link):
        endpoint = free_endpoint().replace("tcp/", "tls/", 1) if secure else free_endpoint()
        return _ping_pong(endpoint, echo_flags, link(endpoint), samples, warmup)


def _ping_pong(
    endpoint: str, echo_flags: list[str], link: LinkConfig, samples: int, warmup: int
) -> tuple[float, float]:
    argv = [sys.executable, "-m", "a1studio.link.bench", "echo", "--listen", endpoint, *echo_flags]
    with ready_child(argv, "echo ready"):
        session = open_session(link)
        try:
            cond = threading.Condition()
            got: list[int] = []

            def on_pong(sample: zenoh.Sample) -> None:
                with cond:
                    got.append(int.from_bytes(sample.payload.to_bytes()[:8], "little"))
                    cond.notify_all()

            sub = session.declare_subscriber(PONG_KEY, on_pong)
            ping = session.declare_publisher(PING_KEY, priority=zenoh.Priority.REAL_TIME, express=True)
            try:
                rtt_s: list[float] = []
                deadline = time.monotonic() + READY_TIMEOUT_S
                k = 0
                while len(rtt_s) < samples:
                    if time.monotonic() > deadline:
                        raise RuntimeError("zenoh ping-pong: the echo process stopped answering")
                    k += 1
                    t0 = time.perf_counter()
                    ping.put(k.to_bytes(8, "little") + bytes(PAYLOAD_BYTES - 8))
                    with cond:
                        ok = cond.wait_for(functools.partial(list.__contains__, got, k), REPLY_TIMEOUT_S)
                        got.clear()
                    if ok and k > warmup:
                        rtt_s.append(time.perf_counter() - t0)
                    if k <= warmup:
                        deadline = time.monotonic() + READY_TIMEOUT_S  # discovery can take a moment
            finally:
                ping.undeclare()
                sub.undeclare()
        finally:
            session.close()
    us = 1e6 * np.array(rtt_s)
    return float(np.percentile(us, 50)), float(np.percentile(us, 99))


def zenoh_loop_cmd_age_ms_p99(duration_s: float = 10.0) -> float:
    """p99 command age [ms] of a 500 Hz closed loop (controller here, sim bridge in another process)."""
    from a1studio.control.config import ControllerConfig
    from a1studio.control.controller import Command, Controller
    from a1studio.link.client import open_zenoh_robot
    from a1studio.loop import ClosedLoop
    from a1studio.scenarios import Scenario, parameter_values

    endpoint = free_endpoint()
    bridge = ["a1studio.cli", "bridge", "--sim", "--state-hz", "500", "--listen", endpoint, "--robot-id", "bench"]
    with (
        ready_child([sys.executable, "-m", *bridge], "bridge ready"),
        open_zenoh_robot([endpoint], [], "bench", auto_arm=True) as robot,
    ):
        ticks = int(round(duration_s / robot.dt_s))
        loop = ClosedLoop(
            robot, Controller(ControllerConfig.from_values(parameter_values(Scenario()))), timing_ticks=ticks
        )
        command = Command()  # stand
        for _ in range(ticks):
            loop.step(command)
    return loop.exchange_s.percentile_us(99) / 1e3


def bench_figures(quick: bool = False, log: Callable[[str], None] = lambda _: None) -> dict:
    """The zenoh section of `a1studio bench` (`quick`: short runs for a smoke test)."""
    log("zenoh: 200-byte ping-pong between two processes")
    p50, p99 = zenoh_rtt_us(samples=300 if quick else 2000)
    log("zenoh: the same ping-pong over mutual TLS with the bridge's access control")
    tls_p50, tls_p99 = zenoh_rtt_us(samples=300 if quick else 2000, secure=True)
    log("zenoh: 500 Hz closed loop against a sim bridge")
    age_ms = zenoh_loop_cmd_age_ms_p99(duration_s=2.0 if quick else 10.0)
    return {
        "zenoh_rtt_us_p50": p50,
        "zenoh_rtt_us_p99": p99,
        "zenoh_rtt_tls_us_p50": tls_p50,
        "zenoh_rtt_tls_us_p99": tls_p99,
        "zenoh_loop_cmd_age_ms_p99": age_ms,
    }


def main(argv: list[str] | None = None) -> int:
    """`python -m a1studio.link.bench echo|run`."""
    parser = argparse.ArgumentParser(prog="python -m a1studio.link.bench")
    sub = parser.add_subparsers(dest="what", required=True)
    echo = sub.add_parser("echo", help="serve the far end of the ping-pong")
    echo.add_argument("--listen", required=True)
    echo.add_argument("--secure", type=Path, help="serve as the bridge of this certificate folder")
    sub.add_parser("run", help="print the figures (as `a1studio bench --only zenoh` does)")
    args = parser.parse_args(argv)
    if args.what == "echo":
        return _echo(args.listen, args.secure)
    print(bench_figures())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
