"""Recordings: a scenario written to MCAP and read back with the `mcap` reader, `info`, exact re-simulation,
export, and clear errors for broken files (real MuJoCo, real writer process, the real CLI)."""

from __future__ import annotations

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import msgspec
import numpy as np
import pytest
from mcap.reader import make_reader

from a1studio.params import ParamStore, load_preset
from a1studio.record.channels import EVENT_CHANNELS, TICK_CHANNELS
from a1studio.record.reader import RecordingError, read_recording
from a1studio.record.recorder import RecordConfig
from a1studio.record.resim import ResimRequest, resim
from a1studio.session import Session, SessionConfig
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig

SCENARIO = ["--gait", "walk", "--vx", "0.1", "--payload", "6", "--controller", "adaptive", "--duration", "10"]


def a1studio(*args: str, check: bool = True) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, "-m", "a1studio.cli", *args], capture_output=True, text=True, timeout=900)
    if check and done.returncode != 0:
        raise AssertionError(f"a1studio {' '.join(args)} exited {done.returncode}: {done.stderr}")
    return done


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """`a1studio scenario ... --duration 10 --record r.mcap`, once for the module."""
    path = tmp_path_factory.mktemp("rec") / "r.mcap"
    a1studio("scenario", *SCENARIO, "--record", str(path), "--json")
    return path


def test_scenario_recording_opens_with_mcap_and_holds_every_channel(recorded):
    with recorded.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
        for channel in TICK_CHANNELS:
            assert abs(counts[channel.topic] - 10_000) <= 1, (channel.topic, counts[channel.topic])
        assert counts["/events/payload"] == 1 and counts["/inputs"] == 1 and counts["/run"] == 1
        schemas = {
            summary.channels[c].topic: summary.schemas[summary.channels[c].schema_id].name for c in summary.channels
        }
        assert schemas["/trunk/pose"] == "foxglove.PoseInFrame" and schemas["/tf"] == "foxglove.FrameTransforms"
        last: dict[str, int] = {}
        for _, mcap_channel, message in reader.iter_messages(log_time_order=False):
            assert message.log_time > last.get(mcap_channel.topic, -1), mcap_channel.topic
            last[mcap_channel.topic] = message.log_time
        pose = next(m for _, c, m in reader.iter_messages(topics=["/trunk/pose"]))
        pose_json = json.loads(pose.data)
        assert pose_json["frame_id"] == "world" and 0.2 < pose_json["pose"]["position"]["z"] < 0.35

    # The controller's internals are there, with units in their names, and they did something.
    recording = read_recording(recorded, ["/controller/l1", "/command"])
    l1 = recording.table("/controller/l1")
    assert l1["theta_hat_z_mps2"][-1] < -1.0 and l1["u2_z_mps2"][-1] > 1.0  # 6 kg unknown to the controller
    command = recording.table("/command")
    assert set(command["cmd_gait"]) == {"walk"} and set(command["cmd_source"]) == {"scenario"}


def test_info_lists_the_recording(recorded):
    done = a1studio("info", str(recorded), "--json")
    info = json.loads(done.stdout)
    assert abs(info["duration_s"] - 10.0) < 0.01
    assert set(info["channels"]) >= {c.topic for c in TICK_CHANNELS} | {"/events/payload", "/inputs"}
    assert [e["channel"] for e in info["events"]] == ["/events/payload"]
    assert info["events"][0]["mass_kg"] == 6.0 and info["resimulable"]
    text = a1studio("info", str(recorded)).stdout
    assert "/controller/l1" in text and "10000 messages" in text


