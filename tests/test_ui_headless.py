"""The studio over its websocket, with headless clients (no browser)."""

from __future__ import annotations

import shutil
import time

import pytest
from studio_fixture import running_studio, wait_until

from a1studio.params import PRESETS_DIR, ParamStore, load_preset
from a1studio.processes import free_port
from a1studio.session import Session
from a1studio.sim.model_loader import load_scene
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig
from a1studio.ui.app import Studio, StudioConfig
from a1studio.ui.headless import HeadlessClient


@pytest.fixture
def studio(tmp_path):
    shutil.copy(PRESETS_DIR / "iros2021.toml", tmp_path / "iros2021.toml")
    (tmp_path / "broken.toml").write_text("[pd]\nkp_z = 9000.0\n")
    with running_studio(presets_dir=tmp_path) as s:
        yield s


@pytest.fixture
def client(studio):
    c = HeadlessClient(studio.url)
    try:
        yield c
    finally:
        c.close()


def test_gain_change_from_the_page_reaches_the_controller_within_5_ticks(studio, client):
    session = studio.session
    assert session.controller.config.kp[2] == 50.0
    client.send_gui_value("K_P z [1/s^2]", 77.0)
    wait_until(lambda: session.controller.config.kp[2] == 77.0, what="the new K_P z in the controller")
    assert session.param_apply_ticks <= 5
    assert session.params["pd.kp_z"] == 77.0


def test_three_clients_all_receive_pose_updates(studio):
    clients = [HeadlessClient(studio.url) for _ in range(3)]
    try:
        wait_until(lambda: studio.session.clients == 3, what="3 connected clients")
        start = [c.pose_updates() for c in clients]
        wait_until(
            lambda: all(c.pose_updates() >= s + 20 for c, s in zip(clients, start, strict=True)),
            what="pose updates on every client",
        )
        assert all(c.pose_updates("/trunk") > 0 for c in clients)
    finally:
        for c in clients:
            c.close()
    wait_until(lambda: studio.session.clients == 0, what="clients to leave")
    tick = studio.session.tick
    wait_until(lambda: studio.session.tick > tick + 50, what="the session to keep running with no browser")


def test_out_of_range_number_is_clamped_and_shown(studio, client):
    client.send_gui_value("K_P z [1/s^2]", 9999.0)
    wait_until(lambda: studio.session.params["pd.kp_z"] == 500.0, what="the clamped value")
    wait_until(lambda: studio.binder.handles["pd.kp_z"][0].value == 500.0, what="the widget to show the clamp")
    assert any("outside" in m.text for m in studio.session.messages.latest())


def test_bad_preset_shows_a_message_and_changes_nothing(studio, client):
    before = studio.session.params.snapshot()
    client.send_gui_value("Preset", "broken")
    wait_until(lambda: studio.presets.choice.value == "broken", what="the preset choice")
    client.send_gui_value("Load preset", True)
    wait_until(
        lambda: any("nothing changed" in m.text for m in studio.session.messages.latest()),
        what="the bad-preset message",
    )
    assert "9000" in studio.session.messages.latest(1)[0].text
    assert studio.session.params.snapshot() == before


def test_save_preset_validates_the_name_and_shows_differences(studio, client, user_presets):
    client.send_gui_value("K_D z [1/s]", 12.0)
    wait_until(lambda: studio.session.params["pd.kd_z"] == 12.0, what="K_D z")
    wait_until(lambda: "K_D z" in studio.presets.diff.content, what="the difference to show")
    client.send_gui_value("New preset name", "../evil")
    client.send_gui_value("Save as new preset", True)
    wait_until(lambda: any("not saved" in m.text for m in studio.session.messages.latest()), what="name refused")
    client.send_gui_value("New preset name", "stiffer_z")
    client.send_gui_value("Save as new preset", True)
    wait_until(lambda: (user_presets / "stiffer_z.toml").exists(), what="the saved preset")
    assert "kd_z = 12.0" in (user_presets / "stiffer_z.toml").read_text()
    wait_until(lambda: "Same as **stiffer_z**" in studio.presets.diff.content, what="no differences after save")


