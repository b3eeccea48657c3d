"""Foot calibration: the file, counts -> newtons, and the statics that give each foot its share."""

from __future__ import annotations

import numpy as np
import pytest

from a1studio.control.kinematics import leg_kinematics
from a1studio.control.model_facts import default_facts
from a1studio.link.calibrate import static_foot_loads_n
from a1studio.link.feet import (
    CalibrationError,
    FootCalibration,
    load_calibration,
    save_calibration,
    scale_from_samples,
    zero_from_samples,
)
from a1studio.robot import GRAVITY_MPS2, STAND_Q_RAD

LEVEL = np.array([1.0, 0.0, 0.0, 0.0])
GEOMETRY = default_facts().leg_geometry


def test_file_round_trip_and_newtons(tmp_path):
    calibration = FootCalibration((10.0, -5.0, 0.0, 2.5), (0.5, 1.0, 2.0, 0.25), "dog-7", {"zero_samples": 500})
    loaded = load_calibration(save_calibration(calibration, tmp_path / "dog.toml"))
    assert loaded == calibration and loaded.complete
    np.testing.assert_allclose(loaded.newtons([30, -5, -3, 102.5]), [10.0, 0.0, 0.0, 25.0])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("robot = 'x'\n", "no \\[feet\\] table"),
        ("[feet]\nzero_counts = [1, 2, 3]\n", "zero_counts: expected 4 finite numbers"),
        ("[feet]\nzero_counts = [1, 2, 3, 'a']\n", "zero_counts: expected 4 finite numbers"),
        ("[feet]\nzero_counts = [1, 2, 3, 4]\nnewton_per_count = [1, 1, 0, 1]\n", "newton_per_count: expected scales"),
        ("[feet]\nzero_counts = [1, 2, 3, 4]\nnewton_per_count = [1, 1, 1, nan]\n", "4 finite numbers"),
        ("[feet]\nzero_counts = [1, 2, 3, 4]\nscale = 2\n", "unknown key"),
        ("[feet\n", "not valid TOML"),
    ],
)
def test_bad_files_name_the_problem(tmp_path, text, message):
    path = tmp_path / "feet.toml"
    path.write_text(text)
    with pytest.raises(CalibrationError, match=message):
        load_calibration(path)


def test_a_missing_file_is_a_calibration_error(tmp_path):
    with pytest.raises(CalibrationError, match="cannot read"):
        load_calibration(tmp_path / "nope.toml")


def test_zero_only_is_not_yet_newtons():
    zeroed = zero_from_samples(np.array([[10, 20, 30, 40], [12, 22, 28, 40]]), "dog")
    assert zeroed.zero_counts == (11.0, 21.0, 29.0, 40.0) and not zeroed.complete
    with pytest.raises(CalibrationError, match="no scale yet"):
        zeroed.newtons([0, 0, 0, 0])


def test_a_level_symmetric_stance_shares_the_weight_equally():
    q = STAND_Q_RAD.copy()
    feet, _ = leg_kinematics(q, GEOMETRY)
    centre = feet.mean(axis=0)  # COM right above the middle of the four feet
    shares = static_foot_loads_n(q, LEVEL, 12.0, centre, GEOMETRY)
    np.testing.assert_allclose(shares, np.full(4, 12.0 * GRAVITY_MPS2 / 4), rtol=1e-9)


def test_a_com_shifted_forward_loads_the_front_feet_by_the_lever_rule():
    q = STAND_Q_RAD.copy()
    feet, _ = leg_kinematics(q, GEOMETRY)
    centre = feet.mean(axis=0)
    a = (feet[0, 0] - feet[2, 0]) / 2  # half the distance front to rear feet
    d = 0.03
    shares = static_foot_loads_n(q, LEVEL, 12.0, centre + [d, 0.0, 0.0], GEOMETRY)
    weight = 12.0 * GRAVITY_MPS2
    # F_front (a - d) = F_rear (a + d)
    np.testing.assert_allclose(shares[[0, 1]], weight * (a + d) / (4 * a), rtol=1e-9)
    np.testing.assert_allclose(shares[[2, 3]], weight * (a - d) / (4 * a), rtol=1e-9)
    lever = feet - (centre + [d, 0, 0])
    assert shares.sum() == pytest.approx(weight)
    assert abs(shares @ lever[:, 0]) < 1e-9 and abs(shares @ lever[:, 1]) < 1e-9


def test_scale_reads_each_share_back():
    zeroed = FootCalibration((100.0, 0.0, -20.0, 5.0))
    shares = np.array([30.0, 31.0, 29.0, 32.0])
    counts_per_n = np.array([2.0, 2.5, 1.5, 3.0])
    raw = np.array(zeroed.zero_counts) + counts_per_n * shares
    calibration = scale_from_samples(zeroed, np.vstack([raw, raw]), shares, 12.45)
    np.testing.assert_allclose(calibration.newtons(raw), shares)
    assert calibration.provenance["scale_mass_kg"] == 12.45


def test_a_foot_in_the_air_cannot_be_scaled():
    zeroed = FootCalibration((100.0, 0.0, 0.0, 0.0))
    with pytest.raises(CalibrationError, match="foot FR reads 1.0 counts above its zero"):
        scale_from_samples(zeroed, np.array([[101.0, 80.0, 80.0, 80.0]]), np.full(4, 30.0), 12.45)
