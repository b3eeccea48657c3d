"""`a1studio bridge --record FILE`: the bridge's own side of a run, in the same channels as the controller's.

Every physics tick the bridge records what it applied and what its robot
did: the gate's mode (`/loop` armed = active), the joint command it applied
(`/joints/command`: the controller's, or damping / passive), the reading
that followed (`/joints/state`, `/sensors`) and, for a simulation, the
ground truth (`/trunk/pose`); what only the controller knows (its estimate
and internals) is NaN (null). Events: arm / disarm / e-stop requests and
the gate's mode changes (`/events/arming`), the controller's presence
(`/events/link`), and for a simulation the payloads, pushes and resets the
controller asked for over `sim/*` (`/events/payload`, `/events/push`,
`/events/reset`). With the controller's recording (studio or scenario over
zenoh) both ends of a hardware run are kept.

`RecordingBridge` is a `Bridge` whose plant is wrapped (`RecordingPlant`,
or `RecordingSimPlant` for a plant with the sim-only channel) and whose
zenoh handlers note their event first; nothing else of the bridge changes.
The row of a tick is written when the bridge senses after its step, so the
wrapper never reads the robot on its own (a real robot's `fresh` flag stays
the bridge's).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import zenoh

from a1studio.link import protocol as p
from a1studio.link.bridge import Bridge, BridgeConfig
from a1studio.link.plant import LinkCounters, Plant, Sensed, SimulatedPlant
from a1studio.record.capture import parts_from
from a1studio.record.recorder import Recorder
from a1studio.robot import JointCommand


class RecordingPlant:
    """A bridge plant, recorded (see module docstring): every method is the plant's."""

    def __init__(self, plant: Plant, recorder: Recorder):
        self.plant, self.recorder = plant, recorder
        self.kind, self.dt_s = plant.kind, plant.dt_s
        self.ticks = 0  # steps since the recording started (never reset: log times grow strictly)
        self.mode: int | None = None
        self._stepped: tuple[JointCommand, int] | None = None
        self._source = recorder.strings.code("bridge")
        self._empty = recorder.strings.code("")

    @property
    def tick(self) -> int:
        """The plant's own tick."""
        return self.plant.tick

    @property
    def supports_lockstep(self) -> bool:
        """As the plant."""
        return self.plant.supports_lockstep

    def step(self, cmd: JointCommand, mode: int) -> None:
        """Step the plant; the tick is recorded with the reading that follows it."""
        self.plant.step(cmd, mode)
        self.ticks += 1
        self._stepped = (cmd, mode)
        if mode != self.mode:
            self.mode = mode
            self.recorder.event(
                "/events/arming",
                self.ticks,
                {"armed": mode == p.MODE_ACTIVE, "estopped": None, "reason": f"the gate is {p.MODES[mode]}"},
            )

    def sense(self) -> Sensed:
        """The plant's reading (after a step: recorded with it)."""
        sensed = self.plant.sense()
        if self._stepped is not None:
            cmd, mode = self._stepped
            self._stepped = None
            self.recorder.write_parts(self.ticks, parts_from(self._fields(cmd, mode, sensed)))
        return sensed

    def _fields(self, cmd: JointCommand, mode: int, sensed: Sensed) -> dict[str, object]:
        state, nan = sensed.state, np.nan
        return {
            "scalars": [
                self.ticks,
                state.time_s,
                float(mode == p.MODE_ACTIVE),
                0.0,
                0.0,
                nan,
                nan,
                nan,
                nan,
                self._empty,
                self._source,
                nan,
                self._empty,
                nan,
                self._empty,
                nan,
                nan,
                nan,
                nan,
            ],
            "q": state.q_rad,
            "dq": state.dq_radps,
            "tau_est": state.tau_est_nm,
            "gyro": state.gyro_radps,
            "acc": state.acc_mps2,
            "foot_force": state.foot_force_n,
            "est_quat": state.quat_wxyz,
            "q_des": cmd.q_des_rad,
            "dq_des": cmd.dq_des_radps,
            "kp": cmd.kp_nm_per_rad,
            "kd": cmd.kd_nms_per_rad,
            "tau_ff": cmd.tau_ff_nm,
        }

    def describe(self) -> dict:
        """As the plant."""
        return self.plant.describe()

    def counters(self) -> LinkCounters:
        """As the plant."""
        return self.plant.counters()

    def close(self) -> None:
        """Close the plant."""
        self.plant.close()


