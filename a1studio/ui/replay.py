"""`a1studio replay FILE [--compare FILE]`: a recording in the browser, on a timeline.

A small Viser app of its own (it does not run a session): the robot is
drawn by the studio's scene (`ui.scene.StudioScene`: pose, payload, push
arrow, ground reaction forces, desired frame, footholds) from the recorded
frames, and the studio's plots (`ui.plots.PLOTS`) are filled from the file
over a 10 s window ending at the timeline's time. The Timeline panel has
the time slider (scrub), Play / Pause, the speed (1/4x to 4x) and the
overlays. With `--compare`, a second recording (B) is drawn dashed in every
plot against the same time (A/B). The file is read at up to `DISPLAY_HZ`
rows per second (the rows on multiples of that period: 0.01 s, 0.02 s, ...,
so the timeline stops on round times), with every event.

Times are the recording's log times (the session's clock, from its first
tick); the robot's model comes from the recorded path when its SHA-256
matches, else from the copy attached to the file.
"""

from __future__ import annotations

import math
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import viser
from viser.uplot import Series

from a1studio.record.reader import Recording, read_recording
from a1studio.record.resim import recorded_model
from a1studio.session_views import Frame
from a1studio.sim.model_loader import load_scene
from a1studio.sim_extras import Payload, Push
from a1studio.telemetry import AXES6
from a1studio.ui.plots import COLORS, PLOTS, POINTS, WINDOW_S, X_LABEL, PlotSpec, plot_scales, window_data
from a1studio.ui.scene import CAMERA_OFFSET_M, StudioScene

DISPLAY_HZ = 100.0
SPEEDS = {"¼×": 0.25, "½×": 0.5, "1×": 1.0, "2×": 2.0, "4×": 4.0}
TOPICS = (
    "/loop",
    "/command",
    "/trunk/pose",
    "/trunk/state",
    "/joints/state",
    "/feet",
    "/controller/l1",
    "/controller/qp",
    "/events/push",
    "/events/payload",
)
# telemetry column prefix (a1studio.telemetry) -> the recorded one and its units (linear, angular)
SIX = {
    "eta_": ("e_", "m", "rad"),
    "eta_d_": ("de_", "mps", "radps"),
    "eta_hat_": ("e_hat_", "m", "rad"),
    "theta_hat_": ("theta_hat_", "mps2", "radps2"),
    "u2_": ("u2_", "mps2", "radps2"),
}


def _recorded_name(prefix: str, axis: str) -> str:
    recorded, linear, angular = SIX[prefix]
    return f"{recorded}{axis}_{linear if axis in ('x', 'y', 'z') else angular}"


