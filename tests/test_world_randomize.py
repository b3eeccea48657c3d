"""Seeded random worlds, the rough terrain, and `--world` / `--randomize` on the command line."""

import json
import subprocess
import sys
from dataclasses import fields

import numpy as np
import pytest

from a1studio.params import WORLDS_DIR, defaults
from a1studio.scenarios import Scenario
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot
from a1studio.sim.options import sim_config
from a1studio.sim.randomize import RANGES, RandomizationRanges, draw_world, randomize_scenario
from a1studio.sim.world import load_world

A1STUDIO = [sys.executable, "-m", "a1studio.cli"]
BASE = defaults() | load_world("realistic")


def test_the_same_seed_draws_the_same_world_and_others_differ():
    assert draw_world(7, BASE) == draw_world(7, BASE)
    drawn = {json.dumps(draw_world(seed, BASE).summary(), sort_keys=True) for seed in range(20)}
    assert len(drawn) == 20


def test_draws_stay_in_the_ranges_and_scale_the_base_world():
    latencies = set()
    for seed in range(200):
        world = draw_world(seed, BASE)
        v = {k: float(x) for k, x in world.sim_values.items()}  # every drawn value is a number
        for axis, value in zip("xyz", world.payload_offset_m, strict=True):
            lo, hi = getattr(RANGES, f"payload_offset_{axis}_m")
            assert lo <= value <= hi
        assert RANGES.foot_friction[0] <= v["sim.foot_friction"] <= RANGES.foot_friction[1]
        assert 0.9 <= v["sim.trunk_mass_scale"] <= 1.1
        assert 0.0 <= v["sim.bump_height_m"] <= 0.02
        damping_scale = v["sim.joint_damping_nms_per_rad"] / float(BASE["sim.joint_damping_nms_per_rad"])
        assert 0.5 <= damping_scale <= 2.0
        assert v["sim.abduction_damping_nms_per_rad"] / float(
            BASE["sim.abduction_damping_nms_per_rad"]
        ) == pytest.approx(damping_scale)
        assert 0.5 <= v["sim.joint_friction_nm"] / float(BASE["sim.joint_friction_nm"]) <= 2.0
        latencies.add(v["sim.latency_ticks"])
    assert latencies == {0.0, 1.0, 2.0, 3.0}


def test_bad_ranges_and_seeds_are_refused():
    with pytest.raises(ValueError, match="foot_friction"):
        RandomizationRanges(foot_friction=(1.0, 0.4))
    with pytest.raises(ValueError, match="positive"):
        RandomizationRanges(joint_damping_scale=(0.0, 2.0))
    with pytest.raises(ValueError, match="--randomize"):
        draw_world(-1, BASE)
    assert len(fields(RandomizationRanges)) == 9  # every drawn quantity has its range in the one dataclass


def test_a_randomised_scenario_lives_in_its_world():
    asked = Scenario(
        payload_kg=6.0, payload_offset_m=(0.01, 0.0, 0.0), randomize=4, overrides={"sim.foot_friction": 0.55}
    )
    scenario, world = randomize_scenario(asked, BASE)
    assert scenario.terrain == "rough" and scenario.randomize is None and scenario.seed == 4
    assert scenario.payload_offset_m[0] == pytest.approx(0.01 + world.payload_offset_m[0])
    assert scenario.overrides["sim.foot_friction"] == 0.55  # the user's --set wins over the draw
    assert scenario.overrides["sim.latency_ticks"] == world.sim_values["sim.latency_ticks"]
    sloped, _ = randomize_scenario(Scenario(terrain="slope", randomize=4), BASE)
    assert sloped.terrain == "slope"