def test_info_into_a_closed_pipe_stops_quietly(recorded):
    """`a1studio info FILE | head`: a reader that went away ends the command with SIGPIPE's status and no
    traceback (the pipe's read end is closed before the command writes)."""
    process = subprocess.Popen(
        [sys.executable, "-m", "a1studio.cli", "info", str(recorded)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert process.stdout is not None
    process.stdout.close()
    _, err = process.communicate(timeout=120)
    assert process.returncode == 128 + signal.SIGPIPE and err == b"", err.decode()


def test_resim_reproduces_the_trajectory_and_a_changed_gain_differs(recorded, tmp_path):
    same = json.loads(a1studio("resim", str(recorded), "--out", str(tmp_path / "same.mcap"), "--json").stdout)
    assert same["max_deviation_m"] < 1e-9 and same["ticks_compared"] == 10_000
    changed = json.loads(a1studio("resim", str(recorded), "--set", "pd.kp_z=60", "--json").stdout)
    assert changed["max_deviation_m"] > 1e-4
    out = Path(changed["out"])
    assert out.is_file() and out != recorded
    assert read_recording(out).header["values_at_start"]["pd.kp_z"] == 60.0


def test_a_studio_session_recorded_mid_run_resimulates_exactly(tmp_path):
    """Inputs from other threads land wherever the loop is; the recording started after the session did."""
    session = Session(
        MujocoRobot(SimConfig()), ParamStore(load_preset("iros2021")), SessionConfig(paced=True, speed=4.0)
    )
    path = tmp_path / "session.mcap"
    with session:
        time.sleep(0.2)
        session.start_recording(RecordConfig(path), preset="iros2021")
        session.set_param("command.gait", "walk", "page")
        session.set_param("command.vx_mps", 0.1, "keyboard")
        time.sleep(0.4)
        session.set_param("l1.adaptive", True, "page")
        time.sleep(0.2)
        session.set_param("payload.mass_kg", 6.0, "page")
        time.sleep(0.2)
        session.push("left")
        time.sleep(0.3)
        session.reset_adaptation()
        session.estop("test")
        time.sleep(0.1)
        session.arm()
        time.sleep(0.3)
    recording = read_recording(path, None)
    assert recording.header["start_tick"] > 0 and recording.header["inputs_before"]
    kinds = [e["kind"] for e in recording.inputs()]
    for kind in ("params", "push", "reset_adaptation", "armed", "arm"):
        assert kind in kinds
    channels = {e["channel"] for e in recording.events()}
    assert channels >= {
        "/events/param_change",
        "/events/adaptive",
        "/events/payload",
        "/events/push",
        "/events/reset",
        "/events/arming",
    }
    result = resim(path, ResimRequest(tmp_path / "again.mcap"))
    assert result["max_deviation_m"] < 1e-9 and result["ticks_compared"] == len(recording.table("/trunk/pose"))
    held = recording.table("/loop")["armed"]
    assert held.min() == 0.0 and held.max() == 1.0  # the e-stop's damping ticks are in it


def test_export_csv_round_trips_the_numbers(recorded, tmp_path):
    done = a1studio("export", str(recorded), "--csv", str(tmp_path / "csv"))
    files = {Path(p).name for p in json.loads(done.stdout)["files"]}
    assert {"controller.l1.csv", "trunk.pose.csv", "events.payload.csv"} <= files
    with (tmp_path / "csv" / "controller.l1.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 10_000
    with recorded.open("rb") as f:  # the raw messages, decoded independently of a1studio's reader
        raw = [msgspec.json.decode(m.data) for _, _, m in make_reader(f).iter_messages(topics=["/controller/l1"])]
    for i in (0, 4321, 9999):
        for name, value in raw[i].items():
            assert float(rows[i][name]) == value, (i, name)
    with (tmp_path / "csv" / "trunk.pose.csv").open() as f:
        pose = list(csv.DictReader(f))
    table = read_recording(recorded, ["/trunk/pose"]).table("/trunk/pose")
    assert float(pose[5000]["true_pos_x_m"]) == table["true_pos_x_m"][5000]
    assert float(pose[5000]["log_time_s"]) == table.log_time_s[5000]


def test_export_parquet_round_trips_the_numbers(recorded, tmp_path):
    import pyarrow.parquet as pq  # a test dependency (the [test] extra): missing, the test fails

    a1studio("export", str(recorded), "--parquet", str(tmp_path / "pq"))
    table = pq.read_table(tmp_path / "pq" / "joints.state.parquet").to_pydict()
    joints = read_recording(recorded, ["/joints/state"]).table("/joints/state")
    assert np.array_equal(np.array(table["q_FR_calf_rad"]), joints["q_FR_calf_rad"])


@pytest.mark.parametrize("damage", ["truncated", "corrupt"])
def test_a_broken_file_is_one_line_naming_the_file_and_offset(recorded, tmp_path, damage):
    broken = tmp_path / f"{damage}.mcap"
    data = bytearray(recorded.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    else:
        middle = len(data) // 2
        data[middle : middle + 64] = bytes(64)
    broken.write_bytes(bytes(data))
    for command in (
        ["info", str(broken)],
        ["resim", str(broken)],
        ["export", str(broken), "--csv", str(tmp_path / "x")],
    ):
        done = a1studio(*command, check=False)
        assert done.returncode == 2, command
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
        assert str(broken) in lines[0] and "at byte" in lines[0]
        offset = int(lines[0].split("at byte ")[1].split()[0])
        assert 0 < offset <= len(data)
    with pytest.raises(RecordingError, match=damage):
        read_recording(broken)


def test_recording_of_a_nan_stays_json():
    """A number that is not finite is written as null (JSON has no NaN) and read back as NaN."""
    from a1studio.record.encode import encode_event

    assert msgspec.json.decode(encode_event({"x": math.nan, "y": [1.0, math.inf]})) == {"x": None, "y": [1.0, None]}


def test_bad_record_path_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    done = a1studio("scenario", "--duration", "0.1", "--record", str(blocker / "r.mcap"), check=False)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "r.mcap" in done.stderr.strip().splitlines()[-1]


def test_every_event_channel_has_a_schema():
    from a1studio.record.channels import event_schema_json, schema_json

    for topic in EVENT_CHANNELS:
        assert json.loads(event_schema_json(topic))["properties"]["tick"] == {"type": "integer"}
    for channel in TICK_CHANNELS:
        assert json.loads(schema_json(channel))["type"] == "object"


@pytest.mark.parametrize("wait", [True, False])
def test_a_full_ring_waits_for_the_writer_in_a_headless_run_and_drops_rows_in_a_real_time_one(tmp_path, wait):
    """A ring of 4 rows: the writer sleeps 5 ms whenever it has caught up, the loop fills the ring meanwhile."""
    from a1studio.scenarios import Scenario, run_scenario

    path = tmp_path / "r.mcap"
    result = run_scenario(Scenario(duration_s=1.0), record=RecordConfig(path, ring_rows=4, real_time=not wait))
    dropped = result["record"]["dropped"]
    rows = read_recording(path, ()).channels["/loop"].messages
    if wait:
        assert dropped == 0 and rows == 1000
    else:
        assert dropped > 0 and rows == 1000 - dropped
        said = [e["text"] for e in read_recording(path, ["/events/recorder"]).events()]
        assert said and "fell behind" in said[0], said


@pytest.mark.skipif(not hasattr(os, "getpriority"), reason="POSIX priorities")
def test_the_writer_of_a_real_time_loop_yields_the_cpu_and_a_headless_one_does_not(tmp_path):
    from a1studio.record.header import run_header
    from a1studio.record.recorder import REAL_TIME_WRITER_NICE, Recorder

    ours = os.getpriority(os.PRIO_PROCESS, 0)
    for real_time, expected in ((True, min(ours + REAL_TIME_WRITER_NICE, 19)), (False, ours)):
        header = run_header("test", 0.001, "sim", {}, sim=None, embedded=False, record_every=1)
        recorder = Recorder(RecordConfig(tmp_path / f"{real_time}.mcap", real_time=real_time), header, 0.001)
        try:
            assert os.getpriority(os.PRIO_PROCESS, recorder._process.pid) == expected
        finally:
            recorder.close()


def test_bench_measures_what_recording_costs_the_loop():
    done = a1studio("bench", "--only", "record", "--quick", "--json")
    figures = json.loads(done.stdout)
    assert set(figures) == {
        "record_overhead_frac",
        "record_overhead_frac_200hz",
        "record_tick_us_p50",
        "record_capture_us_p50",
        "record_run_overhead_frac",
        "record_writer_cpu_us_per_tick",
        "record_bytes_per_tick",
    }
    assert all(math.isfinite(v) for v in figures.values())
    assert 0 < figures["record_capture_us_p50"] < figures["record_tick_us_p50"]
    assert 500 < figures["record_bytes_per_tick"] < 20_000  # JSON rows of 263 numbers, zstd-compressed
