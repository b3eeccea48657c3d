"""`a1studio soak`, two minutes: the page fuzzer loses nothing, on the embedded simulation and over zenoh with
the bridge flapping (a1studio/soak.py, a1studio/soak_link.py)."""

from __future__ import annotations

from a1studio.soak import run_soak


def test_a_two_minute_soak_keeps_the_loop_raises_nothing_and_recovers_from_every_fall():
    report = run_soak(2.0, seed=0)
    assert report.loop_alive
    assert report.exception_texts == [] and report.exceptions == 0
    assert report.recoveries == report.falls and report.failed_recoveries == 0
    assert report.fuzz_inputs > 100 and report.bad_inputs_rejected > 0
    assert report.browsers_connected > 0


def test_a_two_minute_soak_over_zenoh_recovers_from_every_bridge_kill_and_pause():
    report = run_soak(2.0, seed=1, zenoh=True)
    assert report.loop_alive
    assert report.exception_texts == [] and report.exceptions == 0 and report.bridge_exceptions == 0
    assert report.recoveries == report.falls and report.failed_recoveries == 0
    assert report.link_kills >= 1 and report.link_pauses >= 1  # the bridge killed and restarted, and paused
    assert report.link_recoveries == report.link_flaps and report.failed_link_recoveries == 0
    assert report.fuzz_inputs > 50 and report.ticks > 10_000