def test_a_changed_gain_goes_back_to_the_preset_value_one_at_a_time_or_all(studio, client):
    session, presets = studio.session, studio.presets
    kp_z, kd_z = float(session.params["pd.kp_z"]), float(session.params["pd.kd_z"])
    client.send_gui_value("K_P z [1/s^2]", kp_z + 15.0)
    client.send_gui_value("K_D z [1/s]", kd_z + 3.0)
    wait_until(lambda: len(presets.changed.options) == 2, what="both changed values listed")
    assert set(presets.changed.options) == {"K_P z [1/s^2] · pd.kp_z", "K_D z [1/s] · pd.kd_z"}
    client.send_gui_value("Changed value", "K_D z [1/s] · pd.kd_z")
    wait_until(lambda: presets.changed.value == "K_D z [1/s] · pd.kd_z", what="the choice")
    client.send_gui_value("Reset to preset value", True)
    wait_until(lambda: session.params["pd.kd_z"] == kd_z, what="K_D z back to the preset's")
    assert session.params["pd.kp_z"] == kp_z + 15.0  # only the chosen one
    wait_until(lambda: tuple(presets.changed.options) == ("K_P z [1/s^2] · pd.kp_z",), what="the list to shrink")
    client.send_gui_value("K_D z [1/s]", kd_z + 3.0)
    wait_until(lambda: len(presets.changed.options) == 2, what="K_D z changed again")
    client.send_gui_value("Reset all to preset", True)
    wait_until(lambda: (session.params["pd.kp_z"], session.params["pd.kd_z"]) == (kp_z, kd_z), what="all back")
    wait_until(lambda: "Same as" in presets.diff.content, what="no differences")
    assert tuple(presets.changed.options) == ("(none changed)",)
    wait_until(lambda: session.controller.config.kp[2] == kp_z, what="the controller on the preset's gain")


def damping(command) -> bool:
    return not command.tau_ff_nm.any() and not command.kp_nm_per_rad.any() and command.kd_nms_per_rad.all()


def test_estop_holds_the_embedded_sim_in_damping_until_armed_and_the_arming_browser_is_the_deadman(studio):
    session, robot = studio.session, studio.session.robot
    assert session.arming.armed  # an embedded sim starts armed: nothing to protect
    first = HeadlessClient(studio.url)
    try:
        first.send_gui_value("E-STOP", True)
        wait_until(lambda: session.arming.estopped, what="the e-stop to latch")
        wait_until(lambda: damping(robot.command), what="damping (no torque, kp 0, kd > 0)")
        tick = session.tick
        wait_until(lambda: session.tick > tick + 50, what="the sim to keep running in damping")
        assert damping(robot.command) and session.arming.estopped  # latched
        first.send_gui_value("Arm", True)
        wait_until(lambda: session.arming.armed and robot.command.tau_ff_nm.any(), what="re-armed control")
        second = HeadlessClient(studio.url)
        wait_until(lambda: session.clients == 2, what="the second browser")
        second.close()  # a browser that did not arm leaves: nothing happens
        wait_until(lambda: session.clients == 1, what="the second browser to leave")
        assert session.arming.armed
    finally:
        first.close()
    wait_until(lambda: not session.arming.armed, what="the deadman to disarm")
    assert "deadman" in session.arming.reason and not session.arming.estopped
    wait_until(lambda: damping(robot.command), what="damping after the deadman")


def test_load_preset_sets_what_the_file_leaves_out_back_to_the_base_setting(studio, client):
    """A value the preset file does not hold (the believed joint damping) goes back to the base setting (the
    registry's defaults, the world's and the robot's calibration) when a preset loads: a page value of 4.5 left
    in place makes the robot fall whatever the controller."""
    session = studio.session
    base = 1.0  # the realistic world's A1 (presets/worlds/realistic.toml, robot_calibration)
    handle = studio.binder.handles["joints.damping_nms_per_rad"][0]
    client.send_gui_value_to(handle._impl.uuid, 4.5)  # its label is shared with the simulated world's damping
    client.send_gui_value("K_P z [1/s^2]", 77.0)  # a value the preset holds (50): shows when the loop applied it
    wait_until(
        lambda: session.live.applied["joints.damping_nms_per_rad"] == 4.5 and session.live.applied["pd.kp_z"] == 77.0,
        what="the page's values applied",
    )
    client.send_gui_value("Preset", "iros2021")
    wait_until(lambda: studio.presets.choice.value == "iros2021", what="the preset choice")
    client.send_gui_value("Load preset", True)
    wait_until(lambda: session.live.applied["pd.kp_z"] == 50.0, what="the loop to apply the preset")
    assert session.params["joints.damping_nms_per_rad"] == base
    assert session.live.applied["joints.damping_nms_per_rad"] == base
    assert session.controller.config.joint_damping_nms_per_rad[1] == base


