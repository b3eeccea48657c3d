"""A headless Viser client over the websocket, for benchmarks and tests (no browser).

It speaks viser's wire protocol: subprotocol `viser-v<version>`; frames from
the server are `[u64 msgpack size][u64 zstd size][zstd(msgpack)][binary
buffers]` holding {"messages": [...]}; messages to the server are plain
msgpack dicts with a "type" key. It records every message's type and the
GUI elements by label, and can send a GUI value as a browser would.
"""

from __future__ import annotations

import asyncio
import collections
import threading
import time
from typing import Any

import msgspec
import viser
import websockets
import zstandard
from websockets.typing import Subprotocol


def decode_frame(frame: bytes) -> list[dict[str, Any]]:
    """The messages of one server frame (binary buffers left as placeholders)."""
    inner_size = int.from_bytes(frame[0:8], "little")
    packed_size = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + packed_size], max_output_size=inner_size)
    return list(msgspec.msgpack.decode(inner)["messages"])


_CAMERA_REPORT = {
    "type": "ViewerCameraMessage",
    "wxyz": (1.0, 0.0, 0.0, 0.0),
    "position": (-1.0, -1.0, 0.8),
    "fov": 1.0,
    "near": 0.01,
    "far": 100.0,
    "image_height": 720,
    "image_width": 1280,
    "look_at": (0.0, 0.0, 0.3),
    "up_direction": (0.0, 0.0, 1.0),
}


class HeadlessClient:
    """One websocket connection in a background thread."""

    def __init__(self, url: str, timeout_s: float = 10.0):
        self.url = url.replace("http://", "ws://")
        self.counts: collections.Counter[str] = collections.Counter()
        self.scene_updates: collections.Counter[str] = collections.Counter()  # node name -> update messages
        self.gui_uuid: dict[str, str] = {}  # label -> uuid
        self.gui_props: dict[str, dict[str, Any]] = {}  # uuid -> the GUI element's latest properties
        self._lock = threading.Lock()
        self._loop = asyncio.new_event_loop()
        self._ws: Any = None
        self._connected = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="headless-viser-client", daemon=True)
        self._thread.start()
        if not self._connected.wait(timeout_s):
            self.close()
            raise TimeoutError(f"no websocket connection to {self.url} within {timeout_s} s: {self._error}")

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self._loop.run_until_complete(self._receive())
        except BaseException as err:  # reported by the constructor or ignored at close
            self._error = err

    async def _receive(self) -> None:
        async with websockets.connect(
            self.url,
            subprotocols=[Subprotocol(f"viser-v{viser.__version__}")],
            max_size=None,
            compression=None,
            close_timeout=0.5,
        ) as ws:
            self._ws = ws
            # The server counts a client as connected once it reports its camera.
            await ws.send(msgspec.msgpack.encode(_CAMERA_REPORT))
            self._connected.set()
            async for frame in ws:
                if isinstance(frame, bytes):
                    self._record(decode_frame(frame))

    def _record(self, messages: list[dict[str, Any]]) -> None:
        with self._lock:
            for message in messages:
                kind = message.get("type", "?")
                self.counts[kind] += 1
                if kind in ("SceneNodeUpdateMessage", "SetPositionMessage", "SetOrientationMessage"):
                    self.scene_updates[message.get("name", "?")] += 1
                props = message.get("props")
                if isinstance(props, dict) and "uuid" in message:
                    self.gui_props[message["uuid"]] = dict(props)
                    if isinstance(props.get("label"), str):
                        self.gui_uuid.setdefault(props["label"], message["uuid"])
                if kind == "GuiUpdateMessage" and isinstance(message.get("updates"), dict):
                    self.gui_props.setdefault(message.get("uuid", "?"), {}).update(message["updates"])
                if kind == "GuiRemoveMessage":  # a rebuilt plot, a closed folder: forget it (a soak runs for hours)
                    self.gui_props.pop(message.get("uuid", "?"), None)

    def pose_updates(self, prefix: str = "/bodies/") -> int:
        """Pose and property updates received for scene nodes whose name starts with `prefix`."""
        with self._lock:
            return sum(n for name, n in self.scene_updates.items() if name.startswith(prefix))

    def texts(self) -> list[str]:
        """The current content of every markdown element this client was sent."""
        with self._lock:
            return [str(p["_markdown"]) for p in self.gui_props.values() if isinstance(p.get("_markdown"), str)]

    def wait_for_label(self, label: str, timeout_s: float = 10.0) -> str:
        """Wait until a GUI element with `label` exists; returns its uuid (AssertionError after `timeout_s`)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                if label in self.gui_uuid:
                    return self.gui_uuid[label]
            time.sleep(0.02)
        raise TimeoutError(f"no GUI element labelled {label!r} within {timeout_s} s")

    def send_gui_value(self, label: str, value: Any) -> None:
        """Set a GUI input's value, as a browser does when a widget changes."""
        self.send_gui_value_to(self.wait_for_label(label), value)

    def send_gui_value_to(self, uuid: str, value: Any) -> None:
        """Set the value of the GUI input `uuid` (for inputs whose labels are not unique)."""
        message = {"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}}
        data = msgspec.msgpack.encode(message)
        asyncio.run_coroutine_threadsafe(self._ws.send(data), self._loop).result(5.0)

    def send_scene_click(
        self,
        ray_origin: tuple[float, float, float],
        ray_direction: tuple[float, float, float],
        modifier: str | None = None,
    ) -> None:
        """Click the scene along a ray from the camera (world frame), as a browser does when scene clicks are on."""
        message = {
            "type": "ScenePointerMessage",
            "event_type": "click",
            "ray_origin": [float(v) for v in ray_origin],
            "ray_direction": [float(v) for v in ray_direction],
            "screen_pos": [[0.5, 0.5]],
            "modifier": modifier,
        }
        asyncio.run_coroutine_threadsafe(self._ws.send(msgspec.msgpack.encode(message)), self._loop).result(5.0)

    def send_drag(
        self,
        name: str,
        phase: str,
        grabbed_m: tuple[float, float, float],
        cursor_m: tuple[float, float, float],
        modifier: str | None = "cmd/ctrl",
    ) -> None:
        """A drag of scene node `name` ("start", "update", "end"), as a browser sends it: the grabbed point and the
        cursor on the drag plane, world frame [m]."""
        message = {
            "type": "SceneNodeDragMessage",
            "phase": phase,
            "name": name,
            "instance_index": None,
            "start_position": [float(v) for v in grabbed_m],
            "start_screen_pos": [0.5, 0.5],
            "end_position": [float(v) for v in cursor_m],
            "end_screen_pos": [0.6, 0.5],
            "button": "left",
            "modifier": modifier,
            "owner": "",
        }
        asyncio.run_coroutine_threadsafe(self._ws.send(msgspec.msgpack.encode(message)), self._loop).result(5.0)

    def close(self) -> None:
        """Close the connection and wait for the receiving thread to end."""
        if self._ws is not None and self._loop.is_running():
            # Not awaited: the receive loop ends on the close and stops the event loop.
            asyncio.run_coroutine_threadsafe(self._ws.close(), self._loop)
        self._thread.join(5.0)
        if not self._thread.is_alive():
            self._loop.close()
