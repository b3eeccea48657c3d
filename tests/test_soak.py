"""`a1studio soak`, two minutes: the page fuzzer loses nothing (a1studio/soak.py)."""

from __future__ import annotations

from a1studio.soak import run_soak


def test_a_two_minute_soak_keeps_the_loop_raises_nothing_and_recovers_from_every_fall():
    report = run_soak(2.0, seed=0)
    assert report.loop_alive
    assert report.exception_texts == [] and report.exceptions == 0
    assert report.recoveries == report.falls and report.failed_recoveries == 0
    assert report.fuzz_inputs > 100 and report.bad_inputs_rejected > 0
    assert report.browsers_connected > 0
