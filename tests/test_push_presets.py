"""The Push panel's presets hold a healthy robot up and push the way their names say."""

from __future__ import annotations

import tomllib

import pytest

from a1studio.scenarios import Scenario, run_scenario
from a1studio.sim_controls import push_settings
from a1studio.sim_extras import Push
from a1studio.ui.panel_spec import PANELS_DIR
from a1studio.ui.push import PushPreset

TILT_LIMIT_DEG = 20.0
FIRST_PUSH_S = 1.5  # the gait settled
GAP_S = 1.6  # between pushes: not a multiple of the 1.2 s walk period, so each lands at another phase


def presets() -> list[PushPreset]:
    tables = tomllib.loads((PANELS_DIR / "push.toml").read_text())["push_presets"]
    return [PushPreset.from_table(t, f"push preset {i + 1}") for i, t in enumerate(tables)]


def test_each_preset_pushes_the_way_its_name_says():
    for preset in presets():
        assert preset.direction in preset.label.lower(), preset


@pytest.mark.parametrize("controller", ["baseline", "adaptive"])
@pytest.mark.parametrize("gait", ["stand", "walk"])
def test_the_push_presets_do_not_tip_a_healthy_robot(controller, gait):
    """Every preset in turn, heading frame = world frame (the robot faces +x): no fall, tilt within 20 deg."""
    pushes = []
    for i, preset in enumerate(presets()):
        force, duration, point = push_settings({}, preset.direction, preset.force_n, preset.duration_s, preset.point)
        pushes.append(Push(force, FIRST_PUSH_S + i * GAP_S, duration, point))
    end_s = max(p.start_s + p.duration_s for p in pushes) + 1.0
    r = run_scenario(Scenario(controller=controller, gait=gait, duration_s=end_s, pushes=pushes))
    assert not r["fell"]
    assert max(r["roll_err_max_deg"], r["pitch_err_max_deg"]) < TILT_LIMIT_DEG, r
