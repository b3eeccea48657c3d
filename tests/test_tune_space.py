"""Search spaces from the registry: names by key or in full, windows around the start, log scales, refusals."""

import pytest

from a1studio.params import SPECS, ParamError, defaults, load_preset
from a1studio.tune.space import resolve_name, search_space

START = defaults() | load_preset("iros2021")


def test_names_by_key_or_in_full_and_windows_around_the_start():
    space = search_space("trot.kp_roll, pd.kd_z,gamma_z", START, span=4.0)
    assert [d.name for d in space] == ["trot.kp_roll", "pd.kd_z", "l1.gamma_z"]
    kp_roll, kd_z, gamma_z = space
    assert (kp_roll.lo, kp_roll.hi, kp_roll.log) == (250.0 / 4, SPECS["trot.kp_roll"].hi, True)  # cut at 500
    assert (kd_z.lo, kd_z.hi) == (10.0 / 4, 40.0)
    assert (gamma_z.lo, gamma_z.hi) == (5000.0 / 4, SPECS["l1.gamma_z"].hi)  # cut to the registry's range
    assert all(d.contains(float(START[d.name])) for d in space)


def test_a_start_of_zero_searches_the_registry_range_linearly_and_a_given_range_is_used():
    (stance_kd,) = search_space("stance_kd_nms_per_rad", START)
    s = SPECS["swing.stance_kd_nms_per_rad"]
    assert (stance_kd.lo, stance_kd.hi, stance_kd.log) == (s.lo, s.hi, False)
    (kp_z,) = search_space("kp_z=20:90", START)
    assert (kp_z.lo, kp_z.hi, kp_z.log) == (20.0, 90.0, True)
    assert "[20, 90] 1/s^2 (log)" in kp_z.describe()


@pytest.mark.parametrize(
    "text, message",
    [
        ("kp_zz", "unknown parameter 'kp_zz' (not in the registry"),
        ("pd.kp_w", "unknown parameter 'pd.kp_w'"),
        ("sim.foot_friction", "is not a controller parameter"),
        ("foot_friction", "is not a controller parameter"),
        ("payload.mass_kg", "is not a controller parameter"),
        ("adaptive", "is a bool, only numbers can be tuned"),
        ("kp_z,pd.kp_z", "named twice"),
        ("kp_z=90:20", "must lie within"),
        ("kp_z=0:20", "must lie within"),
        ("kp_z=60:90", "must contain the starting value 50"),
        ("kp_z=a:b", "expected a range LO:HI"),
        (" , ", "no parameters named"),
    ],
)
def test_bad_parameters_are_refused_with_the_reason(text, message):
    with pytest.raises(ParamError) as err:
        search_space(text, START)
    assert message in str(err.value)


def test_a_key_is_the_one_tunable_parameter_with_it_and_ambiguous_between_two():
    assert resolve_name("mass_kg").name == "model.mass_kg"  # payload.mass_kg is the world's, not the controller's
    with pytest.raises(ParamError, match="'kp_roll' is ambiguous: pd.kp_roll, trot.kp_roll"):
        resolve_name("kp_roll")  # the walk's and the trot's
    assert resolve_name("trot.kp_roll").name == "trot.kp_roll"
