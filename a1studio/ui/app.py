"""The studio page: a Viser server built from `web_panels/*.toml` around one `Session`.

`Studio` owns the Viser server and one streamer thread. The streamer sends
the scene at `scene_hz`, the plots at `plot_hz` and the status, messages,
preset differences and widget values at `status_hz`; it only reads the
session (its latest `Frame`, the telemetry ring, the stats) and never
touches the robot or the controller. Every browser sees the same GUI and
robot; each has its own camera and its own "Follow robot" switch. The
session keeps running when browsers leave, except that the browser which
armed the robot holds a deadman (see `ui/robot_link.py`). Panels and entries
the robot cannot use (payload and pushes on a real robot, speed and pause
behind a link) are left out (`visible_panels`).
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import mujoco
import viser

from a1studio.heap import release_free_heap
from a1studio.params import PRESETS_DIR, Value, user_presets_dir
from a1studio.session import Session
from a1studio.ui.actions import ACTIONS
from a1studio.ui.drag_panel import DragBlock
from a1studio.ui.drive import DriveInput, build_joystick
from a1studio.ui.goal_panel import GoalBlock
from a1studio.ui.operator import OperatorGate
from a1studio.ui.page_loop import PageLoop
from a1studio.ui.panel_spec import (
    PANELS_DIR,
    ActionEntry,
    BlockEntry,
    FolderEntry,
    PanelSpec,
    ParamEntry,
    load_panels,
    visible_panels,
)
from a1studio.ui.plots import Plots
from a1studio.ui.presets import PresetsBlock
from a1studio.ui.push import PushPresetsBlock
from a1studio.ui.record_panel import RecordingBlock, RecordingSettings
from a1studio.ui.robot_link import RobotLinkBlock
from a1studio.ui.scene import CAMERA_OFFSET_M, StudioScene
from a1studio.ui.status import MessagesBlock, StatusBlock, build_simulation
from a1studio.ui.tune import TuneBlock
from a1studio.ui.widgets import Guard, ParamBinder

log = logging.getLogger(__name__)

HEAP_RELEASE_DELAY_S = 2.0  # after a browser left, once its connection's buffers are freed
OPERATOR_FOLDER_ORDER = 1.0  # first in the page, above the Robot panel (web_panels/robot.toml: 5)
ROLE_TEXT = {
    False: "👁 **Spectator**: you watch; enter the passphrase to operate",
    True: "🎮 **Operator**: you drive this robot",
}

BLOCKS = {
    "status",
    "messages",
    "simulation",
    "joystick",
    "payload_toggle",
    "push_presets",
    "plots",
    "presets",
    "overlays",
    "robot_link",
    "recording",
    "tune",
    "goal",
    "drag",
}


def _attribute_setter(target: object, name: str) -> tuple[Callable[[viser.GuiEvent], None], Callable[[], object]]:
    """A widget's callback setting `target.name` to the widget's value, and what the widget shows when refused."""
    return (lambda e: setattr(target, name, e.target.value)), (lambda: getattr(target, name))


class Updatable(Protocol):
    """A page block refreshed by the streamer at the status rate."""

    def update(self) -> None:
        """Refresh what the block shows."""
        ...


@dataclass(frozen=True)
class StudioConfig:
    """Where and how fast the studio serves: address, port, stream rates [Hz], panel and preset folders, the loaded
    preset."""

    host: str = "127.0.0.1"
    port: int = 8080  # a taken port moves on to the next free one; see `Studio.port`
    scene_hz: float = 30.0
    plot_hz: float = 20.0
    status_hz: float = 4.0
    panels_dir: Path = PANELS_DIR
    presets_dir: Path = PRESETS_DIR
    user_presets_dir: Path | None = None  # where saved presets go; None: `params.user_presets_dir()`
    preset: str | None = None  # the loaded preset, the reference for "differences"
    recording: RecordingSettings | None = None  # the sessions folder of the Recording block; None: not offered
    passphrase: str | None = None  # the operator passphrase (`ui.operator`); None: every browser operates


class Studio:
    """The browser studio for one session."""

    def __init__(
        self,
        session: Session,
        model: mujoco.MjModel,
        config: StudioConfig = StudioConfig(),
        preset_values: dict[str, Value] | None = None,
    ):
        self.session = session
        self.config = config
        self.server = viser.ViserServer(host=config.host, port=config.port, verbose=False)
        self.server.gui.configure_theme(control_width="large", show_share_button=False, dark_mode=False)
        self.page = PageLoop(self.server.get_event_loop())
        self.gate = OperatorGate(config.passphrase)
        if config.passphrase is not None and session.arming.armed:  # the embedded sim starts armed on loopback
            session.disarm("waiting for the operator: enter the passphrase, take control, click Arm")
        self.guard = Guard(session, self.page, self.gate)
        self.binder = ParamBinder(session, self.guard)
        self.drive = DriveInput(session)
        self.binder.bounds = self.drive.bounds
        self.scene = StudioScene(self.server, model)
        self.scene.update(session.frame)
        trunk = self.scene.trunk_position_m()
        self.server.initial_camera.position = trunk + CAMERA_OFFSET_M
        self.server.initial_camera.look_at = trunk
        self._preset_values = preset_values
        self._status: list[Updatable] = []
        self.plots: Plots | None = None
        self.presets: PresetsBlock | None = None
        self.robot_link: RobotLinkBlock | None = None
        self.goal: GoalBlock | None = None
        self.drag: DragBlock | None = None
        for panel in visible_panels(load_panels(set(ACTIONS), BLOCKS, config.panels_dir), session.capabilities):
            self._build_panel(panel)
        self.server.on_client_connect(self._on_connect)
        self.server.on_client_disconnect(self._on_disconnect)
        self._release_heap_at_s: float | None = None  # a while after a browser left [monotonic s]
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._stream, name="a1studio-streamer", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        """The port the server got (the next free one if the asked one was taken)."""
        return self.server.get_port()

    @property
    def url(self) -> str:
        """The page's address."""
        return f"http://{self.config.host}:{self.port}"

    def close(self) -> None:
        """Stop the streamer and the server."""
        self._stop.set()
        self._thread.join(5.0)
        self.server.stop()

    def __enter__(self) -> Studio:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- building the page ------------------------------------------------------------
    def _build_panel(self, panel: PanelSpec) -> None:
        gui = self.server.gui
        with gui.add_folder(panel.title, expand_by_default=panel.expanded) as folder:
            for entry in panel.entries:
                if isinstance(entry, ParamEntry):
                    self.binder.add(gui, entry.name, entry.widget)
                elif isinstance(entry, FolderEntry):
                    with gui.add_folder(entry.title, expand_by_default=entry.expanded):
                        for param in entry.params:
                            self.binder.add(gui, param.name, param.widget)
                elif isinstance(entry, ActionEntry):
                    action = ACTIONS[entry.action]
                    gui.add_button(action.label, hint=action.description or None).on_click(
                        self.guard(action.label, lambda _e, a=action: a.run(self.session))
                    )
                elif isinstance(entry, BlockEntry):
                    self._build_block(gui, entry.block, panel, folder)

    def _build_block(self, gui: viser.GuiApi, block: str, panel: PanelSpec, folder: viser.GuiFolderHandle) -> None:
        session, guard = self.session, self.guard
        if block == "status":
            self._status.append(StatusBlock(gui, session))
        elif block == "messages":
            self._status.append(MessagesBlock(gui, session))
        elif block == "simulation":
            build_simulation(gui, session, guard)
        elif block == "joystick":
            build_joystick(gui, self.drive, guard)
        elif block == "payload_toggle":
            toggle = gui.add_checkbox(
                "Load on the back",
                initial_value=session.payload_on,
                hint="Put the payload on or take it off; the controller is not told.",
            )
            toggle.on_update(
                guard(
                    "payload on/off", lambda e: session.set_payload_on(e.target.value), shown=lambda: session.payload_on
                )
            )
        elif block == "push_presets":
            self._status.append(PushPresetsBlock(gui, session, guard, list(panel.extra.get("push_presets", []))))
        elif block == "plots":
            self.plots = Plots(gui, session, guard, folder)
        elif block == "presets":
            self.presets = PresetsBlock(
                gui,
                session,
                guard,
                self.config.presets_dir,
                self.config.user_presets_dir or user_presets_dir(),
                self.config.preset,
                self._preset_values,
            )
            self._status.append(self.presets)
        elif block == "goal":
            self.goal = GoalBlock(self.server, session, guard)
            self._status.append(self.goal)
        elif block == "drag":
            self.drag = DragBlock(self.server, session, guard)
        elif block == "tune":
            self._status.append(TuneBlock(gui, session, guard))
        elif block == "robot_link":
            self.robot_link = RobotLinkBlock(gui, session, guard)
            self._status.append(self.robot_link)
        elif block == "recording":
            if self.config.recording is None:
                gui.add_markdown("_Recording is off (`a1studio serve --no-record`)._")
            else:
                self._status.append(RecordingBlock(gui, session, guard, self.config.recording))
        elif block == "overlays":
            overlays = self.scene.overlays
            grf = gui.add_checkbox("Ground reaction forces", initial_value=overlays.grf)
            desired = gui.add_checkbox("Desired trunk frame", initial_value=overlays.desired_frame)
            footholds = gui.add_checkbox("Footholds", initial_value=overlays.footholds)
            for box, field in ((grf, "grf"), (desired, "desired_frame"), (footholds, "footholds")):
                apply, shown = _attribute_setter(overlays, field)
                box.on_update(guard("overlay", apply, shown=shown))

    # -- browsers ---------------------------------------------------------------------------
    def _on_connect(self, client: viser.ClientHandle) -> None:
        self.session.clients = len(self.server.get_clients())
        self.page.run(lambda: self._add_browser_folder(client))
        self.scene.follow(client, True)

    def _add_browser_folder(self, client: viser.ClientHandle) -> None:
        if client.client_id not in self.server.get_clients():  # it left before the page loop got here
            return
        with client.gui.add_folder("This browser", order=1000.0):
            follow = client.gui.add_checkbox(
                "Follow robot", initial_value=True, hint="Move this browser's camera with the robot (off: free camera)"
            )
        if self.gate.required:
            with client.gui.add_folder("This browser: operator", order=OPERATOR_FOLDER_ORDER):
                self._add_operator_entry(client)
        follow.on_update(self.guard("follow", lambda e: self.scene.follow(client, e.target.value), anyone=True))

    def _add_operator_entry(self, client: viser.ClientHandle) -> None:
        """This browser's role, the passphrase box and Take / Give up control (only this browser sees them)."""
        role = client.gui.add_markdown(ROLE_TEXT[False])
        phrase = client.gui.add_text("Operator passphrase", initial_value="", hint="Printed by `a1studio serve`")
        take = client.gui.add_button("Take control", icon=viser.Icon.LOCK_OPEN)
        give_up = client.gui.add_button("Give up control", icon=viser.Icon.LOCK, visible=False)

        def show(operating: bool) -> None:
            role.content = ROLE_TEXT[operating]
            take.visible, give_up.visible, phrase.visible = not operating, operating, not operating

        def claim(_event: viser.GuiEvent) -> None:
            try:
                text = self.gate.claim(client.client_id, phrase.value)
            except PermissionError as err:
                client.add_notification(title="Take control: refused", body=str(err), color="red")
                return
            self.session.messages.add("info", f"browser {client.client_id} operates the robot")
            client.add_notification(title="Take control", body=text, color="green", auto_close_seconds=4.0)

            def operating() -> None:
                phrase.value = ""  # type: ignore[misc]  # viser's value setter is not next to its getter
                show(True)

            self.guard.on_page(operating)

        def give(_event: viser.GuiEvent) -> None:
            self._release_operator(client.client_id, "gave up control")
            self.guard.on_page(lambda: show(False))

        take.on_click(self.guard("take control", claim, anyone=True))
        give_up.on_click(self.guard("give up control", give))

    def _release_operator(self, client_id: int, why: str) -> None:
        """The operator browser `client_id` stops operating: the robot is disarmed if it had armed it (the
        deadman)."""
        if self.gate.release(client_id):
            self.session.client_left(client_id)
            self.session.messages.add("info", f"browser {client_id} {why}: no browser operates the robot")

    def _on_disconnect(self, client: viser.ClientHandle) -> None:
        self.guard("deadman", self.session.client_left, anyone=True)(client.client_id)
        if self.gate.release(client.client_id):
            self.session.messages.add("info", f"browser {client.client_id} left: no browser operates the robot")
        self.guard.forget(client.client_id)
        self.scene.forget(client.client_id)
        self.session.clients = len(self.server.get_clients())
        self._release_heap_at_s = time.monotonic() + HEAP_RELEASE_DELAY_S

    # -- streaming ----------------------------------------------------------------------------
    def _update_scene(self) -> int:
        """Draw the session's latest frame; returns its tick."""
        frame = self.session.frame
        self.scene.update(frame)
        if self.drag is not None:
            self.drag.draw(frame)
        return frame.tick

    def _update_status(self) -> None:
        self.binder.sync()
        for block in self._status:
            block.update()

    def _stream(self) -> None:
        """The streamer thread: every page change it makes runs on viser's event loop (`PageLoop`)."""
        periods = {
            "scene": 1.0 / self.config.scene_hz,
            "plot": 1.0 / self.config.plot_hz,
            "status": 1.0 / self.config.status_hz,
        }
        due = {name: time.monotonic() for name in periods}
        last_tick = -1
        while not self._stop.is_set():
            now = time.monotonic()
            try:
                if now >= due["scene"]:
                    due["scene"] = max(due["scene"] + periods["scene"], now)
                    self.drive.tick(now)
                    if self.goal is not None:
                        self.goal.source.tick()
                    if self.session.frame.tick != last_tick:
                        last_tick = self.page.run(self._update_scene)
                if now >= due["plot"]:
                    due["plot"] = max(due["plot"] + periods["plot"], now)
                    if self.plots is not None:
                        self.page.run(self.plots.update)
                if now >= due["status"]:
                    due["status"] = max(due["status"] + periods["status"], now)
                    self.page.run(self._update_status)
                if self._release_heap_at_s is not None and now >= self._release_heap_at_s:
                    self._release_heap_at_s = None
                    release_free_heap()
            except Exception as err:  # shown in the page; the stream goes on
                log.exception("streamer")
                self.session.messages.add("error", f"display update failed: {err}")
                self._stop.wait(1.0)
            self._stop.wait(max(min(due.values()) - time.monotonic(), 0.001))
