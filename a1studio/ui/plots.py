"""Live uPlot charts of the controller internals over a sliding window.

Each plot reads named columns of the session's telemetry ring
(`a1studio.telemetry.TELEMETRY_COLUMNS`), decimated to about `POINTS` points
over the window (`WINDOW_S` at start, 2 to 60 s on the `Plot window`
slider), and is re-sent whole (uPlot takes full arrays). `Pause plots`
holds them still; `Download the window (CSV)` sends the shown window's rows
at the telemetry rate (200 Hz), every plotted column, to that browser.

The x axis is time before now: every update spans exactly −window to 0
(`window_data` holds the first value back to −window while a run is younger
than the window), and the chart's x range is fixed there (`plot_scales`).
Both keep the window on the data. Viser's client otherwise keeps each
chart's x range relative to its data's extent, re-deriving that ratio on
every update from the chart's current scale; when several updates land in
one frame (a loaded browser) it reads a scale not yet applied, and the ratio
drifts for good (seen: the window stuck on the first 2.5 s of a 10 s window,
never showing the latest data); and with a constant extent alone, a chart
whose first scale was lost (seen once: x range null) never got one. A fixed
x range is set when the chart is made and left alone after. Six-axis plots
have an "axes" selector (all, linear x y z, angular roll pitch yaw) that
hides series; the η plot can show the error e, its rate ė, or the
predictor's η̂.

Signals around zero have soft y limits (`PlotSpec.soft_y`): the axis spans at
least ±soft_y, wider when the data is, so a flat zero (θ̂ under the baseline)
reads as zero on a sensible scale rather than uPlot's 0 to 100. A chart whose
series or window change is rebuilt as a new element in the same place (a
chart updated in place after a series change kept a stale time window).
"""

from __future__ import annotations

from collections.abc import Sequence
from contextlib import AbstractContextManager
from dataclasses import dataclass

import numpy as np
import viser
from viser.uplot import Series

from a1studio.session import Session
from a1studio.telemetry import AXES6
from a1studio.ui.widgets import Guard

WINDOW_S = 10.0  # the plots' window at start [s]
WINDOW_RANGE_S = (2.0, 60.0)  # what the Window slider offers [s]
X_LABEL = "t − now [s]"
POINTS = 200
COLORS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4")
AXIS_CHOICES = {"all": AXES6, "x y z": AXES6[:3], "roll pitch yaw": AXES6[3:]}
ETA_SIGNALS = {"e (pose error)": "eta_{}", "ė (rate error)": "eta_d{}", "η̂ (predictor)": "eta_hat_{}"}


@dataclass
class PlotSpec:
    """One plot: title, unit and the telemetry columns it draws; `soft_y` [the plot's unit]: the y axis
    spans at least ±soft_y (None: fitted to the data)."""

    title: str
    columns: tuple[str, ...]
    labels: tuple[str, ...]
    six_axis: bool = False
    soft_y: float | None = None


def _six(title: str, pattern: str, soft_y: float) -> PlotSpec:
    return PlotSpec(title, tuple(pattern.format(a) for a in AXES6), AXES6, six_axis=True, soft_y=soft_y)


PLOTS = (
    _six("η: trunk error [m, rad | m/s, rad/s]", "eta_{}", 0.01),
    _six("θ̂: uncertainty estimate [m/s², rad/s²]", "theta_hat_{}", 0.5),
    _six("u₂: L1 compensation [m/s², rad/s²]", "u2_{}", 0.5),
    PlotSpec("Height [m]", ("height_des_m", "height_m"), ("desired", "actual")),
    PlotSpec("Pitch [rad]", ("pitch_des_rad", "pitch_rad"), ("desired", "actual"), soft_y=0.02),
    PlotSpec("Vertical GRF [N]", ("fz_FR_n", "fz_FL_n", "fz_RR_n", "fz_RL_n"), ("FR", "FL", "RR", "RL")),
    PlotSpec("Forward speed [m/s]", ("vx_cmd_mps", "vx_mps"), ("command", "actual"), soft_y=0.05),
)