class RecordingSimPlant(RecordingPlant):
    """A simulated plant, recorded: also the ground truth of each tick and the `sim/*` actions as events."""

    def __init__(self, plant: SimulatedPlant, recorder: Recorder):
        super().__init__(plant, recorder)  # type: ignore[arg-type]  # a simulated plant is a plant
        self.sim: SimulatedPlant = plant

    def _fields(self, cmd: JointCommand, mode: int, sensed: Sensed) -> dict[str, object]:
        pos, quat, linvel, angvel, _ground = self.sim.truth()
        return super()._fields(cmd, mode, sensed) | {
            "true_pos": pos,
            "true_quat": quat,
            "true_linvel": linvel,
            "true_angvel": angvel,
        }

    def truth(self) -> tuple:
        """As the plant."""
        return self.sim.truth()

    def command_accepted(self) -> None:
        """As the plant."""
        self.sim.command_accepted()

    def sim_actions(self) -> dict[str, Callable[[dict], dict]]:
        """The plant's actions, each recorded once it succeeded."""
        return {name: self._recorded(name, action) for name, action in self.sim.sim_actions().items()}

    def _recorded(self, name: str, action: Callable[[dict], dict]) -> Callable[[dict], dict]:
        def run(request: dict) -> dict:
            reply = action(request)
            event = _sim_event(name, request)
            if event is not None:
                self.recorder.event(event[0], self.ticks, event[1])
            return reply

        return run


def _sim_event(name: str, request: dict) -> tuple[str, dict] | None:
    """The event channel and fields of a `sim/<name>` request that succeeded (None: nothing to record)."""
    if name == "payload":
        x, y, z = (float(v) for v in request.get("offset_m", (0.0, 0.0, 0.0)))
        return "/events/payload", {
            "mass_kg": float(request["mass_kg"]),
            "offset_x_m": x,
            "offset_y_m": y,
            "offset_z_m": z,
        }
    if name == "push":
        fx, fy, fz = (float(f) for f in request["force_n"])
        return "/events/push", {
            "force_x_n": fx,
            "force_y_n": fy,
            "force_z_n": fz,
            "start_s": float(request["start_s"]),
            "duration_s": float(request["duration_s"]),
            "point": str(request.get("point", "center")),
            "wave_hz": float(request.get("wave_hz", 0.0)),
        }
    if name == "reset":
        return "/events/reset", {"what": "robot"}
    return None


def recording_plant(plant: Plant, recorder: Recorder) -> RecordingPlant:
    """`plant` recorded into `recorder` (with its sim-only channel when it has one)."""
    if isinstance(plant, SimulatedPlant):
        return RecordingSimPlant(plant, recorder)
    return RecordingPlant(plant, recorder)


class RecordingBridge(Bridge):
    """A `Bridge` that records its side of the run into `recorder` (see module docstring)."""

    def __init__(self, plant: Plant, config: BridgeConfig, recorder: Recorder):
        self.recorder = recorder
        self.recording_plant = recording_plant(plant, recorder)
        super().__init__(self.recording_plant, config)

    def _tick(self) -> int:
        return self.recording_plant.ticks

    def _on_estop(self, sample: zenoh.Sample) -> None:
        self.recorder.event(
            "/events/arming", self._tick(), {"armed": False, "estopped": True, "reason": "e-stop received"}
        )
        super()._on_estop(sample)

    def _on_controller(self, sample: zenoh.Sample) -> None:
        present = sample.kind == zenoh.SampleKind.PUT
        self.recorder.event(
            "/events/link",
            self._tick(),
            {"state": "controller " + ("present" if present else "gone"), "text": str(sample.key_expr)},
        )
        super()._on_controller(sample)

    def _on_arm(self, query: zenoh.Query) -> None:
        try:
            arm = p.unpack_arm(query.payload.to_bytes() if query.payload is not None else b"")
            self.recorder.event(
                "/events/arming",
                self._tick(),
                {"armed": arm, "estopped": None, "reason": "arm requested" if arm else "disarm requested"},
            )
        except p.ProtocolError:
            pass  # the bridge answers it
        super()._on_arm(query)
