"""The live plots' window (`ui.plots`): its x extent against the closed form, and the Plots panel's window
length, pause and CSV of the shown window in a running studio driven over its websocket."""

from __future__ import annotations

import time

import numpy as np
from studio_fixture import running_studio, wait_until

from a1studio.ui.headless import HeadlessClient
from a1studio.ui.plots import WINDOW_S, window_data


def test_a_young_run_is_held_back_to_the_window_start_and_an_old_one_is_cut_there():
    times = np.arange(0.0, 5.01, 0.5)  # 5 s of data in a 10 s window
    x, y = window_data(times, [2.0 * times])
    np.testing.assert_allclose(x, np.concatenate(([-10.0], times - 5.0)))
    np.testing.assert_allclose(y, np.concatenate(([0.0], 2.0 * times)))  # the first value held back
    times = np.arange(0.0, 30.01, 0.5)  # 30 s of data
    x, y = window_data(times, [times], window_s=20.0)
    assert x[0] == -20.0 and x[-1] == 0.0 and len(x) == 41 and y[0] == 10.0
    x, _ = window_data(times, [times], window_s=WINDOW_S)
    assert x[0] == -WINDOW_S and np.all(np.diff(x) > 0)


def test_the_window_length_pause_and_csv_of_the_plots_panel():
    with running_studio() as studio:
        plots = studio.plots
        assert plots is not None
        client = HeadlessClient(studio.url)
        try:
            client.send_gui_value("Plot window [s]", 3.0)
            wait_until(lambda: plots.window_s == 3.0, what="the new window")
            height = next(p for p in plots.plots if p.spec.title.startswith("Height"))
            wait_until(lambda: height.handle.data[0][0] == -3.0, what="the charts on the 3 s window")
            wait_until(lambda: studio.session.stats().sim_time_s > 3.5, timeout_s=60.0, what="3.5 s of telemetry")
            rows = plots.window_rows()
            span = rows[-1, 0] - rows[0, 0]
            assert abs(span - 3.0) < 0.011 and np.all(np.diff(rows[:, 0]) > 0)
            lines = plots.csv().splitlines()
            assert lines[0].startswith("t_s,eta_x,") and "height_m" in lines[0] and len(lines) == len(rows) + 1
            assert abs(float(lines[-1].split(",")[0]) - rows[-1, 0]) < 1e-6

            client.send_gui_value("Pause plots", True)
            wait_until(lambda: plots.paused, what="the pause")
            time.sleep(0.3)  # the last redraw before the pause has been sent
            shown, csv = height.handle.data[1].copy(), plots.csv()
            time.sleep(1.0)
            assert studio.session.stats().sim_time_s > rows[-1, 0] + 0.5  # the robot ran on
            np.testing.assert_array_equal(height.handle.data[1], shown)  # the plot held still
            assert plots.csv() == csv  # and so does what a download writes
            client.send_gui_value("Pause plots", False)
            wait_until(lambda: not np.array_equal(height.handle.data[1], shown), what="the plots to run again")
        finally:
            client.close()
