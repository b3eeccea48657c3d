"""Live uPlot charts of the controller internals over a sliding window.

Each plot reads named columns of the session's telemetry ring
(`a1studio.telemetry.TELEMETRY_COLUMNS`), decimated to about `POINTS` points
over `WINDOW_S`, and is re-sent whole (uPlot takes full arrays).

The x axis is time before now, and every update spans exactly −WINDOW_S to 0
(`window_data` holds the first value back to −WINDOW_S while a run is younger
than the window).
A constant x extent is what keeps the window on the data: viser's client keeps
each chart's x range relative to its data's extent, re-deriving that ratio on
every update from the chart's current scale; when several updates land in one
frame (a loaded browser) it reads a scale that has not been applied yet, and
the ratio drifts for good (seen: the window stuck on the first 2.5 s of a 10 s
window, never showing the latest data). With a constant extent the ratio is
never re-derived. Six-axis
plots have an "axes" selector (all, linear x y z, angular roll pitch yaw)
that hides series; the η plot can show the error e, its rate ė, or the
predictor's η̂.

Signals around zero have soft y limits (`PlotSpec.soft_y`): the axis spans at
least ±soft_y, wider when the data is, so a flat zero (θ̂ under the baseline)
reads as zero on a sensible scale rather than uPlot's 0 to 100. A chart whose
series change (the axes selector) is rebuilt as a new element in the same
place: the page's chart keeps its x range relative to the previous chart's, so a
chart updated in place after a series change kept a stale time window and drew
nothing once the clock had moved past it.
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

WINDOW_S = 10.0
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


def window_data(times_s: np.ndarray, columns: Sequence[np.ndarray]) -> tuple[np.ndarray, ...]:
    """uPlot data of the window ending at the last of `times_s` [s]: x = time before that sample (samples
    before −WINDOW_S dropped), and where the data does not reach back to −WINDOW_S (the first seconds of a
    run) a point at −WINDOW_S holding each column's first value, so that x always spans exactly −WINDOW_S
    to 0 (see the module docstring; uPlot has no way to draw nothing there: a NaN breaks its y range);
    `columns` are the y values at `times_s`."""
    x = np.asarray(times_s, float) - float(times_s[-1])
    keep = x >= -WINDOW_S
    x, ys = x[keep], [np.asarray(c, float)[keep] for c in columns]
    if x[0] > -WINDOW_S:
        x, ys = np.concatenate(([-WINDOW_S], x)), [np.concatenate((y[:1], y)) for y in ys]
    return (x, *ys)


def plot_scales(spec: PlotSpec) -> dict:
    """uPlot scales of a plot: a numeric x (seconds), and the soft y limits ±`spec.soft_y` (uPlot's range
    config: mode 1 keeps the soft limit while the data lies within it, 10 % padding)."""
    scales: dict = {"x": {"time": False}}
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
        self.gui, self.spec, self.container = gui, spec, container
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
            scales=plot_scales(self.spec),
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
        old = self.handle
        with self.container:
            self.handle = self._add_chart(old.data, order=old.order)
        old.remove()

    def _set_columns(self, pattern: str) -> None:
        self.columns = tuple(pattern.format(a) for a in AXES6)

    def update(self, rows: np.ndarray, index: dict[str, int]) -> None:
        """Redraw from telemetry `rows` (decimated), with `index` mapping column names to positions."""
        self.handle.data = window_data(rows[:, 0], [rows[:, index[c]] for c in self.columns])


class Plots:
    """All plots of the Plots panel; `update` re-sends the window when telemetry moved on."""

    def __init__(self, gui: viser.GuiApi, session: Session, guard: Guard, container: AbstractContextManager):
        """`container`: the folder the plots are built in."""
        self.session = session
        self.plots = [Plot(gui, spec, guard, container) for spec in PLOTS]
        rows_in_window = int(WINDOW_S / (session.dt_s * session.config.telemetry_every_ticks))
        self._rows = rows_in_window
        self._every = max(rows_in_window // POINTS, 1)
        self._seen = -1

    def update(self) -> None:
        """Redraw every plot from the latest telemetry window."""
        telemetry = self.session.telemetry
        if telemetry.count == self._seen:
            return
        self._seen = telemetry.count
        rows = telemetry.latest(self._rows)
        rows = rows[(len(rows) - 1) % self._every :: self._every] if len(rows) else rows
        if len(rows) < 2:
            return
        for plot in self.plots:
            plot.update(rows, telemetry.index)