def window_data(
    times_s: np.ndarray, columns: Sequence[np.ndarray], window_s: float = WINDOW_S
) -> tuple[np.ndarray, ...]:
    """uPlot data of the `window_s` [s] ending at the last of `times_s` [s]: x = time before that sample
    (samples before −window_s dropped), and where the data does not reach back to −window_s (the first seconds
    of a run) a point at −window_s holding each column's first value, so that x always spans exactly −window_s
    to 0 (see the module docstring; uPlot has no way to draw nothing there: a NaN breaks its y range);
    `columns` are the y values at `times_s`."""
    x = np.asarray(times_s, float) - float(times_s[-1])
    keep = x >= -window_s
    x, ys = x[keep], [np.asarray(c, float)[keep] for c in columns]
    if x[0] > -window_s:
        x, ys = np.concatenate(([-window_s], x)), [np.concatenate((y[:1], y)) for y in ys]
    return (x, *ys)


def plot_scales(spec: PlotSpec, window_s: float = WINDOW_S) -> dict:
    """uPlot scales of a plot: a numeric x (seconds) fixed at −`window_s` to 0 (viser's client keeps a fixed x
    range as the chart's own from its creation, and double-click returns to it), and the soft y limits
    ±`spec.soft_y` (uPlot's range config: mode 1 keeps the soft limit while the data lies within it, 10 %
    padding)."""
    scales: dict = {"x": {"time": False, "range": (-float(window_s), 0.0)}}
    if spec.soft_y is not None:
        scales["y"] = {
            "range": {
                "min": {"soft": -spec.soft_y, "mode": 1, "pad": 0.1},
                "max": {"soft": spec.soft_y, "mode": 1, "pad": 0.1},
            }
        }
    return scales


class Plot:
    """One uPlot in the page, fed from the telemetry ring; `container`: the folder it lives in (a rebuild
    puts the new chart there)."""

    def __init__(self, gui: viser.GuiApi, spec: PlotSpec, guard: Guard, container: AbstractContextManager):
        self.gui, self.spec, self.container, self.guard = gui, spec, container, guard
        self.window_s = WINDOW_S  # the x range [s] the chart is built with (`rebuild` after a change)
        self.columns = spec.columns
        self.shown = set(spec.labels)
        if spec.six_axis and spec.columns[0] == "eta_x":
            gui.add_dropdown("η signal", tuple(ETA_SIGNALS), hint="What the η plot shows").on_update(
                guard(
                    "η signal",
                    lambda e: self._set_columns(ETA_SIGNALS[e.target.value]),
                    shown=lambda: next(k for k, p in ETA_SIGNALS.items() if p.format(AXES6[0]) == self.columns[0]),
                )
            )
        self.axes_choice: viser.GuiDropdownHandle | None = None
        if spec.six_axis:
            self.axes_choice = gui.add_dropdown(f"Axes ({spec.title.split(':')[0]})", tuple(AXIS_CHOICES))
            self.axes_choice.on_update(
                guard(
                    "plot axes",
                    lambda e: self._set_axes(AXIS_CHOICES[e.target.value]),
                    shown=lambda: next(k for k, axes in AXIS_CHOICES.items() if set(axes) == self.shown),
                )
            )
        self.handle = self._add_chart(window_data(np.zeros(1), [np.zeros(1)] * len(spec.columns)))

    def _add_chart(self, data: tuple[np.ndarray, ...], order: float | None = None) -> viser.GuiUplotHandle:
        return self.gui.add_uplot(
            data=data,
            series=self._series(),
            title=self.spec.title,
            scales=plot_scales(self.spec, self.window_s),
            aspect=1.8,
            order=order,
        )

    def _series(self) -> tuple[Series, ...]:
        return (Series(label=X_LABEL),) + tuple(
            Series(label=label, stroke=COLORS[i % len(COLORS)], width=1.5, show=label in self.shown)
            for i, label in enumerate(self.spec.labels)
        )

    def _set_axes(self, axes: tuple[str, ...]) -> None:
        """Show `axes` only: a new chart in the old one's place (see module docstring)."""
        self.shown = set(axes)
        self.guard.on_page(self.rebuild)

    def rebuild(self) -> None:
        """A new chart in the old one's place (a series change, or a new x extent: see module docstring)."""
        old = self.handle
        with self.container:
            self.handle = self._add_chart(old.data, order=old.order)
        old.remove()

    def _set_columns(self, pattern: str) -> None:
        self.columns = tuple(pattern.format(a) for a in AXES6)

    def update(self, rows: np.ndarray, index: dict[str, int]) -> None:
        """Redraw the window from telemetry `rows` (decimated), with `index` mapping column names to positions."""
        self.handle.data = window_data(rows[:, 0], [rows[:, index[c]] for c in self.columns], self.window_s)