def test_bumps_are_seeded_clear_of_the_start_and_as_high_as_asked():
    robot = MujocoRobot(sim_config("rough", 5, BASE | {"sim.bump_height_m": 0.015}))
    again = MujocoRobot(sim_config("rough", 5, BASE | {"sim.bump_height_m": 0.015}))
    other = MujocoRobot(sim_config("rough", 6, BASE | {"sim.bump_height_m": 0.015}))
    bumps = robot.world_slot._bumps
    assert len(bumps) == 160
    m = robot.model
    assert np.array_equal(m.geom_pos[bumps], again.model.geom_pos[bumps])
    assert not np.array_equal(m.geom_pos[bumps], other.model.geom_pos[bumps])
    tops = m.geom_pos[bumps, 2] + m.geom_size[bumps, 2]
    assert np.all(tops <= 0.015 + 1e-12) and np.all(tops >= 0.3 * 0.015 - 1e-12)
    x, y, hx, hy = (m.geom_pos[bumps, 0], m.geom_pos[bumps, 1], m.geom_size[bumps, 0], m.geom_size[bumps, 1])
    assert np.all((np.abs(x) > 0.4 + hx) | (np.abs(y) > 0.3 + hy))  # none under the feet at the start
    tallest = bumps[int(np.argmax(tops))]
    above = np.array([m.geom_pos[tallest, 0], m.geom_pos[tallest, 1], 0.5])
    assert robot.ground_height_m(above) == pytest.approx(tops.max())  # the ground is the bump's top
    flat = MujocoRobot(sim_config("rough", 5, BASE | {"sim.bump_height_m": 0.0}))
    assert flat.ground_height_m(above) == pytest.approx(0.0)  # zero height buries them


def test_the_slopes_obstacles_stay_where_its_scene_puts_them():
    """Only the rough terrain's bumps are laid out from the seed; the slope's boards and bumps are its own."""
    robot = MujocoRobot(sim_config("slope", 5, BASE))
    plain = load_scene(None, "slope").model
    assert robot.world_slot._bumps == []
    for name in ("bump_1", "bump_2", "board_1", "ramp"):
        assert np.array_equal(robot.model.geom(name).pos, plain.geom(name).pos), name
        assert np.array_equal(robot.model.geom(name).size, plain.geom(name).size), name


def run_cli(*args):
    return subprocess.run([*A1STUDIO, *args], capture_output=True, text=True, timeout=300)


def test_world_and_randomize_flags_reach_the_simulation(tmp_path):
    """--world NAME and --world PATH of the same values give the same run; another world another run;
    --randomize SEED repeats exactly and reports what it drew."""
    copy = tmp_path / "my_world.toml"
    copy.write_text((WORLDS_DIR / "ideal.toml").read_text())
    common = ["scenario", "--gait", "walk", "--vx", "0.1", "--duration", "1.5", "--json"]
    timing = ("tick_us_p50", "tick_us_p99", "real_time_factor", "world")
    results = {}
    for label, extra in (
        ("ideal", ["--world", "ideal"]),
        ("path", ["--world", str(copy)]),
        ("realistic", ["--world", "realistic"]),
        ("random", ["--randomize", "3"]),
        ("random again", ["--randomize", "3"]),
    ):
        p = run_cli(*common, *extra)
        assert p.returncode == 0, p.stderr
        result = json.loads(p.stdout)
        results[label] = {k: v for k, v in result.items() if k not in timing}
    assert results["ideal"] == results["path"]
    assert results["realistic"]["z_err_rms_m"] != results["ideal"]["z_err_rms_m"]
    assert results["random"] == results["random again"]
    assert results["random"]["terrain"] == "rough" and results["random"]["random_world"]["seed"] == 3


@pytest.mark.parametrize(
    "command",
    [
        ["scenario", "--duration", "0.5"],
        ["serve"],
        ["reproduce", "--quick"],
        ["bridge", "--sim"],
        ["robustness", "--worlds", "1"],
    ],
)
def test_every_simulating_command_refuses_an_unknown_world_in_one_line(command):
    p = run_cli(*command, "--world", "moon")
    assert p.returncode == 2
    lines = [line for line in p.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "--world" in lines[0] and "moon" in lines[0], p.stderr
