"""What only a simulated robot offers, asked one way: the `SimExtras` protocol and its value types.

A backend that simulates the robot (in process, or a sim bridge over zenoh)
exposes `sim_extras`: an object with the payload, pushes, ground truth,
reset and world; a real robot's `sim_extras` is None. The value types
(`Payload`, `Push`, `TruePose`) import no MuJoCo, so the robot side of the
link and the tools built on it run where MuJoCo is not installed (the
world, `a1studio.sim.world.WorldConfig`, is named here for type checking
only).

Units: kg, m, N, s; positions and forces in the world frame unless a name
says trunk frame.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from a1studio.robot import RobotState

if TYPE_CHECKING:
    from a1studio.sim.world import WorldConfig

PUSH_POINTS = ("center", "front", "back", "left", "right", "top")  # named sites on the trunk
PUSH_DIRECTIONS = {  # unit vectors, heading frame (world turned by the trunk's yaw: "front" is where it faces)
    "front": (1.0, 0.0, 0.0),
    "back": (-1.0, 0.0, 0.0),
    "left": (0.0, 1.0, 0.0),
    "right": (0.0, -1.0, 0.0),
    "down": (0.0, 0.0, -1.0),
}
PAYLOAD_SIZE_M = (0.20, 0.15, 0.08)  # full box size of the load, x y z
EMPTY_MASS_KG = 1e-6  # what "no payload" weighs in the model (a body needs a mass)
_PUSH_SPEC = re.compile(r"^\s*([^,@]+),([^,@]+),([^,@]+)@([^:]+):([^~]+)(?:~(.+))?$")


@dataclass(frozen=True)
class Payload:
    """A box strapped to the trunk's back: mass [kg], offset from the default spot (trunk frame) [m], size [m]."""

    mass_kg: float = 0.0
    offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size_m: tuple[float, float, float] = PAYLOAD_SIZE_M

    def box_inertia_kgm2(self) -> np.ndarray:
        """Principal inertia of a solid box of this mass and size [kg m^2]."""
        a, b, c = self.size_m
        m = max(self.mass_kg, EMPTY_MASS_KG)
        return m / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])


@dataclass(frozen=True)
class Push:
    """A force [N, world] at a named point of the trunk from `start_s` for `duration_s` [s].

    With `wave_hz > 0` its magnitude follows F (1 - cos(2 pi f (t - start))) / 2,
    smoothly between 0 and F (the paper's time-varying vertical force).
    """

    force_n: tuple[float, float, float]
    start_s: float
    duration_s: float
    point: str = "center"
    wave_hz: float = 0.0

    def active(self, time_s: float) -> bool:
        """Whether the push acts at `time_s`."""
        return self.start_s <= time_s < self.start_s + self.duration_s

    def force_at(self, time_s: float) -> np.ndarray:
        """World-frame force [N] at `time_s` (zero outside the window)."""
        if not self.active(time_s):
            return np.zeros(3)
        scale = 1.0
        if self.wave_hz > 0:
            scale = 0.5 * (1.0 - np.cos(2.0 * np.pi * self.wave_hz * (time_s - self.start_s)))
        return scale * np.asarray(self.force_n)

    @classmethod
    def parse(cls, text: str) -> Push:
        """Parse `FX,FY,FZ@T:DUR[~HZ]` (N, world frame; s, s; optional Hz); raises ValueError."""
        match = _PUSH_SPEC.match(text)
        if not match:
            raise ValueError(f"expected FX,FY,FZ@T:DUR[~HZ] (for example 0,60,0@2:0.1), got {text!r}")
        groups = [g for g in match.groups() if g is not None]
        try:
            numbers = [float(g) for g in groups]
        except ValueError:
            raise ValueError(f"expected numbers in FX,FY,FZ@T:DUR[~HZ], got {text!r}") from None
        fx, fy, fz, start, duration = numbers[:5]
        wave_hz = numbers[5] if len(numbers) > 5 else 0.0
        if not np.all(np.isfinite(numbers)) or start < 0 or duration <= 0 or wave_hz < 0:
            raise ValueError(f"need finite forces, T >= 0, DUR > 0 and HZ >= 0, got {text!r}")
        return cls((fx, fy, fz), start, duration, wave_hz=wave_hz)


@dataclass(frozen=True)
class Drag:
    """Drag to push: a spring from a grabbed point of the trunk (`point_trunk_m`, trunk frame [m]) to a target
    (`target_m`, world [m]) of stiffness `stiffness_n_per_m` [N/m], its force capped at `max_force_n` [N]."""

    point_trunk_m: tuple[float, float, float]
    target_m: tuple[float, float, float]
    stiffness_n_per_m: float
    max_force_n: float

    def force_n(self, point_world_m: np.ndarray) -> np.ndarray:
        """The spring force [N, world] on the grabbed point, now at `point_world_m`."""
        force = self.stiffness_n_per_m * (np.asarray(self.target_m, float) - point_world_m)
        size = float(np.linalg.norm(force))
        return force * (self.max_force_n / size) if size > self.max_force_n else force


@runtime_checkable
class Draggable(Protocol):
    """A simulation that takes drag-to-push springs (the embedded MuJoCo one)."""

    def set_drag(self, drag: Drag | None) -> None:
        """Hold the spring `drag` on the trunk from the next tick (None: let go)."""
        ...

    def drag_arrow(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The spring's grabbed point [m] and force [N] (world) of the last tick, None while nothing is held."""
        ...


@dataclass(frozen=True)
class TruePose:
    """Ground truth of the trunk frame, world: position [m], quaternion wxyz,
    linear velocity [m/s], angular velocity [rad/s]."""

    pos_m: np.ndarray
    quat_wxyz: np.ndarray
    linvel_mps: np.ndarray
    angvel_radps: np.ndarray


@runtime_checkable
class SimExtras(Protocol):
    """The simulation-only side of a robot backend (payload, pushes, truth, reset, world)."""

    def set_payload(self, payload: Payload) -> None:
        """Put `payload` on the trunk (replacing the one there); the controller is not told."""
        ...

    def add_push(self, push: Push) -> None:
        """Schedule `push` (its window is in the simulation's time); raises ValueError for an unknown point."""
        ...

    def true_pose(self) -> TruePose:
        """The trunk's true pose and velocity now."""
        ...

    def true_pose_views(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The same truth for a reader every tick (the recorder), without copies: the pose (7: position [m],
        quaternion wxyz), the velocity (6: linear [m/s], world; angular [rad/s]) and the rotation (3x3) that
        takes that angular velocity to the world frame. They may be views of the simulation's state: read them
        before the next tick and never write them."""
        ...

    def ground_height_m(self, point_m: np.ndarray) -> float:
        """Height of the terrain [m] below a world point."""
        ...

    def reset(self, at: tuple[float, float, float] | None = None) -> RobotState:
        """Back to the standing start, clock at zero, no pushes; returns the new state. `at` = (x [m], y [m],
        yaw [rad]), world: standing there instead (on the terrain below it)."""
        ...

    def set_world(self, world: WorldConfig) -> None:
        """Make the simulation live in `world` (joints, feet, latency, sensors, trunk mass, bumps) from the next
        tick; the controller is not told. Raises RuntimeError where the world is fixed elsewhere (a sim bridge's
        is set where it runs)."""
        ...
