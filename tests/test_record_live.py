"""Recording across processes: `serve --foxglove` streams the channels live to a Foxglove websocket client, and
both ends of a zenoh run record (the controller's scenario or studio session, `bridge --record`)."""

from __future__ import annotations

import contextlib
import json
import os
import queue
import signal
import subprocess
import threading
import time
from collections.abc import Iterator

import numpy as np
from studio_fixture import wait_until
from test_link_bridge import PYTHON, a1studio, bridge

from a1studio.link.client import open_zenoh_robot
from a1studio.params import ParamStore, load_preset
from a1studio.processes import free_port, stop_process
from a1studio.record.reader import read_recording
from a1studio.record.recorder import RecordConfig
from a1studio.session import Session
from a1studio.ui.headless import HeadlessClient

FOXGLOVE_SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]


class FoxgloveClient:
    """A minimal Foxglove websocket client: the channels the server advertises, subscribe, message data frames
    (opcode 1: u32 subscription id, u64 log time [ns], payload)."""

    def __init__(self, url: str):
        from websockets.sync.client import connect

        self.ws = connect(url, subprotocols=FOXGLOVE_SUBPROTOCOLS, open_timeout=20, max_size=None)  # type: ignore
        self.channels: dict[str, dict] = {}
        self.topic_of: dict[int, str] = {}

    def wait_for_channels(self, topics: set[str], timeout_s: float = 20.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not topics <= self.channels.keys():
            assert time.monotonic() < deadline, f"not advertised: {topics - self.channels.keys()}"
            self._take(self.ws.recv(timeout=max(deadline - time.monotonic(), 0.1)))

    def subscribe(self, topics: list[str]) -> None:
        subscriptions = []
        for i, topic in enumerate(topics):
            subscriptions.append({"id": i + 1, "channelId": self.channels[topic]["id"]})
            self.topic_of[i + 1] = topic
        self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

    def messages(self, want, timeout_s: float = 30.0) -> list[tuple[str, int, dict]]:
        """Receive until `want(received)`; returns (topic, log time [ns], JSON message)."""
        received: list[tuple[str, int, dict]] = []
        deadline = time.monotonic() + timeout_s
        while not want(received):
            assert time.monotonic() < deadline, f"received {len(received)} messages only"
            frame = self.ws.recv(timeout=max(deadline - time.monotonic(), 0.1))
            if isinstance(frame, bytes) and frame[0] == 1:
                subscription = int.from_bytes(frame[1:5], "little")
                received.append(
                    (self.topic_of[subscription], int.from_bytes(frame[5:13], "little"), json.loads(frame[13:]))
                )
            else:
                self._take(frame)
        return received

    def _take(self, frame: str | bytes) -> None:
        if isinstance(frame, str):
            message = json.loads(frame)
            if message.get("op") == "advertise":
                for channel in message["channels"]:
                    self.channels[channel["topic"]] = channel

    def close(self) -> None:
        self.ws.close()


@contextlib.contextmanager
def serving(argv: list[str], line_prefix: str, timeout_s: float = 180.0) -> Iterator[subprocess.Popen]:
    """Start `argv` and wait for a stdout line starting with `line_prefix` (other lines come first)."""
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    lines: queue.Queue[str] = queue.Queue()

    def forward() -> None:
        for line in proc.stdout or ():
            lines.put(line)

    threading.Thread(target=forward, daemon=True).start()
    try:
        deadline = time.monotonic() + timeout_s
        while True:
            line = lines.get(timeout=max(deadline - time.monotonic(), 0.1))
            if line.startswith(line_prefix):
                break
        yield proc
    finally:
        stop_process(proc)


def test_serve_streams_the_channels_live_to_a_foxglove_client():
    port, fox = free_port(), free_port()
    argv = [PYTHON, "-m", "a1studio.cli", "serve", "--port", str(port), "--no-record", "--foxglove", str(fox)]
    with serving(argv, "Foxglove: open") as proc:
        client = FoxgloveClient(f"ws://127.0.0.1:{fox}")
        try:
            client.wait_for_channels({"/trunk/pose", "/tf", "/controller/l1", "/events/param_change"})
            assert client.channels["/trunk/pose"]["schemaName"] == "foxglove.PoseInFrame"
            client.subscribe(["/trunk/pose", "/controller/l1", "/events/param_change"])
            poses = client.messages(lambda got: sum(t == "/trunk/pose" for t, _, _ in got) >= 20)
            pose_times = [ns for t, ns, _ in poses if t == "/trunk/pose"]
            assert pose_times == sorted(pose_times) and len(set(pose_times)) == len(pose_times)
            z = [m["pose"]["position"]["z"] for t, _, m in poses if t == "/trunk/pose"]
            assert all(0.2 < h < 0.35 for h in z)
            # A change from the page reaches Foxglove as an event, live.
            page = HeadlessClient(f"http://127.0.0.1:{port}")
            try:
                page.send_gui_value("Adaptive (L1)", True)
                got = client.messages(lambda got: any(t == "/events/param_change" for t, _, _ in got))
            finally:
                page.close()
            change = next(m for t, _, m in got if t == "/events/param_change")
            assert change["name"] == "l1.adaptive" and change["new"] is True and change["source"] == "page"
        finally:
            client.close()
        assert proc.poll() is None  # the studio kept running


def test_both_ends_of_a_zenoh_run_record(tmp_path):
    rid = "recboth"
    bridge_file, controller_file = tmp_path / "bridge.mcap", tmp_path / "controller.mcap"
    with bridge(rid, "--pace", "lockstep", "--record", str(bridge_file)) as (endpoint, proc):
        done = subprocess.run(
            a1studio(
                "scenario",
                "--robot",
                "zenoh",
                "--connect",
                endpoint,
                "--robot-id",
                rid,
                "--duration",
                "1",
                "--payload",
                "6",
                "--push",
                "0,40,0@0.5:0.1",
                "--record",
                str(controller_file),
                "--json",
            ),
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr
        os.kill(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)
    controller = read_recording(controller_file, ["/joints/command", "/loop"])
    assert controller.header["robot_kind"] == "sim" and not controller.header["embedded"]
    sent = controller.table("/joints/command")
    assert len(sent) == 500  # 1 s at the link's 500 Hz
    ours = read_recording(bridge_file, None)
    assert ours.header["source"] == "bridge"
    applied = ours.table("/joints/command")
    active = ours.table("/loop")["armed"] > 0.5
    assert active.any()
    # A command the controller sent is one the bridge applied (both ends kept the same numbers).
    sent_q = np.column_stack([sent[f"q_des_{j}_rad"] for j in ("FR_hip", "FR_thigh", "FR_calf")])
    applied_q = np.column_stack([applied[f"q_des_{j}_rad"] for j in ("FR_hip", "FR_thigh", "FR_calf")])
    middle = sent_q[len(sent_q) // 2]
    assert np.any(np.all(applied_q == middle, axis=1))
    events = {(e["channel"], str(e.get("state") or e.get("reason"))) for e in ours.events()}
    assert ("/events/arming", "arm requested") in events
    assert ("/events/link", "controller present") in events
    assert ("/events/arming", "the gate is active") in events
    # The simulation's extras the controller asked for over sim/* are in the bridge's file too.
    payload = next(e for e in ours.events() if e["channel"] == "/events/payload")
    push = next(e for e in ours.events() if e["channel"] == "/events/push")
    assert payload["mass_kg"] == 6.0 and (push["force_y_n"], push["start_s"], push["duration_s"]) == (40.0, 0.5, 0.1)
    # Only the controller knows its internals: the bridge's are null.
    assert np.all(np.isnan(ours.table("/controller/l1")["theta_hat_z_mps2"]))


def test_a_studio_session_over_zenoh_records_its_link_events(tmp_path):
    rid = "reclink"
    path = tmp_path / "session.mcap"
    with (
        bridge(rid, "--pace", "lockstep") as (endpoint, proc),
        open_zenoh_robot([endpoint], [], rid, auto_arm=False) as robot,
    ):
        session = Session(robot, ParamStore(load_preset("iros2021")))
        with session:
            session.start_recording(RecordConfig(path))
            session.arm()
            wait_until(lambda: session.arming.armed and session.tick > 300, timeout_s=60, what="the armed loop")
            os.kill(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)
            wait_until(lambda: session.link_error != "", timeout_s=20, what="the failed exchange")
            time.sleep(0.3)
    recording = read_recording(path, None)
    assert recording.header["source"] == "session" and not recording.header["embedded"]
    links = [e for e in recording.events() if e["channel"] == "/events/link"]
    assert links[0]["state"] == "connected" and any(e["state"] == "failed" for e in links)
    arming = [e for e in recording.events() if e["channel"] == "/events/arming"]
    assert arming[0]["armed"] is True  # the arm of the page, recorded when the loop took it
    assert len(recording.table("/joints/state")) >= 300  # the states received
    assert (
        "cannot re-simulate"
        in subprocess.run(a1studio("resim", str(path)), capture_output=True, text=True, timeout=120).stderr
    )
