"""Recording and replay in a real headless Chromium: a studio session's inputs land in the file at the ticks the
page sent them, and the replay page scrubs to the recorded pose."""

from __future__ import annotations

import math
import shutil
import time

import numpy as np
import pytest
from studio_fixture import wait_until
from test_ui_browser import CHROMIUM, TRUNK_POSITION_JS, click, press_until, row_of, studio_page

from a1studio.params import ParamStore, load_preset
from a1studio.processes import free_port
from a1studio.record.reader import read_recording
from a1studio.record.recorder import RecordConfig
from a1studio.record.sessions import SessionsFolder
from a1studio.scenarios import Scenario, run_scenario
from a1studio.session import Session
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.ui.app import Studio, StudioConfig
from a1studio.ui.record_panel import RecordingSettings, start_session_recording
from a1studio.ui.replay import Replay, ReplayData, replay_model

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(shutil.which(CHROMIUM) is None, reason=f"{CHROMIUM} is not installed (apt install chromium)"),
]


class ObservedSession(Session):
    """The studio's session, noting the tick at which each input from the page reached it."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.sent: list[tuple[int, str, object]] = []

    def set_param(self, name, value, source="api"):
        self.sent.append((self.tick, name, value))
        return super().set_param(name, value, source)

    def push(self, *args, **kwargs):
        self.sent.append((self.tick, "push", None))
        return super().push(*args, **kwargs)


def set_slider(page, label: str, lo: float, hi: float, target: float, current, step: float) -> None:
    """Click the slider `label` near `target`, then step it there with the arrow keys (as a person would)."""
    slider = row_of(page, label).locator(".mantine-Slider-root")
    slider.scroll_into_view_if_needed()
    box = slider.bounding_box()
    page.mouse.click(box["x"] + (target - lo) / (hi - lo) * box["width"], box["y"] + box["height"] / 2)
    thumb = row_of(page, label).get_by_role("slider")
    for _ in range(200):
        wait_until(lambda: current() is not None, what=f"{label} to answer")
        value = current()
        if abs(value - target) < step / 2:
            return
        thumb.press("ArrowRight" if value < target else "ArrowLeft")
        time.sleep(0.15)
    raise AssertionError(f"{label} did not reach {target}")


def test_a_studio_session_records_the_page_inputs_at_their_ticks(tmp_path):
    values = load_preset("iros2021")
    session = ObservedSession(MujocoRobot(SimConfig()), ParamStore(values))
    settings = RecordingSettings(SessionsFolder(tmp_path / "sessions"), every_ticks=5, header={"preset": "iros2021"})
    studio = Studio(
        session, load_scene().model, StudioConfig(port=free_port(), preset="iros2021", recording=settings), values
    )
    try:
        path = start_session_recording(session, settings)
        session.start()
        with studio_page(studio.url) as page:
            page.mouse.click(500, 300)  # the page has the focus (the 3D view)
            page.evaluate("() => document.activeElement && document.activeElement.blur()")
            # Drive with W for 3 s (a key-down every 0.25 s; the command decays once W stops), once the page
            # has registered its hotkeys.
            press_until(page, "W", lambda: session.command.vx_mps > 0.0)
            end = time.monotonic() + 3.0
            while time.monotonic() < end:
                page.keyboard.press("W")
                time.sleep(0.25)
            wait_until(lambda: any(n == "command.vx_mps" for _, n, _ in session.sent), what="W to arrive")
            click(page.get_by_label("Adaptive (L1)"))
            wait_until(lambda: session.controller.adaptive, timeout_s=30, what="the adaptive controller")
            set_slider(page, "Payload [kg]", 0.0, 15.0, 6.0, lambda: float(session.params["payload.mass_kg"]), 0.1)
            wait_until(lambda: session.sim_controls.payload.mass_kg == 6.0, timeout_s=20, what="6 kg on")
            click(page.get_by_role("button", name="Push", exact=True))
            wait_until(lambda: len(session.push_log) == 1, what="the push")
            time.sleep(0.5)
            # The Record button finishes the file; the sessions list shows it.
            click(page.get_by_role("button", name="Stop recording"))
            wait_until(lambda: session.recorder is None, timeout_s=30, what="the recording to stop")
            page.get_by_text(path.name).first.wait_for(timeout=20_000)
            # Record starts a new file, which still holds every input since the session started.
            click(page.get_by_role("button", name="Record", exact=True))
            wait_until(lambda: session.recorder is not None, timeout_s=30, what="a new recording")
            assert session.recorder is not None
            again = session.recorder.path
            time.sleep(0.3)
    finally:
        session.stop()
        studio.close()
    assert again is not None and again != path
    before = read_recording(again, ()).header["inputs_before"]
    assert any(e["kind"] == "push" for e in before)
    assert any(e["kind"] == "params" and e["data"]["values"].get("l1.adaptive") is True for e in before)

    recording = read_recording(path, None)
    sent = session.sent
    changes = [e for e in recording.events() if e["channel"] == "/events/param_change"]

    def check(name: str, value: object, source: str) -> dict:
        """The recorded change of `name` to `value` lands at most one tick after the page's input arrived."""
        event = next(e for e in changes if e["name"] == name and e["new"] == value and e["source"] == source)
        arrived = [t for t, n, v in sent if n == name and v == value]
        assert any(0 <= event["tick"] - t <= 1 for t in arrived), (name, event["tick"], arrived)
        assert abs(event["t_s"] - event["tick"] * recording.dt_s) < 1e-9
        return event

    keyboard = [e for e in changes if e["name"] == "command.vx_mps" and e["source"] == "keyboard"]
    # A key-down every 0.25 s for 3 s: the page sends a change only when the command moves (a press that lands
    # before the hold decays sends nothing), so a loaded page may send fewer than twelve; W was held twice at least.
    assert len(keyboard) >= 2, sent
    for event in keyboard:
        check("command.vx_mps", event["new"], "keyboard")
    check("command.gait", "walk", "keyboard")
    adaptive = check("l1.adaptive", True, "page")
    switched = next(e for e in recording.events() if e["channel"] == "/events/adaptive")
    assert switched["tick"] == adaptive["tick"] and switched["adaptive"] is True
    payload = check("payload.mass_kg", 6.0, "page")
    loaded = next(e for e in recording.events() if e["channel"] == "/events/payload" and e["mass_kg"] == 6.0)
    assert loaded["tick"] == payload["tick"]
    push = next(e for e in recording.events() if e["channel"] == "/events/push")
    arrived = [t for t, n, _ in sent if n == "push"]
    assert any(0 <= push["tick"] - t <= 1 for t in arrived), (push["tick"], arrived)
    # the panel's default: 60 N to the left of the trunk (turned by its yaw, a little off world y)
    assert math.hypot(push["force_x_n"], push["force_y_n"]) == pytest.approx(60.0) and push["force_y_n"] > 59.0
    # The velocity command moved in the recorded rows too (a key press is a quarter of the walk's forward
    # limit, a1studio/drive_limits.py), and says who moved it.
    command = recording.table("/command")
    assert np.max(command["cmd_vx_mps"]) > 0.05 and "keyboard" in set(command["cmd_source"])


