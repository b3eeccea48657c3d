"""The wireless remote's 40 bytes (the SDK's xRockerBtnDataStruct) and the stick mapping."""

from __future__ import annotations

import math
import struct

import pytest

from a1studio.link.remote import BUTTONS, RemoteState, decode_remote, drive_axes, encode_remote, parse_combo


def remote_bytes(buttons: int = 0, lx=0.0, rx=0.0, ry=0.0, l2=0.0, ly=0.0, head=(0x55, 0x51)) -> bytes:
    """The layout written out from the vendor header's offsets: head 0-1, buttons 2-3, lx 4, rx 8, ry 12,
    L2 16, ly 20, 16 unused bytes."""
    data = bytearray(40)
    data[0:2] = bytes(head)
    data[2], data[3] = buttons & 0xFF, buttons >> 8
    for offset, value in ((4, lx), (8, rx), (12, ry), (16, l2), (20, ly)):
        struct.pack_into("<f", data, offset, value)
    return bytes(data)


def test_buttons_come_from_bits_in_the_documented_order():
    assert BUTTONS[5] == "L2" and BUTTONS[9] == "B"
    assert decode_remote(bytes([0, 0, 0x20, 0x02]) + bytes(36)).buttons == {"L2", "B"}  # bits 5 and 9
    assert decode_remote(remote_bytes(0x0001)).buttons == {"R1"}
    assert decode_remote(remote_bytes(0x8000)).buttons == {"left"}
    assert decode_remote(remote_bytes(0xFFFF)).buttons == set(BUTTONS)


def test_sticks_come_from_their_offsets():
    state = decode_remote(remote_bytes(lx=0.25, rx=-0.5, ry=0.75, l2=0.5, ly=-1.0))
    assert (state.lx, state.rx, state.ry, state.l2, state.ly) == (0.25, -0.5, 0.75, 0.5, -1.0)


def test_garbage_sticks_read_centred_or_clipped():
    state = decode_remote(remote_bytes(lx=math.nan, rx=5.0, ry=-math.inf, l2=-0.5))
    assert (state.lx, state.rx, state.ry, state.l2) == (0.0, 1.0, 0.0, 0.0)


def test_encode_is_the_inverse_and_keeps_the_layout():
    state = RemoteState(frozenset({"A", "start", "down"}), lx=0.5, ly=-0.25, rx=0.125, ry=1.0, l2=0.75)
    data = encode_remote(state, head=(0x55, 0x51))
    assert decode_remote(data) == state
    assert data == remote_bytes(1 << 8 | 1 << 2 | 1 << 14, lx=0.5, rx=0.125, ry=1.0, l2=0.75, ly=-0.25)


def test_wrong_length_is_refused():
    with pytest.raises(ValueError, match="39 bytes, expected 40"):
        decode_remote(bytes(39))


def test_combos_parse_with_one_line_errors():
    assert parse_combo("L2+B") == ("L2", "B") and parse_combo("none") == () and parse_combo(" R1 + A ") == ("R1", "A")
    with pytest.raises(ValueError, match="--remote-estop: unknown button 'L3'"):
        parse_combo("L2+L3")
    assert RemoteState(frozenset({"L2", "B", "X"})).holds(("L2", "B"))
    assert not RemoteState(frozenset({"L2"})).holds(("L2", "B")) and not RemoteState(frozenset(BUTTONS)).holds(())


def test_sticks_map_to_forward_left_and_counter_clockwise_with_a_dead_zone():
    assert drive_axes(RemoteState(ly=1.0, lx=1.0, rx=1.0)) == (1.0, -1.0, -1.0)  # up, right, turn right
    assert drive_axes(RemoteState(ly=-0.05, lx=0.07, rx=-0.08)) == (0.0, 0.0, 0.0)  # inside the dead zone
    forward, _, _ = drive_axes(RemoteState(ly=0.54))
    assert forward == pytest.approx((0.54 - 0.08) / 0.92)  # linear from the dead zone's edge
