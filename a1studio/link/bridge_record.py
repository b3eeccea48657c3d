"""`a1studio bridge --record FILE`: the bridge's own side of a run, in the same channels as the controller's.

Every physics tick the bridge records what it applied and what its robot
did: the gate's mode (`/loop` armed = active), the joint command it applied
(`/joints/command`: the controller's, or damping / passive), the state it
read (`/joints/state`, `/sensors`) and, for a simulation, the ground truth
(`/trunk/pose`); what only the controller knows (its estimate and
internals) is NaN (null). Events: arm / disarm / e-stop requests and the
gate's mode changes (`/events/arming`), the controller's presence
(`/events/link`). With the controller's recording (studio or scenario over
zenoh) both ends of a hardware run are kept.

`RecordingBridge` is a `Bridge` whose plant is wrapped (`RecordingPlant`)
and whose zenoh handlers note their event first; nothing else of the
bridge changes.
"""

from __future__ import annotations

import numpy as np
import zenoh

from a1studio.link import protocol as p
from a1studio.link.bridge import Bridge, BridgeConfig, Plant, SimPlant
from a1studio.record.capture import parts_from
from a1studio.record.recorder import Recorder
from a1studio.robot import JointCommand


class RecordingPlant:
    """The bridge's plant, recording every step (see module docstring); everything else is the plant's."""

    def __init__(self, plant: Plant, recorder: Recorder):
        self.plant, self.recorder = plant, recorder
        self.ticks = 0
        self.mode: int | None = None
        self._source = recorder.strings.code("bridge")
        self._empty = recorder.strings.code("")

    def __getattr__(self, name: str) -> object:
        return getattr(self.plant, name)

    def step(self, cmd: JointCommand, mode: int) -> None:
        """Step the plant, then record the tick."""
        self.plant.step(cmd, mode)
        self.ticks += 1
        if mode != self.mode:
            self.mode = mode
            self.recorder.event("/events/arming", self.ticks, {"armed": mode == p.MODE_ACTIVE, "estopped": None,
                                                               "reason": f"the gate is {p.MODES[mode]}"})
        state = self.plant.read_state()
        nan = np.nan
        fields: dict[str, object] = {
            "scalars": [self.ticks, state.time_s, float(mode == p.MODE_ACTIVE), 0.0, 0.0, nan, nan, nan, nan,
                        self._empty, self._source, nan, self._empty, nan, self._empty, nan, nan, nan, nan],
            "q": state.q_rad, "dq": state.dq_radps, "tau_est": state.tau_est_nm, "gyro": state.gyro_radps,
            "acc": state.acc_mps2, "foot_force": state.foot_force_n, "est_quat": state.quat_wxyz,
            "q_des": cmd.q_des_rad, "dq_des": cmd.dq_des_radps, "kp": cmd.kp_nm_per_rad, "kd": cmd.kd_nms_per_rad,
            "tau_ff": cmd.tau_ff_nm,
        }
        if isinstance(self.plant, SimPlant):
            truth = self.plant.robot.true_pose()
            fields |= {"true_pos": truth.pos_m, "true_quat": truth.quat_wxyz, "true_linvel": truth.linvel_mps,
                       "true_angvel": truth.angvel_radps}
        self.recorder.write_parts(self.ticks, parts_from(fields))


class RecordingBridge(Bridge):
    """A `Bridge` that records its side of the run into `recorder` (see module docstring)."""

    def __init__(self, plant: Plant, config: BridgeConfig, recorder: Recorder):
        super().__init__(plant, config)
        self.recorder = recorder
        self.recording_plant = RecordingPlant(plant, recorder)
        self.plant = self.recording_plant  # type: ignore[assignment]  # the plant's own, recorded

    def _tick(self) -> int:
        return self.recording_plant.ticks

    def _on_estop(self, sample: zenoh.Sample) -> None:
        self.recorder.event("/events/arming", self._tick(), {"armed": False, "estopped": True,
                                                             "reason": "e-stop received"})
        super()._on_estop(sample)

    def _on_controller(self, sample: zenoh.Sample) -> None:
        present = sample.kind == zenoh.SampleKind.PUT
        self.recorder.event("/events/link", self._tick(), {"state": "controller " + ("present" if present
                                                                                         else "gone"),
                                                           "text": str(sample.key_expr)})
        super()._on_controller(sample)

    def _on_arm(self, query: zenoh.Query) -> None:
        try:
            arm = p.unpack_arm(query.payload.to_bytes() if query.payload is not None else b"")
            self.recorder.event("/events/arming", self._tick(), {"armed": arm, "estopped": None,
                                                                 "reason": "arm requested" if arm
                                                                 else "disarm requested"})
        except p.ProtocolError:
            pass  # the bridge answers it
        super()._on_arm(query)