def test_values_typed_in_the_page_are_never_lost_to_the_page_sync():
    """The page sync writes the store's values back into the widgets (here at 200 Hz instead of 4 Hz, so that it
    often lands between viser taking a typed value and the callback handing it to the session): every one of 200
    typed values still reaches the session."""
    values = load_preset("iros2021")
    session = Session(MujocoRobot(SimConfig()), ParamStore(values))
    studio = Studio(session, load_scene().model, StudioConfig(port=free_port(), status_hz=200.0), values)
    client = None
    lost = []
    try:
        session.start()
        client = HeadlessClient(studio.url)
        uuid = client.wait_for_label("K_P z [1/s^2]")
        for k in range(200):
            typed = 60.0 + (k % 2) * 10.0 + k * 0.5
            client.send_gui_value_to(uuid, typed)
            try:
                wait_until(lambda t=typed: session.params["pd.kp_z"] == t, timeout_s=1.0, what="the typed value")
            except AssertionError:
                lost.append(typed)
    finally:
        session.stop()
        if client is not None:
            client.close()
        studio.close()
    assert lost == []


UNREADABLE = {
    "5,5": "cannot read",
    "1e9": "outside",
    "12.5.3": "cannot read",
    "abc": "cannot read",
    "2.5": "not a whole number",
    "": "cannot read",
}


def test_typed_numbers_that_cannot_be_read_are_refused_with_a_message(studio, client):
    """The Tune panel's Trials box (a whole number, 1 to 1000): every text viser's number box would misread is
    refused with a message naming it, and the value is kept; a readable one is taken."""
    from a1studio.ui.tune import TuneBlock

    tune = next(b for b in studio._status if isinstance(b, TuneBlock))
    messages = studio.session.messages
    for text, why in UNREADABLE.items():
        count = messages.count
        client.send_gui_value("Trials", text)
        wait_until(lambda c=count: messages.count > c, timeout_s=30.0, what=f"the message for {text!r}")
        said = messages.latest(1)[0]
        assert said.level == "error" and repr(text) in said.text and why in said.text and "kept 20" in said.text
        assert tune.trials.value == 20
        wait_until(lambda: tune.trials.box.value == "20", what="the box showing the kept value")
    client.send_gui_value("Trials", " 1e2 ")
    wait_until(lambda: tune.trials.value == 100, timeout_s=30.0, what="a readable number taken")


def test_a_parameter_number_box_refuses_what_it_cannot_read_and_sets_what_it_can(studio, client):
    field = studio.guard.on_page(lambda: studio.binder.add(studio.server.gui, "pd.kp_z", "number"))
    uuid = field.box._impl.uuid
    session = studio.session
    for text in ("5,5", "1e9", "12.5.3", "abc"):
        count = session.messages.count
        client.send_gui_value_to(uuid, text)
        wait_until(lambda c=count: session.messages.count > c, timeout_s=30.0, what=f"the message for {text!r}")
        assert repr(text) in session.messages.latest(1)[0].text
        assert session.params["pd.kp_z"] == 50.0
    client.send_gui_value_to(uuid, "62.5")
    wait_until(lambda: session.params["pd.kp_z"] == 62.5, timeout_s=30.0, what="the typed gain")
    session.set_param("pd.kp_z", 70.0, "test")
    wait_until(lambda: field.box.value == "70", timeout_s=30.0, what="the box showing a value set elsewhere")


def test_the_page_shows_the_active_gait_the_armed_state_and_a_pause_as_states(studio, client):
    from a1studio.ui.robot_link import RobotLinkBlock
    from a1studio.ui.status import status_markdown

    session = studio.session
    gait = studio.binder.groups["command.gait"][0]
    assert tuple(gait.options) == ("● stand", "walk", "trot")
    client.send_gui_value("Gait", "trot")  # a click on a button of the group
    wait_until(lambda: session.params["command.gait"] == "trot", what="the gait chosen in the page")
    wait_until(lambda: tuple(gait.options) == ("stand", "walk", "● trot"), what="the active gait marked")
    session.set_param("command.gait", "stand", "test")
    wait_until(lambda: tuple(gait.options) == ("● stand", "walk", "trot"), what="a gait set elsewhere marked")
    client.send_gui_value("Gait", "● stand")  # a marked button still means its gait
    client.send_gui_value("Gait", "● walk")
    wait_until(lambda: session.params["command.gait"] == "walk", what="a marked label read as its gait")

    link = next(b for b in studio._status if isinstance(b, RobotLinkBlock))
    session.disarm("test")
    wait_until(lambda: not session.arming.armed, what="disarmed")
    wait_until(lambda: (link.arm_button.color, link.disarm_button.color) == ("green", None), what="Arm coloured")
    session.arm()
    wait_until(lambda: session.arming.armed, what="armed")
    wait_until(
        lambda: (link.arm_button.color, link.disarm_button.color) == (None, "yellow"),
        what="Disarm coloured while armed",
    )

    assert "RTF" in status_markdown(session)
    session.pause(True)
    wait_until(lambda: session.paused, what="the pause")

    def holding_still() -> bool:  # the tick under way when the pause came may still end
        tick = session.stats().tick
        time.sleep(0.05)
        return session.stats().tick == tick

    wait_until(holding_still, what="the paused loop holding still")
    stats = session.stats()
    text = status_markdown(session)
    assert "paused" in text and "RTF" not in text
    assert f"sim time **{stats.sim_time_s * 1000:.0f} ms** · tick {stats.tick}" in text
    session.step(1)
    wait_until(lambda: session.stats().tick > stats.tick, what="one tick")
    after = session.stats()
    assert after.sim_time_s - stats.sim_time_s == pytest.approx(0.001 * (after.tick - stats.tick))
    assert f"sim time **{after.sim_time_s * 1000:.0f} ms** · tick {after.tick}" in status_markdown(session)
    session.pause(False)