@dataclass
class ReplayData:
    """One recording at display rate: times [s], the scene's frames' inputs and the plots' columns."""

    recording: Recording
    t_s: np.ndarray
    sim_time_s: np.ndarray
    qpos: np.ndarray  # (n, 19)
    forces_n: np.ndarray  # (n, 12)
    contact: np.ndarray  # (n, 4)
    desired_pos_m: np.ndarray  # (n, 3)
    desired_yaw_rad: np.ndarray
    footholds_m: np.ndarray  # (n, 4, 3)
    plot_columns: dict[str, np.ndarray]  # by telemetry column name (a1studio.telemetry)
    pushes: list[tuple[float, Push]]  # (time [s], push)
    payloads: list[tuple[float, Payload]]

    @classmethod
    def load(cls, path: Path) -> ReplayData:
        """Read `path` at up to DISPLAY_HZ rows per second (RecordingError for a broken file)."""
        probe = read_recording(path, ())
        period = probe.dt_s * int(probe.header.get("record_every", 1))
        stride = max(1, int(round(1.0 / (DISPLAY_HZ * period))))  # recorded rows per displayed row
        rec = read_recording(path, TOPICS, every_ns=int(round(stride * period * 1e9)))
        if not rec.messages.get("/trunk/pose"):
            raise ValueError(f"{path}: no /trunk/pose messages to replay")
        pose, joints, qp, feet = (rec.table(t) for t in ("/trunk/pose", "/joints/state", "/controller/qp", "/feet"))
        state, l1, command, loop = (rec.table(t) for t in ("/trunk/state", "/controller/l1", "/command", "/loop"))
        n = min(len(pose), len(joints), len(qp), len(feet), len(state), len(l1), len(command), len(loop))

        def cols(table, names) -> np.ndarray:
            return np.column_stack([np.asarray(table[c], float)[:n] for c in names])

        from a1studio.record.channels import CAPTURE_FIELDS

        by = dict(CAPTURE_FIELDS)
        qpos = np.hstack([cols(pose, by["true_pos"] + by["true_quat"]), cols(joints, by["q"])])
        quat = qpos[:, 3:7]
        plots = {prefix + a: np.asarray(l1[_recorded_name(prefix, a)], float)[:n] for prefix in SIX for a in AXES6}
        w, x, y, z = quat.T
        yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
        vel = cols(state, ("est_vel_x_mps", "est_vel_y_mps"))
        plots |= {
            "height_des_m": np.asarray(state["desired_height_m"], float)[:n],
            "height_m": np.asarray(state["est_height_m"], float)[:n],
            "pitch_des_rad": np.zeros(n),
            "pitch_rad": np.arcsin(np.clip(2 * (w * y - z * x), -1, 1)),
            "vx_cmd_mps": np.asarray(command["cmd_vx_mps"], float)[:n],
            "vx_mps": np.cos(yaw) * vel[:, 0] + np.sin(yaw) * vel[:, 1],
        }
        plots |= {f"fz_{leg}_n": np.asarray(qp[f"grf_{leg}_z_n"], float)[:n] for leg in ("FR", "FL", "RR", "RL")}
        pushes = [
            (
                e["t_s"],
                Push(
                    (e["force_x_n"], e["force_y_n"], e["force_z_n"]),
                    e["start_s"],
                    e["duration_s"],
                    e["point"],
                    e["wave_hz"],
                ),
            )
            for e in rec.events()
            if e["channel"] == "/events/push"
        ]
        start = rec.header["values_at_start"]
        payloads = [
            (
                -math.inf,
                Payload(
                    float(start.get("payload.mass_kg", 0.0)),
                    (
                        float(start.get("payload.offset_x_m", 0.0)),
                        float(start.get("payload.offset_y_m", 0.0)),
                        float(start.get("payload.offset_z_m", 0.0)),
                    ),
                ),
            )
        ]
        payloads += [
            (e["t_s"], Payload(e["mass_kg"], (e["offset_x_m"], e["offset_y_m"], e["offset_z_m"])))
            for e in rec.events()
            if e["channel"] == "/events/payload"
        ]
        return cls(
            rec,
            pose.log_time_s[:n],
            np.asarray(loop["sim_time_s"], float)[:n],
            qpos,
            cols(qp, by["grf"]),
            cols(feet, by["contact"]) > 0.5,
            cols(state, by["desired_pos"]),
            np.asarray(state["desired_yaw_rad"], float)[:n],
            cols(feet, by["footholds"]).reshape(n, 4, 3),
            plots,
            pushes,
            payloads,
        )

    def index_at(self, t_s: float) -> int:
        """The last row at or before `t_s`."""
        return int(np.clip(np.searchsorted(self.t_s, t_s + 1e-9, side="right") - 1, 0, len(self.t_s) - 1))

    def frame(self, i: int) -> Frame:
        """The scene's frame of row `i`."""
        t, sim_t = float(self.t_s[i]), float(self.sim_time_s[i])
        active = [p for at, p in self.pushes if at <= t]
        force = sum((p.force_at(sim_t) for p in active), np.zeros(3))
        payload = [p for at, p in self.payloads if at <= t][-1]
        return Frame(
            t,
            i,
            self.qpos[i],
            self.forces_n[i],
            self.contact[i],
            self.desired_pos_m[i],
            float(self.desired_yaw_rad[i]),
            force,
            active[-1].point if active else "center",
            payload,
            self.footholds_m[i],
        )


