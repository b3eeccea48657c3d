"""Gait scheduler: a cycle phase, per-leg offsets and the contact schedule.

Each leg's phase is (cycle phase - offset) mod 1; a leg swings while its
phase is below the swing fraction and stands for the rest of the cycle.

- stand: all legs in stance.
- walk: quasi-static, exactly one leg swings at any time, in the order
  FR, FL, RL, RR (around the body, so consecutive swing legs are neighbours
  and the leading pair steps first); walking backward uses the mirror order
  RR, RL, FL, FR, so again the leading legs step first (the forward order
  tips the trunk over the rear when walking backward).
  Between two swings the trunk must be over the intersection of the two
  support triangles, which for neighbouring swing legs is the triangle of the
  two other feet and the body centre. The trunk moves, during each swing,
  in a straight line between the incentres of those intersections (scaled by
  `com_shift`), which stays inside the current support triangle.
- trot: diagonal pairs (FR+RL, FL+RR) swing alternately.

Gait changes (and walk order changes) wait for the next swing boundary, so
no foot is dropped mid-swing. Entering the walk, the trunk first shifts over
the first intersection with all four feet down (a lead-in of a quarter cycle).
The support triangles are laid out on the nominal feet of the robot's model
(`RobotFacts.nominal_feet_xy_m`: under the thigh joints, trunk frame).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from a1studio.control.jit import njit
from a1studio.control.model_facts import default_facts

GAITS = ("stand", "walk", "trot")
_ALL_STANCE = np.ones(4, bool)
_ALL_STANCE.setflags(write=False)
_NO_PROGRESS = np.zeros(4)
_NO_PROGRESS.setflags(write=False)
WALK_ORDER = (0, 1, 3, 2)  # FR, FL, RL, RR
WALK_ORDER_BACKWARD = (2, 3, 1, 0)  # RR, RL, FL, FR


@dataclass(frozen=True)
class GaitPattern:
    """A gait: its name, each leg's phase offset (4,) and the swing fraction of the cycle (0 for stand)."""

    name: str
    offsets: np.ndarray  # (4,) phase offset of each leg
    swing_fraction: float  # 0 for stand

    @property
    def boundaries(self) -> int:
        """Number of swing boundaries per cycle."""
        return 1 if self.swing_fraction <= 0 else int(round(1.0 / self.swing_fraction))


def pattern(name: str, backward: bool = False) -> GaitPattern:
    """The pattern of gait `name` (stand, walk, trot); `backward` selects the walk's mirror order."""
    if name == "stand":
        return GaitPattern("stand", np.zeros(4), 0.0)
    if name == "walk":
        offsets = np.zeros(4)
        for slot, leg in enumerate(WALK_ORDER_BACKWARD if backward else WALK_ORDER):
            offsets[leg] = slot / 4.0
        return GaitPattern("walk", offsets, 0.25)
    if name == "trot":
        return GaitPattern("trot", np.array([0.0, 0.5, 0.5, 0.0]), 0.5)
    raise ValueError(f"unknown gait {name!r} (choose from {', '.join(GAITS)})")