class Plots:
    """All plots of the Plots panel, with the window length, a pause and a CSV download of the shown window;
    `update` re-sends the window when telemetry moved on (and the plots are not paused)."""

    def __init__(self, gui: viser.GuiApi, session: Session, guard: Guard, container: AbstractContextManager):
        """`container`: the folder the plots are built in."""
        self.session, self.guard = session, guard
        self.row_dt_s = session.dt_s * session.config.telemetry_every_ticks  # telemetry's period [s]
        self.window_s = WINDOW_S
        self.paused = False
        self.window_slider = gui.add_slider(
            "Plot window [s]", min=WINDOW_RANGE_S[0], max=WINDOW_RANGE_S[1], step=1.0, initial_value=WINDOW_S
        )
        self.window_slider.on_update(
            guard("plot window", lambda e: self.set_window(e.target.value), shown=lambda: self.window_s)
        )
        self.pause_box = gui.add_checkbox("Pause plots", initial_value=False, hint="Hold the plots still to read them")
        self.pause_box.on_update(
            guard("pause plots", lambda e: self.set_paused(e.target.value), shown=lambda: self.paused)
        )
        gui.add_button("Download the window (CSV)", icon=viser.Icon.DOWNLOAD, hint="Every plotted column").on_click(
            guard("download plots", self._download, anyone=True)
        )
        self.plots = [Plot(gui, spec, guard, container) for spec in PLOTS]
        self._seen = -1
        self._held: np.ndarray | None = None  # the window's rows (full rate) when paused

    def set_window(self, window_s: float) -> None:
        """Show the last `window_s` [s] (within `WINDOW_RANGE_S`); the charts are rebuilt for the new extent."""
        lo, hi = WINDOW_RANGE_S
        self.window_s = min(max(float(window_s), lo), hi)

        def rebuild() -> None:
            for plot in self.plots:
                plot.window_s = self.window_s
                plot.rebuild()
            self._seen = -1

        self.guard.on_page(rebuild)

    def set_paused(self, paused: bool) -> None:
        """Hold the plots (and the rows a download writes) still, or let them run."""
        self.paused = bool(paused)
        self._held = self.window_rows() if self.paused else None
        self._seen = -1

    def window_rows(self) -> np.ndarray:
        """The shown window's telemetry rows at full rate (held while paused)."""
        if self._held is not None:
            return self._held
        return self.session.telemetry.latest(self._rows_in_window())

    def csv(self) -> str:
        """The shown window as CSV: time [s] and every plotted column, one telemetry row per line."""
        index = self.session.telemetry.index
        columns = list(dict.fromkeys(c for spec in PLOTS for c in spec.columns))
        rows = self.window_rows()
        lines = [",".join(["t_s", *columns])]
        lines += [",".join(f"{v:.9g}" for v in (row[0], *(row[index[c]] for c in columns))) for row in rows]
        return "\n".join(lines) + "\n"

    def _download(self, event: viser.GuiEvent) -> None:
        if event.client is not None:
            event.client.send_file_download("a1studio-plots.csv", self.csv().encode())

    def _rows_in_window(self) -> int:
        return int(round(self.window_s / self.row_dt_s)) + 1

    def update(self) -> None:
        """Redraw every plot from the latest telemetry window."""
        telemetry = self.session.telemetry
        if self.paused and self._seen != -1:
            return
        if telemetry.count == self._seen:
            return
        self._seen = telemetry.count
        rows_in_window = self._rows_in_window()
        every = max(rows_in_window // POINTS, 1)
        rows = self._held[::-every][::-1] if self._held is not None else telemetry.latest(rows_in_window, every)
        if len(rows) < 2:
            return
        for plot in self.plots:
            plot.update(rows, telemetry.index)
