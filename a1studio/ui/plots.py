"""Live uPlot charts of the controller internals over a sliding window.

Each plot reads named columns of the session's telemetry ring
(`a1studio.telemetry.TELEMETRY_COLUMNS`), decimated to about `POINTS` points
over `WINDOW_S`, and is re-sent whole (uPlot takes full arrays). Six-axis
plots have an "axes" selector (all, linear x y z, angular roll pitch yaw)
that hides series; the η plot can show the error e, its rate ė, or the
predictor's η̂.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import viser
from viser.uplot import Series

from a1studio.session import Session
from a1studio.telemetry import AXES6
from a1studio.ui.widgets import Guard

WINDOW_S = 10.0
POINTS = 200
COLORS = ("#e6194b", "#3cb44b", "#4363d8", "#f58231", "#911eb4", "#42d4f4")
AXIS_CHOICES = {"all": AXES6, "x y z": AXES6[:3], "roll pitch yaw": AXES6[3:]}
ETA_SIGNALS = {"e (pose error)": "eta_{}", "ė (rate error)": "eta_d{}", "η̂ (predictor)": "eta_hat_{}"}


@dataclass
class PlotSpec:
    """One plot: title, unit and the telemetry columns it draws."""
    title: str
    columns: tuple[str, ...]
    labels: tuple[str, ...]
    six_axis: bool = False


def _six(title: str, pattern: str) -> PlotSpec:
    return PlotSpec(title, tuple(pattern.format(a) for a in AXES6), AXES6, six_axis=True)


PLOTS = (
    _six("η: trunk error [m, rad | m/s, rad/s]", "eta_{}"),
    _six("θ̂: uncertainty estimate [m/s², rad/s²]", "theta_hat_{}"),
    _six("u₂: L1 compensation [m/s², rad/s²]", "u2_{}"),
    PlotSpec("Height [m]", ("height_des_m", "height_m"), ("desired", "actual")),
    PlotSpec("Pitch [rad]", ("pitch_des_rad", "pitch_rad"), ("desired", "actual")),
    PlotSpec("Vertical GRF [N]", ("fz_FR_n", "fz_FL_n", "fz_RR_n", "fz_RL_n"), ("FR", "FL", "RR", "RL")),
    PlotSpec("Forward speed [m/s]", ("vx_cmd_mps", "vx_mps"), ("command", "actual")),
)


class Plot:
    """One uPlot in the page, fed from the telemetry ring."""
    def __init__(self, gui: viser.GuiApi, spec: PlotSpec, guard: Guard):
        self.spec = spec
        self.columns = spec.columns
        self.shown = set(spec.labels)
        if spec.six_axis and spec.columns[0] == "eta_x":
            gui.add_dropdown("η signal", tuple(ETA_SIGNALS), hint="What the η plot shows").on_update(
                guard("η signal", lambda e: self._set_columns(ETA_SIGNALS[e.target.value])))
        if spec.six_axis:
            gui.add_dropdown(f"Axes ({spec.title.split(':')[0]})", tuple(AXIS_CHOICES)).on_update(
                guard("plot axes", lambda e: self._set_axes(AXIS_CHOICES[e.target.value])))
        self.handle = gui.add_uplot(
            data=tuple(np.zeros(2) for _ in range(len(spec.columns) + 1)),
            series=self._series(),
            title=spec.title,
            scales={"x": {"time": False}},
            aspect=1.8,
        )

    def _series(self) -> tuple[Series, ...]:
        return (Series(label="t [s]"),) + tuple(
            Series(label=label, stroke=COLORS[i % len(COLORS)], width=1.5, show=label in self.shown)
            for i, label in enumerate(self.spec.labels))

    def _set_axes(self, axes: tuple[str, ...]) -> None:
        self.shown = set(axes)
        self.handle.series = self._series()

    def _set_columns(self, pattern: str) -> None:
        self.columns = tuple(pattern.format(a) for a in AXES6)

    def update(self, rows: np.ndarray, index: dict[str, int]) -> None:
        """Redraw from telemetry `rows` (decimated), with `index` mapping column names to positions."""
        self.handle.data = (rows[:, 0],) + tuple(rows[:, index[c]] for c in self.columns)


class Plots:
    """All plots of the Plots panel; `update` re-sends the window when telemetry moved on."""

    def __init__(self, gui: viser.GuiApi, session: Session, guard: Guard):
        self.session = session
        self.plots = [Plot(gui, spec, guard) for spec in PLOTS]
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
        rows = rows[(len(rows) - 1) % self._every::self._every] if len(rows) else rows
        if len(rows) < 2:
            return
        for plot in self.plots:
            plot.update(rows, telemetry.index)