def _incentre(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    la, lb, lc = np.linalg.norm(b - c), np.linalg.norm(a - c), np.linalg.norm(a - b)
    return (la * a + lb * b + lc * c) / (la + lb + lc)


def walk_transition_points(order: tuple[int, ...], feet_xy_m: np.ndarray) -> np.ndarray:
    """(4, 2) trunk offsets at the start of each walk slot (body frame, m), feet at `feet_xy_m` (4, 2).

    Slot k starts when leg order[k-1] lands and order[k] lifts; the
    safe region is the triangle of the two other feet and the body centre.
    """
    points = np.zeros((4, 2))
    for slot in range(4):
        leaving, lifting = order[slot - 1], order[slot]
        others = [leg for leg in range(4) if leg not in (leaving, lifting)]
        points[slot] = _incentre(feet_xy_m[others[0]], feet_xy_m[others[1]], np.zeros(2))
    return points


@njit
def leg_schedule(phase: float, offsets: np.ndarray, swing_fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """Each leg's contact (4,) bool and swing progress (4,) in [0, 1) at cycle `phase`: a leg swings for
    the first `swing_fraction` of its own phase (phase - offset) mod 1."""
    contact = np.empty(4, np.bool_)
    progress = np.empty(4)
    for leg in range(4):
        leg_phase = (phase - offsets[leg]) % 1.0
        contact[leg] = leg_phase >= swing_fraction
        progress[leg] = 0.0 if contact[leg] else leg_phase / swing_fraction
    return contact, progress


def smoothstep(u: float) -> float:
    """0 -> 1 with zero slope at both ends, for u in [0, 1]."""
    u = min(max(u, 0.0), 1.0)
    return 0.5 - 0.5 * math.cos(math.pi * u)


@dataclass
class GaitState:
    """The schedule at one tick: contact (4,) bool, swing_progress (4,) in [0, 1]
    for swinging legs, swing_duration_s and stance_duration_s of the gait, and
    the trunk offset (2,) [m, body frame] the walk asks for."""

    contact: np.ndarray
    swing_progress: np.ndarray
    swing_duration_s: float
    stance_duration_s: float
    com_offset_m: np.ndarray
    gait: str
    lead_in: bool = False  # walk lead-in: all four feet down while the trunk shifts


class GaitScheduler:
    """The contact schedule over time: cycle phase, gait changes at swing boundaries, the walk's trunk shift."""

    def __init__(self, walk_period_s: float = 1.2, trot_period_s: float = 0.36, feet_xy_m: np.ndarray | None = None):
        """`feet_xy_m` (4, 2): the nominal feet, trunk frame [m] (default: those of models/a1.xml)."""
        self.feet_xy_m = default_facts().nominal_feet_xy_m if feet_xy_m is None else np.asarray(feet_xy_m)
        self.walk_period_s = walk_period_s
        self.trot_period_s = trot_period_s
        self.current = pattern("stand")
        self.requested = "stand"
        self.phase = 0.0
        self._lead_in_s = 0.0  # time left in the walk lead-in
        self._offset_from = np.zeros(2)
        self._offset = np.zeros(2)
        self._ramp_s = 0.0  # time left in a return-to-centre ramp
        self._ramp_total_s = 0.0
        self._transitions = walk_transition_points(WALK_ORDER, self.feet_xy_m)
        self._transition_list = self._transitions.tolist()
        self.backward = False
        self._requested_backward = False
        self.com_shift = 0.5

    def period_s(self) -> float:
        """The cycle period [s] of the current gait."""
        return self.walk_period_s if self.current.name == "walk" else self.trot_period_s

    def request(self, gait: str, backward: bool = False) -> None:
        """Ask for a gait; `backward` picks the walk order for walking backward."""
        if gait not in GAITS:
            raise ValueError(f"unknown gait {gait!r} (choose from {', '.join(GAITS)})")
        self.requested = gait
        self._requested_backward = backward

    def reset(self) -> None:
        """Back to standing at phase 0."""
        self.current, self.requested, self.phase = pattern("stand"), "stand", 0.0
        self._lead_in_s = self._ramp_s = 0.0
        self._offset = np.zeros(2)

    def _switch(self, gait: str) -> None:
        previous = self.current.name
        self.backward = self._requested_backward
        self.current = pattern(gait, self.backward)
        self._transitions = walk_transition_points(WALK_ORDER_BACKWARD if self.backward else WALK_ORDER, self.feet_xy_m)
        self._transition_list = self._transitions.tolist()
        self.phase = 0.0
        if gait == "walk":
            self._lead_in_s = self.walk_period_s / 4.0
            self._offset_from = self._offset.copy()
        elif previous == "walk" or np.any(self._offset != 0):
            self._ramp_total_s = self._ramp_s = self.walk_period_s / 4.0
            self._offset_from = self._offset.copy()

    def step(self, dt_s: float) -> GaitState:
        """Advance by dt_s and return the schedule for the new tick."""
        order_change = self.current.name == "walk" and self._requested_backward != self.backward
        if self.requested != self.current.name or order_change:
            if self.current.name == "stand" or self._at_boundary(dt_s):
                self._switch(self.requested)
        if self._lead_in_s > 0:
            self._lead_in_s = max(self._lead_in_s - dt_s, 0.0)
            blend = smoothstep(1.0 - self._lead_in_s / (self.walk_period_s / 4.0))
            target = self.com_shift * self._transitions[0]
            self._offset = (1 - blend) * self._offset_from + blend * target
            return self._state(_ALL_STANCE, _NO_PROGRESS, lead_in=True)
        swing_fraction = self.current.swing_fraction
        if swing_fraction > 0:
            self.phase = (self.phase + dt_s / self.period_s()) % 1.0
            contact, progress = leg_schedule(self.phase, self.current.offsets, swing_fraction)
        else:
            contact, progress = _ALL_STANCE, _NO_PROGRESS
        if self.current.name == "walk":
            slot = int(self.phase * 4) % 4
            u = smoothstep(self.phase * 4 - slot)
            (sx, sy), (ex, ey) = self._transition_list[slot], self._transition_list[(slot + 1) % 4]
            self._offset = np.array(
                [self.com_shift * ((1 - u) * sx + u * ex), self.com_shift * ((1 - u) * sy + u * ey)]
            )
        elif self._ramp_s > 0:
            self._ramp_s = max(self._ramp_s - dt_s, 0.0)
            self._offset = (1 - smoothstep(1 - self._ramp_s / self._ramp_total_s)) * self._offset_from
        elif self._offset[0] != 0.0 or self._offset[1] != 0.0:
            self._offset = np.zeros(2)
        return self._state(contact, progress)

    def _at_boundary(self, dt_s: float) -> bool:
        """True when the next step would cross a swing boundary (all swings landing)."""
        n = self.current.boundaries
        return int((self.phase + dt_s / self.period_s()) * n) != int(self.phase * n) or self.phase == 0.0

    def _state(self, contact: np.ndarray, progress: np.ndarray, lead_in: bool = False) -> GaitState:
        fraction = self.current.swing_fraction
        period = self.period_s()
        return GaitState(
            contact=contact,
            swing_progress=progress,
            swing_duration_s=fraction * period,
            stance_duration_s=(1 - fraction) * period if fraction > 0 else period,
            com_offset_m=self._offset,
            gait=self.current.name,
            lead_in=lead_in,
        )
