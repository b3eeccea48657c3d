"""The replay page without a browser: two recordings overlaid (A/B) in the studio's plots, B against A's time."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from a1studio.processes import free_port
from a1studio.record.recorder import RecordConfig
from a1studio.scenarios import Scenario, run_scenario
from a1studio.sim_extras import Push
from a1studio.ui.plots import WINDOW_S
from a1studio.ui.replay import Replay, ReplayData, replay_model


def test_replay_overlays_b_dashed_against_a_in_every_plot(tmp_path):
    """Standing with 6 kg, baseline: K_P,z = 60 (B) sags less than the preset's gain (A); two pushes."""
    a_path, b_path = tmp_path / "a.mcap", tmp_path / "b.mcap"
    pushes = [Push((0.0, 30.0, 0.0), 0.5, 0.1), Push((0.0, -30.0, 0.0), 1.5, 0.1)]
    base = Scenario(gait="stand", payload_kg=6.0, duration_s=3.0, pushes=pushes)
    run_scenario(base, record=RecordConfig(a_path))
    run_scenario(replace(base, overrides={"pd.kp_z": 60.0}), record=RecordConfig(b_path))
    a, b = ReplayData.load(a_path), ReplayData.load(b_path)
    # Shown at 100 Hz on round times, with every event of the file.
    assert np.allclose(a.t_s, 0.01 * np.arange(1, 301)) and np.allclose(b.t_s, a.t_s)
    assert [p for _, p in a.pushes] == pushes and [p.mass_kg for _, p in a.payloads] == [0.0, 6.0]
    replay = Replay(a, replay_model(a.recording, tmp_path), b, port=free_port())
    try:
        replay.seek(2.5)
        for plot in replay.plots:
            n = len(plot.columns)
            data, series = plot.handle.data, plot.handle.series
            assert len(data) == len(series) == 1 + 2 * n
            assert all(s["label"].startswith("A ") and not s.get("dash") for s in series[1 : 1 + n])
            assert all(s["label"].startswith("B ") and s.get("dash") for s in series[1 + n :])
            # x: seconds before the last sample shown (at most one sample before 2.5 s), from exactly -10 s
            # (held back from the first sample, 0.01 s, since the run is younger than the window).
            assert data[0][0] == -WINDOW_S and data[0][-1] == 0.0 and np.all(np.diff(data[0]) > 0)
            times = data[0][1:] - data[0][1] + 0.01
            assert abs(times[-1] - 2.5) < 0.011
            for i, column in enumerate(plot.columns):
                for k, ours in ((0, a), (1, b)):
                    shown = data[1 + k * n + i]
                    expected = np.interp(times, ours.t_s, ours.plot_columns[column])
                    assert shown[0] == expected[0]
                    np.testing.assert_allclose(shown[1:], expected, rtol=0, atol=1e-12)
        height = next(p for p in replay.plots if p.spec.title.startswith("Height"))
        actual = height.columns.index("height_m")
        sag_a, sag_b = (height.handle.data[1 + k * len(height.columns) + actual][-1] for k in (0, 1))
        assert sag_b - sag_a > 0.01  # the stiffer height gain holds the trunk higher
    finally:
        replay.close()
