"""The parameter registry and preset validation."""

import pytest

from a1studio.params import REGISTRY, ParamError, ParamStore, defaults, load_preset, save_preset, spec


def write(tmp_path, text, name="bad.toml"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_paper_preset_is_valid_and_has_the_paper_gains():
    values = load_preset("iros2021")
    assert values["pd.kp_z"] == 50.0 and values["pd.kd_roll"] == 50.0
    assert values["qp.s_roll"] == 50.0 and values["l1.gamma_pitch"] == 5000.0
    assert values["l1.omega_n_radps"] == 400.0 and values["l1.zeta"] == 0.7


def test_unknown_key_is_named(tmp_path):
    with pytest.raises(ParamError, match="unknown parameter 'pd.kp_w'"):
        load_preset(write(tmp_path, "[pd]\nkp_w = 3.0\n"))


def test_wrong_type_is_named(tmp_path):
    with pytest.raises(ParamError, match=r"pd.kp_z: expected a number in \[1, 500\]"):
        load_preset(write(tmp_path, '[pd]\nkp_z = "fifty"\n'))
    with pytest.raises(ParamError, match="l1.adaptive: expected true or false"):
        load_preset(write(tmp_path, "[l1]\nadaptive = 1\n"))


def test_out_of_range_names_key_and_range(tmp_path):
    with pytest.raises(ParamError, match=r"qp.mu: 3 is outside the allowed range \[0.1, 1.5\]"):
        load_preset(write(tmp_path, "[qp]\nmu = 3.0\n"))


def test_broken_toml_and_operator_commands_are_rejected(tmp_path):
    with pytest.raises(ParamError, match="not valid TOML"):
        load_preset(write(tmp_path, "[pd\nkp_z = 1\n"))
    with pytest.raises(ParamError, match="operator command"):
        load_preset(write(tmp_path, "[command]\nvx_mps = 0.2\n"))


def test_save_and_load_round_trip(tmp_path):
    values = defaults() | {"pd.kp_z": 61.0, "l1.adaptive": True}
    path = save_preset("mine", values, directory=tmp_path, description="test")
    loaded = load_preset(str(path))
    assert loaded["pd.kp_z"] == 61.0 and loaded["l1.adaptive"] is True
    assert "command.vx_mps" not in loaded
    with pytest.raises(ParamError, match="already exists"):
        save_preset("mine", values, directory=tmp_path)
    with pytest.raises(ParamError, match="preset name"):
        save_preset("../evil", values, directory=tmp_path)


def test_store_clamps_live_input_and_counts_versions():
    store = ParamStore()
    version = store.version
    value, clamped = store.set("pd.kp_z", 1e6)
    assert value == spec("pd.kp_z").hi and clamped
    assert store.version == version + 1
    _, changed = store.snapshot_if_changed(version)
    assert changed is not None and changed["pd.kp_z"] == 500.0
    assert store.differences(defaults()) == {"pd.kp_z": (50.0, 500.0)}
    with pytest.raises(ParamError):
        store.set("pd.kp_z", float("nan"))


def test_every_parameter_has_a_consistent_definition():
    for s in REGISTRY:
        assert s.check(s.default) == s.default, s.name
        if s.kind == "float":
            assert s.lo < s.hi and s.label, s.name


def test_a_count_takes_only_whole_numbers_and_clamps_to_the_nearest():
    """sim.latency_ticks counts ticks: 19.6 is refused where it is checked (not later, inside the world), and
    a page clamp rounds it."""
    latency = spec("sim.latency_ticks")
    assert latency.check(3) == 3.0
    with pytest.raises(ParamError, match="sim.latency_ticks: expected a whole number"):
        latency.check(19.6049)
    assert latency.clamp(19.6049) == 20.0 and latency.clamp(25.0) == 20.0
    assert spec("pd.kp_z").clamp(60.4) == 60.4
