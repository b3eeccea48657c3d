"""The zenoh benchmarks run end to end across two processes and return sane figures (no speed asserted)."""

from __future__ import annotations

import math

from a1studio.link.bench import zenoh_loop_cmd_age_ms_p99, zenoh_rtt_us


def test_ping_pong_returns_ordered_percentiles():
    p50, p99 = zenoh_rtt_us(samples=200, warmup=20)
    assert 0.0 < p50 <= p99 and math.isfinite(p99)


def test_ping_pong_over_the_secure_link_returns_ordered_percentiles():
    p50, p99 = zenoh_rtt_us(samples=200, warmup=20, secure=True)
    assert 0.0 < p50 <= p99 and math.isfinite(p99)


def test_closed_loop_reports_a_command_age():
    age_ms = zenoh_loop_cmd_age_ms_p99(duration_s=1.0)
    assert 0.0 < age_ms < 1000.0  # every tick was acknowledged within the client's state timeout
