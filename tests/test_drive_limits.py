"""The drive limits per gait: at the most the page can command (a key held to the gait's limit), on every axis and
both ways, the robot stays up, both controllers, 0 and 6 kg, in the realistic world (`a1studio.drive_limits`)."""

from __future__ import annotations

import pytest

from a1studio.drive_limits import AXES, GAIT_LIMITS, MAX_TILT_DEG, gait_limits
from a1studio.params import spec
from a1studio.scenarios import FALL_TILT_DEG, Scenario, run_scenario

FIELDS = {"vx": "vx_mps", "vy": "vy_mps", "wz": "wz_radps"}
PARAMS = {"vx": "command.vx_mps", "vy": "command.vy_mps", "wz": "command.wz_radps"}


def test_every_limit_is_inside_the_registry_range_and_stand_drives_like_walk():
    for limits in GAIT_LIMITS.values():
        for axis in AXES:
            lo, hi = limits.range(axis)
            assert spec(PARAMS[axis]).lo <= lo < 0.0 < hi <= spec(PARAMS[axis]).hi
            assert limits.clamp(axis, 10.0) == hi and limits.clamp(axis, -10.0) == lo
            assert limits.scaled(axis, 1.0) == hi and limits.scaled(axis, -1.0) == lo
    assert gait_limits("stand") == gait_limits("walk")
    assert MAX_TILT_DEG <= FALL_TILT_DEG / 3


@pytest.mark.slow
@pytest.mark.parametrize("sign", [1, -1])
@pytest.mark.parametrize("axis", AXES)
@pytest.mark.parametrize("gait", sorted(GAIT_LIMITS))
def test_the_most_the_page_commands_keeps_the_robot_up(gait, axis, sign):
    value = gait_limits(gait).scaled(axis, float(sign))
    for controller in ("baseline", "adaptive"):
        for payload_kg in (0.0, 6.0):
            scenario = Scenario(controller=controller, gait=gait, duration_s=6.0, payload_kg=payload_kg)
            setattr(scenario, FIELDS[axis], value)
            result = run_scenario(scenario)
            what = f"{gait} {axis}={value:+g} {controller} {payload_kg:g} kg"
            assert not result["fell"], what
            assert max(result["roll_err_max_deg"], result["pitch_err_max_deg"]) <= MAX_TILT_DEG, what