def test_reset_robot_zeroes_the_saturation_qp_and_overrun_counters(studio):
    session = studio.session
    session.loop.counters.saturation_ticks, session.loop.counters.qp_failures, session.overruns = 70, 3, 5
    session.reset()
    wait_until(
        lambda: (
            session.stats().saturation_ticks == 0 and session.stats().overruns == 0 and session.stats().qp_failures == 0
        ),
        what="the counters zeroed by the reset",
    )


def test_messages_show_their_text_as_it_is_and_their_time(studio):
    import re

    from a1studio.ui.status import messages_markdown

    studio.session.messages.add("warning", "pd.kp_z *stays* [see](x) __init__ # 1.5")
    line = messages_markdown(studio.session).split("  \n")[0]
    assert re.search(r"`\d\d:\d\d:\d\d`", line)
    assert r"pd\.kp\_z \*stays\* \[see\]\(x\) \_\_init\_\_ \# 1\.5" in line


def test_saved_presets_go_to_the_users_folder_shown_in_the_page_and_are_listed_with_the_packages(
    studio, client, tmp_path, user_presets
):
    """The package's folder (the fixture's tmp_path) is never written; the user's folder is named in the page; the
    list merges both; a user preset loads; a name either folder has is refused."""
    presets = studio.presets
    package_before = sorted(p.name for p in tmp_path.iterdir())
    assert str(user_presets) in presets.folder.content
    client.send_gui_value("K_D z [1/s]", 13.0)
    wait_until(lambda: studio.session.params["pd.kd_z"] == 13.0, what="K_D z")
    presets.save("softer")
    assert (user_presets / "softer.toml").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == package_before
    wait_until(lambda: tuple(presets.choice.options) == ("broken", "iros2021", "softer"), what="the merged list")
    count = studio.session.messages.count
    presets.save("iros2021")  # the package's name
    wait_until(lambda: studio.session.messages.count > count, what="the refusal")
    assert "already exists" in studio.session.messages.latest(1)[0].text
    presets.load("iros2021")
    wait_until(lambda: studio.session.params["pd.kd_z"] == 10.0, what="the package preset")
    presets.load("softer")
    wait_until(lambda: studio.session.params["pd.kd_z"] == 13.0, what="the user's preset loaded")


def test_the_pad_keys_and_sliders_never_command_more_than_the_gait_holds(studio, client):
    """Held pad buttons, repeated keys and the sliders stay inside the current gait's measured limits
    (`drive_limits`); a command beyond them (a gait change, the API) is brought back with a message; the
    sliders span the limits."""
    from a1studio.drive_limits import gait_limits

    session, drive = studio.session, studio.drive
    walk = gait_limits("walk")
    for axis, sign in (("vx", 1), ("vx", -1), ("vy", 1), ("vy", -1), ("wz", 1), ("wz", -1)):
        lo, hi = walk.range(axis)
        drive.pad(axis, sign)
        name = {"vx": "command.vx_mps", "vy": "command.vy_mps", "wz": "command.wz_radps"}[axis]
        assert lo <= session.params[name] <= hi and session.params[name] * sign > 0
        for _ in range(10):
            drive.key(axis, sign)
        assert session.params[name] == (hi if sign > 0 else lo)
        drive.stop()
    assert session.params["command.gait"] == "walk"  # the first input started the walk

    client.send_gui_value("Forward speed [m/s]", 0.6)  # the slider's end
    wait_until(lambda: session.params["command.vx_mps"] == walk.vx_mps[1], what="the slider held to the limit")
    assert any("more than walk holds" in m.text for m in session.messages.latest())
    slider = studio.binder.handles["command.vx_mps"][0]
    wait_until(lambda: (slider.min, slider.max) == walk.range("vx"), what="the slider spanning the limits")

    session.set_param("command.wz_radps", -1.0, "api")
    wait_until(lambda: session.params["command.wz_radps"] == walk.wz_radps[0], what="an API command brought back")
