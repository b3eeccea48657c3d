"""Batteries: the shipped files, their runs and held-out sets, and one-line errors for bad files."""

import pytest
from tune_fixtures import tiny_battery

from a1studio.tune.battery import BatteryError, battery_names, load_battery


def test_the_shipped_batteries_load_and_trot_loaded_is_the_issues_list():
    assert {"trot-loaded", "stand-heavy", "walk-all-directions"} <= set(battery_names())
    battery = load_battery("trot-loaded")
    cases = {
        (s.scenario.gait, s.scenario.vx_mps, s.scenario.payload_kg, len(s.scenario.pushes)) for s in battery.scenarios
    }
    assert {("trot", v, kg, 0) for v in (0.3, 0.5) for kg in (0.0, 3.0, 6.0)} | {("trot", 0.3, 0.0, 1)} == cases
    push = next(s for s in battery.scenarios if s.scenario.pushes).scenario.pushes[0]
    assert abs(push.force_n[1]) == 60.0 and 0 < push.start_s < push.start_s + push.duration_s < 4.0
    assert battery.world == "realistic" and battery.preset == "iros2021" and battery.seeds
    for name in battery_names():
        b = load_battery(name)
        assert b.heldout and b.heldout_seeds and not set(b.seeds) & set(b.heldout_seeds)


def test_every_scenario_runs_in_its_seeds_and_the_held_out_set_shares_no_run():
    battery = load_battery("trot-loaded")
    runs, heldout = battery.runs(), battery.heldout_runs()
    assert [(r.name, r.seed) for r in runs] == [(s.name, seed) for s in battery.scenarios for seed in s.seeds]
    assert len({r.seed for r in runs}) == len(runs) == 10 and battery.runs_of_first(2) == 4  # worlds of their own
    assert all(
        r.scenario.randomize == r.seed and r.scenario.world == "realistic" and r.scenario.preset == "iros2021"
        for r in runs + heldout
    )
    assert not {(r.name, r.seed) for r in runs} & {(r.name, r.seed) for r in heldout}
    assert {r.name for r in heldout} == {s.name for s in battery.scenarios + battery.heldout}


def test_a_scenario_without_seeds_runs_in_every_seed_of_the_battery(tmp_path):
    path = tiny_battery(tmp_path)
    path.write_text(
        path.read_text()
        .replace("seeds = [1]", "seeds = [1, 2]", 1)
        .replace("payload_kg = 3.0", "payload_kg = 3.0\nseeds = [5]")
    )
    battery = load_battery(str(path))
    assert [(r.name, r.seed) for r in battery.runs()] == [("stand 6 kg", 1), ("stand 6 kg", 2), ("stand 3 kg", 5)]
    assert battery.runs_of_first(1) == 2 and battery.runs_of_first(2) == 3
    path.write_text(path.read_text().replace("seeds = [5]", "seeds = [7]"))
    with pytest.raises(BatteryError, match=r"heldout_seeds must not repeat seeds the study runs \(\[7\]\)"):
        load_battery(str(path))


def test_tuned_values_go_under_a_scenarios_own_settings(tmp_path):
    path = tiny_battery(tmp_path)
    path.write_text(path.read_text().replace("payload_kg = 3.0", 'payload_kg = 3.0\nset = { "pd.kp_z" = 70.0 }'))
    runs = load_battery(str(path)).runs()
    assert runs[0].with_values({"pd.kp_z": 40.0}).overrides == {"pd.kp_z": 40.0}
    assert runs[1].with_values({"pd.kp_z": 40.0, "pd.kd_z": 9.0}).overrides == {"pd.kp_z": 70.0, "pd.kd_z": 9.0}


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda t: t.split("[[scenario]]")[0], "the battery is empty (no [[scenario]])"),
        (lambda t: t.replace("seeds = [1]", "seeds = []"), "the battery is empty (no seeds)"),
        (lambda t: t.replace("payload_kg = 6.0", "payload_kgs = 6.0"), "unknown key(s) payload_kgs"),
        (lambda t: t.replace('preset = "iros2021"', 'preset = "nope"'), "preset 'nope' not found"),
        (lambda t: t.replace("heldout_seeds = [7]", "heldout_seeds = [1]"), "heldout_seeds must not repeat seeds"),
        (lambda t: t.replace("duration_s = 1.3", "duration_s = 0.5"), "duration_s must be longer than"),
        (lambda t: t.replace('name = "stand 3 kg"', 'name = "stand 3 kg"\ngait = "hop"'), "gait must be one of"),
        (
            lambda t: t.replace('name = "stand 3 kg"', 'name = "stand 3 kg"\nset = { "pd.kp_z" = -1.0 }'),
            "pd.kp_z: -1 is outside",
        ),
        (lambda t: t + '\n[[scenario]]\nname = "stand 6 kg"\n', "scenario names must be unique"),
        (lambda t: t + "\n[costs]\n", "unknown table(s) costs"),
        (lambda t: t + "\n[cost]\nfall = 0.0\n", "fall: expected a number > 0"),
        (lambda t: t + "\n[cost]\ntorque_weight = -1.0\n", "torque_weight: expected a number >= 0"),
        (lambda t: t.replace("payload_kg = 4.0", "push = [{ force_n = [1.0, 2.0] }]"), "push force_n must be"),
        (lambda t: t + "[[", "not valid TOML"),
    ],
)
def test_a_bad_battery_is_one_line_naming_the_file_and_the_problem(tmp_path, edit, message):
    path = tiny_battery(tmp_path)
    path.write_text(edit(path.read_text()))
    with pytest.raises(BatteryError) as err:
        load_battery(str(path))
    assert message in str(err.value) and str(err.value).startswith("battery tiny.toml: ")
    assert "\n" not in str(err.value)


def test_an_unknown_battery_names_the_known_ones():
    with pytest.raises(BatteryError, match="battery 'nope' not found .*trot-loaded"):
        load_battery("nope")
