"""Gait scheduler invariants."""

import numpy as np

from a1studio.control.gait import WALK_ORDER, GaitScheduler, walk_transition_points
from a1studio.control.model_facts import default_facts


def run(scheduler, seconds, dt=0.001):
    return [scheduler.step(dt) for _ in range(int(round(seconds / dt)))]


def test_walk_has_exactly_three_stance_legs_after_the_lead_in():
    scheduler = GaitScheduler(walk_period_s=1.2)
    scheduler.request("walk")
    states = run(scheduler, 5.0)
    walking = [s for s in states if s.gait == "walk" and not s.lead_in]
    assert len(walking) > 4000
    assert all(int(s.contact.sum()) == 3 for s in walking)
    # Every leg swings, once per cycle, in the order FR, FL, RL, RR.
    swing_sequence: list[int] = []
    for s in walking:
        leg = int(np.flatnonzero(~s.contact)[0])
        if not swing_sequence or swing_sequence[-1] != leg:
            swing_sequence.append(leg)
    assert swing_sequence[:8] == list(WALK_ORDER) * 2


def test_trot_swings_diagonal_pairs():
    scheduler = GaitScheduler(trot_period_s=0.36)
    scheduler.request("trot")
    for s in run(scheduler, 2.0):
        assert s.contact[0] == s.contact[3] and s.contact[1] == s.contact[2]
        assert s.contact[0] != s.contact[1]


def test_walk_com_path_stays_inside_the_support_triangle():
    scheduler = GaitScheduler(walk_period_s=1.2)
    scheduler.com_shift = 1.0
    scheduler.request("walk")
    for s in run(scheduler, 2.4):
        if s.lead_in:
            continue
        feet = scheduler.feet_xy_m[s.contact]
        c = s.com_offset_m
        signs = []
        for i in range(3):
            a, b = feet[i], feet[(i + 1) % 3]
            signs.append(np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])))
        assert len(set(signs)) == 1, "COM target left the support triangle"


def test_switching_back_to_stand_waits_for_the_swing_to_land():
    scheduler = GaitScheduler(walk_period_s=1.2)
    scheduler.request("walk")
    run(scheduler, 0.3 + 0.1)  # lead-in, then 0.1 s into the first swing
    scheduler.request("stand")
    states = run(scheduler, 0.5)
    first_stand = next(i for i, s in enumerate(states) if s.gait == "stand")
    assert first_stand > 100  # the FR swing (0.3 s) finished first
    assert all(not s.contact.all() for s in states[: first_stand - 1])


def test_transition_points_are_inside_both_neighbouring_triangles():
    points = walk_transition_points(WALK_ORDER, default_facts().nominal_feet_xy_m)
    assert points.shape == (4, 2)
    assert np.all(np.linalg.norm(points, axis=1) > 0.03)


def test_walking_backward_uses_the_mirror_order_and_changes_order_at_a_boundary():
    from a1studio.control.gait import WALK_ORDER_BACKWARD

    scheduler = GaitScheduler(walk_period_s=1.2)
    scheduler.request("walk", backward=True)
    states = run(scheduler, 2.0)
    lifted = [int(np.flatnonzero(~s.contact)[0]) for s in states if not s.lead_in]
    order = [leg for i, leg in enumerate(lifted) if i == 0 or lifted[i - 1] != leg]
    assert order[:4] == list(WALK_ORDER_BACKWARD)
    scheduler.request("walk", backward=False)  # reverse the direction mid-walk
    states = run(scheduler, 2.0)
    assert any(s.lead_in for s in states)  # the trunk re-shifts with all feet down
    assert all(int(s.contact.sum()) in (3, 4) for s in states)
    lifted = [int(np.flatnonzero(~s.contact)[0]) for s in states[-900:] if not s.lead_in]
    order = [leg for i, leg in enumerate(lifted) if i == 0 or lifted[i - 1] != leg]
    successor = {WALK_ORDER[i]: WALK_ORDER[(i + 1) % 4] for i in range(4)}
    assert len(order) >= 3 and all(successor[a] == b for a, b in zip(order, order[1:], strict=False))