def test_replay_scrubs_to_the_recorded_pose(tmp_path):
    path = tmp_path / "walk.mcap"
    run_scenario(
        Scenario(controller="adaptive", gait="walk", vx_mps=0.15, payload_kg=6, duration_s=6.0),
        record=RecordConfig(path),
    )
    recorded = read_recording(path, ["/trunk/pose"]).table("/trunk/pose")
    at = {round(t, 3): i for i, t in enumerate(recorded.log_time_s)}

    def pose_at(t_s: float) -> np.ndarray:
        i = at[round(t_s, 3)]
        return np.array([recorded[c][i] for c in ("true_pos_x_m", "true_pos_y_m", "true_pos_z_m")])

    data = ReplayData.load(path)
    replay = Replay(data, replay_model(data.recording, tmp_path), port=free_port())
    try:
        with studio_page(replay.url) as page:
            lo, hi = float(data.t_s[0]), float(data.t_s[-1])
            for t_s in (2.0, 5.0):
                set_slider(page, "Time [s]", lo, hi, t_s, lambda: replay.t_s, 0.001)
                page.get_by_text(f"t = {t_s:.3f} s").first.wait_for(timeout=20_000)
                expected = pose_at(t_s)
                page.wait_for_function(
                    f"() => {{ const p = ({TRUNK_POSITION_JS})(); return p && Math.abs(p[0] - {expected[0]}) "
                    f"< 1e-5 && Math.abs(p[1] - {expected[1]}) < 1e-5; }}",
                    timeout=20_000,
                )
                shown = np.array(page.evaluate(TRUNK_POSITION_JS))
                assert np.max(np.abs(shown - expected)) < 1e-5, (t_s, shown, expected)
            assert abs(replay.t_s - 5.0) < 1e-9
            # Play moves the timeline on.
            click(page.get_by_role("button", name="Play"))
            wait_until(lambda: replay.t_s > 5.2, timeout_s=20, what="playing to move the time on")
            click(page.get_by_role("button", name="Pause"))
            wait_until(lambda: not replay.playing, what="the pause")
    finally:
        replay.close()
    assert not np.allclose(pose_at(2.0), pose_at(5.0))  # the scrub moved the robot
