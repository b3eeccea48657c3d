"""The A1 low-level codec against the datagrams the vendor's own library produced and accepted.

`tests/data/a1_wire_vectors.json` is a copy of `shared/a1_wire/vectors.json`
(SDK 3.3.4, x86-64; byte-identical with 3.2, 3.3.1 and 3.3.3): commands with
the exact 610 bytes the SDK sent, states with what the SDK decoded, and
datagrams it dropped. The fixed-point rules and the CRC are also checked
against the README's statements and a bit-serial CRC written from its
pseudo-code.
"""

from __future__ import annotations

import json
import math
import random
import struct
from pathlib import Path

import numpy as np
import pytest

from a1studio.link import a1_wire as w

VECTORS = json.loads((Path(__file__).parent / "data" / "a1_wire_vectors.json").read_text())
NOT_FROM_GETRECV = {"footForceEst", "crc"}  # GetRecv never writes these; the codec returns the wire's bytes


def command_fields(case: dict) -> dict:
    return {k: v for k, v in case.items() if k not in ("wire_hex", "note")}


def assert_same(got, want, path: str = "") -> None:
    """Integers exactly, floats to a relative 1e-6 (the project's check), key for key."""
    if isinstance(want, dict):
        assert set(got) == set(want), path
        for key in want:
            if path or key not in NOT_FROM_GETRECV:
                assert_same(got[key], want[key], f"{path}.{key}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), path
        for i, (g, v) in enumerate(zip(got, want, strict=True)):
            assert_same(g, v, f"{path}[{i}]")
    elif isinstance(want, float):
        assert isinstance(got, float) and (got == want or abs(got - want) <= 1e-6 * abs(want)), (path, got, want)
    else:
        assert type(got) is type(want) and got == want, (path, got, want)


@pytest.mark.parametrize("case", VECTORS["cmd"], ids=[c["note"][:40] for c in VECTORS["cmd"]])
def test_every_command_vector_byte_for_byte(case):
    assert w.encode_cmd(command_fields(case)).hex() == case["wire_hex"]


@pytest.mark.parametrize("case", VECTORS["state"], ids=[c["note"][:40] for c in VECTORS["state"]])
def test_every_state_vector_field_for_field(case):
    data = bytes.fromhex(case["wire_hex"])
    decoded = w.decode_state(data)
    assert_same(decoded, case["decoded"])
    assert decoded["crc"] == int.from_bytes(data[-4:], "little")
    assert decoded["footForceEst"] == list(struct.unpack_from("<4h", data, 711))


@pytest.mark.parametrize(
    "case",
    VECTORS["state_bad_crc"] + VECTORS["state_bad_size"],
    ids=[c["note"][:40] for c in VECTORS["state_bad_crc"] + VECTORS["state_bad_size"]],
)
def test_datagrams_the_contract_rejects_raise_wire_error(case):
    data = bytes.fromhex(case["wire_hex"])
    expected = "bad CRC" if len(data) == w.STATE_BYTES else f"{len(data)} bytes, expected 771"
    with pytest.raises(w.WireError, match=expected):
        w.decode_state(data)


def test_the_robot_side_reads_back_what_the_sdk_sent_and_writes_what_it_accepted():
    for case in VECTORS["cmd"]:
        wire = bytes.fromhex(case["wire_hex"])
        assert w.encode_cmd(w.decode_cmd(wire)) == wire, case["note"]
    for case in VECTORS["state"]:
        wire = bytes.fromhex(case["wire_hex"])
        assert w.encode_state(w.decode_state(wire)) == wire, case["note"]


def crc_bitwise(data: bytes, words: int) -> int:
    """The README's bit-serial CRC, word by word, most significant bit first."""
    crc = 0xFFFFFFFF
    for (word,) in struct.iter_unpack("<I", data[: 4 * words]):
        for bit in range(31, -1, -1):
            top = crc >> 31
            crc = (crc << 1) & 0xFFFFFFFF
            if top ^ ((word >> bit) & 1):
                crc ^= 0x04C11DB7
    return crc


def test_crc_matches_the_bit_serial_definition_and_the_known_answers():
    assert w.crc32_words(bytes(606), 151) == crc_bitwise(bytes(606), 151) == 0xC0038EC9
    assert w.crc32_words(bytes(767), 191) == crc_bitwise(bytes(767), 191) == 0xC54DCDDD
    rng = random.Random(7)
    for n in (1, 2, 37, 151, 191):
        data = rng.randbytes(4 * n)
        assert w.crc32_words(data, n) == crc_bitwise(data, n)


def test_the_crc_leaves_the_last_bytes_before_it_unprotected():
    wire = bytearray(bytes.fromhex(VECTORS["state"][1]["wire_hex"]))
    wire[765] ^= 0xFF  # inside reserve, outside the CRC span (bytes 0-763)
    assert (
        w.decode_state(bytes(wire))["reserve"]
        != w.decode_state(bytes.fromhex(VECTORS["state"][1]["wire_hex"]))["reserve"]
    )
    wire[763] ^= 0x01  # the first reserve byte is protected
    with pytest.raises(w.WireError, match="bad CRC"):
        w.decode_state(bytes(wire))


@pytest.mark.parametrize(
    ("value", "scale", "wire"),
    [
        (0.0039062499, 256, 1),  # rounded to float32 first: exactly 1/256
        (0.003, 256, 0),
        (-0.003, 256, 0),  # truncated toward zero
        (-0.00390625, 256, 0xFFFF),
        (1.999, 256, 511),
        (128.0, 256, 0x8000),
        (200.0, 256, 0xC800),
        (-200.0, 256, 0x3800),  # wraps, does not saturate
        (2048.0, 32, 0x0000),
        (-1.0, 32, 0xFFE0),
        (8388608.0, 256, 0),
        (-8388609.0, 256, 0),  # scaled outside (-2^31, 2^31): x86-64 gives 0x80000000
        (math.nan, 16, 0),
        (math.inf, 16, 0),
        (-math.inf, 32, 0),
        (3.4e38, 256, 0),
    ],
)
def test_fixed_point_follows_the_vendor_rules(value, scale, wire):
    assert int(w.fixed16([value], scale)[0]) == wire
    field = {256: "tau", 32: "Kp", 16: "Kd"}[scale]
    offset = 10 + {"tau": 9, "Kp": 11, "Kd": 13}[field]
    data = w.encode_cmd({"motorCmd": [{field: value}]})
    assert struct.unpack_from("<H", data, offset)[0] == wire


def test_q_and_dq_are_float32_bit_copies_without_clamping():
    data = w.encode_cmd({"motorCmd": [{"q": -0.0, "dq": 1e39}, {"q": w.POS_STOP_F, "dq": w.VEL_STOP_F}]})
    assert struct.unpack_from("<I", data, 11)[0] == 0x80000000  # -0.0 keeps its sign bit
    assert struct.unpack_from("<f", data, 15)[0] == math.inf  # a double beyond float32 becomes inf, as in C
    assert struct.unpack_from("<II", data, 37 + 1) == (0x4EFFD2B9, 0x467A0000)


def test_init_cmd_is_the_sdk_default_and_passive():
    data = w.encode_cmd(w.init_cmd())
    assert data.hex() == VECTORS["cmd"][0]["wire_hex"]  # the vector of InitCmdData's defaults
    decoded = w.decode_cmd(data)
    assert all(m["Kp"] == m["Kd"] == m["tau"] == 0.0 and m["mode"] == w.MODE_SERVO for m in decoded["motorCmd"])


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ("not a dict", "expected a dict"),
        ({"motorcmd": []}, "unknown field"),
        ({"motorCmd": [{"kp": 1.0}]}, r"motorCmd\[0\]: unknown field"),
        ({"motorCmd": [{"mode": 256}]}, r"motorCmd\[0\].mode: expected an integer 0..255"),
        ({"motorCmd": [{"q": "zero"}]}, "must be numbers"),
        ({"motorCmd": [{}] * 21}, "at most 20"),
        ({"SN": -1}, "SN: expected an integer"),
        ({"led": [{"r": 300}]}, r"led\[0\]"),
        ({"motorCmd": [{"reserve": [1, 2]}]}, "expected 3 words"),
    ],
)
def test_bad_command_fields_raise_a_clear_wire_error(fields, message):
    with pytest.raises(w.WireError, match=message):
        w.encode_cmd(fields)


def test_the_robot_side_rejects_bad_commands():
    wire = bytearray(bytes.fromhex(VECTORS["cmd"][2]["wire_hex"]))
    with pytest.raises(w.WireError, match="609 bytes, expected 610"):
        w.decode_cmd(bytes(wire[:-1]))
    wire[20] ^= 0x10
    with pytest.raises(w.WireError, match="bad CRC"):
        w.decode_cmd(bytes(wire))
    with pytest.raises(w.WireError, match="expected bytes"):
        w.decode_state("771 characters")  # type: ignore[arg-type]


def test_robot_side_state_saturates_int16_readings():
    wire = w.encode_state({"motorState": [{"tauEst": 500.0, "ddq": -1e9}], "footForce": [40000, -5.6, 2.4, math.nan]})
    decoded = w.decode_state(wire)
    assert decoded["motorState"][0]["tauEst"] == 32767 / 256 and decoded["motorState"][0]["ddq"] == -32768.0
    assert decoded["footForce"] == [32767, -6, 2, 0]
    np.testing.assert_array_equal(decoded["imu"]["quaternion"], [0.0] * 4)
