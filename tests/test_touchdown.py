"""Early touchdown: which swing legs count as standing, and for how long."""

import numpy as np

from a1studio.control.gait import GaitState
from a1studio.control.touchdown import TOUCHDOWN_FORCE_N, TOUCHDOWN_MIN_PROGRESS, EarlyTouchdown


def _gait(contact, progress):
    return GaitState(
        contact=np.array(contact, bool),
        swing_progress=np.array(progress, float),
        swing_duration_s=0.3,
        stance_duration_s=0.9,
        com_offset_m=np.zeros(2),
        gait="walk",
    )


def test_a_loaded_foot_late_in_its_swing_stands_until_its_stance_begins():
    touchdown = EarlyTouchdown()
    loaded = np.full(4, TOUCHDOWN_FORCE_N + 1.0)
    late = TOUCHDOWN_MIN_PROGRESS + 0.1
    assert touchdown.apply(_gait([0, 1, 1, 1], [late, 0, 0, 0]), loaded).contact.tolist() == [True] * 4
    # Stays standing for the rest of the swing even when the sensor dips ...
    assert touchdown.apply(_gait([0, 1, 1, 1], [late + 0.1, 0, 0, 0]), np.zeros(4)).contact[0]
    # ... and the latch clears once the schedule has it down, so its next swing lifts.
    touchdown.apply(_gait([1, 1, 1, 1], [0, 0, 0, 0]), loaded)
    assert not touchdown.apply(_gait([0, 1, 1, 1], [0.1, 0, 0, 0]), np.zeros(4)).contact[0]


def test_a_lifting_or_brushing_foot_keeps_swinging():
    touchdown = EarlyTouchdown()
    early, late = TOUCHDOWN_MIN_PROGRESS - 0.1, TOUCHDOWN_MIN_PROGRESS + 0.1
    lifting = touchdown.apply(_gait([0, 1, 1, 1], [early, 0, 0, 0]), np.full(4, 100.0))
    brushing = touchdown.apply(_gait([0, 1, 1, 1], [late, 0, 0, 0]), np.full(4, TOUCHDOWN_FORCE_N - 1.0))
    assert not lifting.contact[0] and not brushing.contact[0]