class ReplayPlot:
    """One of the studio's plots over the window ending at the timeline, A solid and B dashed."""

    def __init__(self, gui: viser.GuiApi, spec: PlotSpec, compare: bool):
        self.spec = spec
        self.columns = spec.columns[:3] if spec.six_axis else spec.columns  # six-axis plots: the linear axes
        labels = spec.labels[:3] if spec.six_axis else spec.labels
        series = [Series(label=X_LABEL)]
        series += [
            Series(label=f"A {label}" if compare else label, stroke=COLORS[i % len(COLORS)], width=1.5)
            for i, label in enumerate(labels)
        ]
        if compare:
            series += [
                Series(label=f"B {label}", stroke=COLORS[i % len(COLORS)], width=1.5, dash=(6.0, 4.0))
                for i, label in enumerate(labels)
            ]
        self.compare = compare
        self.handle = gui.add_uplot(
            data=window_data(np.zeros(1), [np.zeros(1)] * (len(series) - 1)),
            series=tuple(series),
            title=spec.title,
            scales=plot_scales(spec),
            aspect=1.8,
        )

    def update(self, a: ReplayData, b: ReplayData | None, t_s: float) -> None:
        """Redraw the window (WINDOW_S) ending at `t_s`; x is time before the last sample shown
        (`ui.plots.window_data`)."""
        lo, hi = np.searchsorted(a.t_s, [t_s - WINDOW_S, t_s + 1e-9])
        every = max((hi - lo) // POINTS, 1)
        times = a.t_s[lo:hi:every]
        if len(times) < 2:
            times = a.t_s[: min(2, len(a.t_s))]
            lo, hi, every = 0, len(times), 1
        columns = [a.plot_columns[c][lo:hi:every][: len(times)] for c in self.columns]
        if self.compare:
            for c in self.columns:
                columns.append(
                    np.interp(times, b.t_s, b.plot_columns[c], left=np.nan, right=np.nan)
                    if b is not None and len(b.t_s)
                    else np.full(len(times), np.nan)
                )
        self.handle.data = window_data(times, columns)


class Replay:
    """The replay page (see module docstring)."""

    def __init__(
        self,
        a: ReplayData,
        model: mujoco.MjModel,
        b: ReplayData | None = None,
        host: str = "127.0.0.1",
        port: int = 8080,
    ):
        self.a, self.b = a, b
        self.host = host
        self.server = viser.ViserServer(host=host, port=port, verbose=False)
        self.server.gui.configure_theme(control_width="large", show_share_button=False, dark_mode=False)
        self.scene = StudioScene(self.server, model)
        self._lock = threading.Lock()
        self.playing = False
        self.speed = 1.0
        self.t_s = float(a.t_s[0])
        self.shown_index = -1
        gui = self.server.gui
        name = a.recording.path.name + (f" vs {b.recording.path.name}" if b is not None else "")
        with gui.add_folder("Timeline", expand_by_default=True):
            gui.add_markdown(f"**{name}** · {a.recording.header.get('source')} · {a.t_s[-1] - a.t_s[0]:.2f} s")
            step = float(np.median(np.diff(a.t_s))) if len(a.t_s) > 1 else a.recording.dt_s
            self.slider = gui.add_slider(
                "Time [s]",
                min=float(a.t_s[0]),
                max=float(a.t_s[-1]),
                step=step,
                initial_value=float(a.t_s[0]),
                hint="Drag to scrub through the recording",
            )
            self.slider.on_update(lambda e: self._scrub(e))
            self.play_button = gui.add_button("Play", icon=viser.Icon.PLAYER_PLAY)
            self.play_button.on_click(lambda _e: self.set_playing(not self.playing))
            speed = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value="1×")
            speed.on_update(lambda e: setattr(self, "speed", SPEEDS[e.target.value]))
            self.readout = gui.add_markdown("")
            overlays = self.scene.overlays
            for label, attr in (
                ("Ground reaction forces", "grf"),
                ("Desired trunk frame", "desired_frame"),
                ("Footholds", "footholds"),
            ):
                box = gui.add_checkbox(label, initial_value=getattr(overlays, attr))
                box.on_update(self._overlay_toggle(attr))
        with gui.add_folder("Plots", expand_by_default=True):
            self.plots = [ReplayPlot(gui, spec, b is not None) for spec in PLOTS]
        self.show(force=True)
        trunk = self.scene.trunk_position_m()
        self.server.initial_camera.position = trunk + CAMERA_OFFSET_M
        self.server.initial_camera.look_at = trunk
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._play_loop, name="a1studio-replay", daemon=True)
        self._thread.start()

    @property
    def url(self) -> str:
        """The page's address."""
        return f"http://{self.host}:{self.server.get_port()}"

    def _overlay_toggle(self, attr: str) -> Callable[[viser.GuiEvent], None]:
        """The handler of one overlay's checkbox: show or hide it and redraw."""

        def toggle(event: viser.GuiEvent) -> None:
            setattr(self.scene.overlays, attr, bool(event.target.value))
            self.show(force=True)

        return toggle

    def _scrub(self, event: viser.GuiEvent) -> None:
        if event.client is None:  # our own assignment while playing
            return
        self.seek(float(event.target.value))

    def seek(self, t_s: float) -> None:
        """Show the recording at `t_s` (clamped to it)."""
        with self._lock:
            self.t_s = float(np.clip(t_s, self.a.t_s[0], self.a.t_s[-1]))
        self.show()

    def set_playing(self, playing: bool) -> None:
        """Play or pause (Play at the end starts over)."""
        with self._lock:
            if playing and self.t_s >= self.a.t_s[-1]:
                self.t_s = float(self.a.t_s[0])
            self.playing = playing
        self.play_button.label = "Pause" if playing else "Play"
        self.play_button.icon = viser.Icon.PLAYER_PAUSE if playing else viser.Icon.PLAYER_PLAY

    def show(self, force: bool = False) -> None:
        """Draw the scene, plots and readout at the current time."""
        i = self.a.index_at(self.t_s)
        if i == self.shown_index and not force:
            return
        self.shown_index = i
        frame = self.a.frame(i)
        self.scene.update(frame)
        for plot in self.plots:
            plot.update(self.a, self.b, float(self.a.t_s[i]))
        self.readout.content = (
            f"t = **{self.a.t_s[i]:.3f} s** (simulation clock {self.a.sim_time_s[i]:.3f} s) · "
            f"payload {frame.payload.mass_kg:.1f} kg"
        )

    def _play_loop(self) -> None:
        last = time.monotonic()
        while not self._stop.wait(1 / 30):
            now = time.monotonic()
            with self._lock:
                if self.playing:
                    self.t_s = min(self.t_s + self.speed * (now - last), float(self.a.t_s[-1]))
                    ended = self.t_s >= self.a.t_s[-1]
                else:
                    ended = False
            last = now
            if self.playing:
                self.slider.value = self.t_s  # type: ignore[misc]  # viser's setter is apart from its getter
                self.show()
                if ended:
                    self.set_playing(False)

    def close(self) -> None:
        """Stop playing and the server."""
        self._stop.set()
        self._thread.join(5.0)
        self.server.stop()


def replay_model(recording: Recording, workdir: Path) -> mujoco.MjModel:
    """The robot to draw, in the recorded terrain (models/a1.xml and flat ground when nothing was simulated)."""
    sim = recording.header.get("sim")
    if sim is None:
        return load_scene(None, "flat").model
    model_path, _ = recorded_model(recording, workdir)
    return load_scene(model_path, sim["terrain"]).model


def serve_replay(path: Path, compare: Path | None, host: str, port: int) -> int:
    """Serve the replay page until Ctrl-C."""
    a = ReplayData.load(path)
    b = ReplayData.load(compare) if compare is not None else None
    with tempfile.TemporaryDirectory(prefix="a1studio-replay-") as workdir:
        replay = Replay(a, replay_model(a.recording, Path(workdir)), b, host, port)
        try:
            print(f"A1 Studio replay of {path} on {replay.url}  (Ctrl-C to stop)", flush=True)
            threading.Event().wait()
        finally:
            replay.close()
    return 0
