"""The studio's sessions folder: a recording rotates into parts that each re-simulate on their own, and the folder
stays under its size cap, oldest recordings first, never the one being written (real MuJoCo, real writer)."""

from __future__ import annotations

import datetime
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from studio_fixture import wait_until

from a1studio.params import ParamStore, load_preset
from a1studio.processes import free_port
from a1studio.record.reader import read_recording
from a1studio.record.recorder import RecordConfig
from a1studio.record.resim import ResimRequest, resim
from a1studio.record.sessions import MIB, SessionsFolder
from a1studio.session import Session, SessionConfig
from a1studio.sim.mujoco_robot import MujocoRobot, SimConfig


def test_a_rotated_part_holds_the_inputs_before_it_and_resimulates_exactly(tmp_path):
    """A part is about one MCAP chunk here (200 kB): the inputs all land in the first part, taken at tick 0."""
    path = tmp_path / "session.mcap"
    session = Session(MujocoRobot(SimConfig()), ParamStore(load_preset("iros2021")), SessionConfig(paced=False))
    session.start_recording(RecordConfig(path, max_file_bytes=200_000))
    session.set_param("command.gait", "walk", "page")
    session.set_param("command.vx_mps", 0.15, "keyboard")
    session.set_param("l1.adaptive", True, "page")
    session.set_param("payload.mass_kg", 4.0, "page")
    with session:
        wait_until(lambda: path.with_name("session.part3.mcap").exists(), timeout_s=300, what="the third part")
    first, second, third = (
        read_recording(path.with_name(name), ["/inputs", "/trunk/pose"])
        for name in ("session.mcap", "session.part2.mcap", "session.part3.mcap")
    )
    assert [r.header.get("part") for r in (first, second, third)] == [1, 2, 3]
    assert first.table("/trunk/pose").log_time_s[-1] < second.table("/trunk/pose").log_time_s[0]  # it goes on
    changed = {k for entry in second.inputs() if entry["kind"] == "params" for k in entry["data"]["values"]}
    assert {"command.gait", "command.vx_mps", "l1.adaptive", "payload.mass_kg"} <= changed
    assert second.inputs() == first.inputs() and third.inputs()[: len(second.inputs())] == second.inputs()
    said = [e["text"] for e in read_recording(second.path, ["/events/recorder"]).events()]
    assert said == ["part 2: the recording goes on from session.mcap"]
    result = resim(second.path, ResimRequest(tmp_path / "again.mcap"))
    assert result["max_deviation_m"] < 1e-9 and result["ticks_compared"] == len(second.table("/trunk/pose"))


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def test_a_studio_killed_mid_session_leaves_a_finished_recording_and_no_writer(tmp_path):
    """SIGKILL gives the studio no chance to finish its file: its writer process does, and then exits."""
    argv = [
        sys.executable,
        "-m",
        "a1studio.cli",
        "serve",
        "--port",
        str(free_port()),
        "--sessions-dir",
        str(tmp_path),
        "--record-every",
        "1",
    ]
    proc = subprocess.Popen(
        argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, start_new_session=True
    )  # the studio and its writer in a group of their own
    try:
        assert proc.stdout is not None
        path = None
        for line in proc.stdout:
            if line.startswith("Recording this session to "):
                path = Path(line.split(" to ", 1)[1].strip())
            if line.startswith("A1 Studio on"):
                break
        assert path is not None, "serve did not say where it records"
        wait_until(lambda: path.exists() and path.stat().st_size > 500_000, timeout_s=120, what="rows on disk")
        proc.kill()
        proc.wait(timeout=30)
        wait_until(lambda: not _group_alive(proc.pid), timeout_s=60, what="the orphaned writer to finish and exit")
    finally:
        if _group_alive(proc.pid):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    recording = read_recording(path, ["/trunk/pose"])  # a whole MCAP file: summary and footer written
    assert recording.header["source"] == "session" and len(recording.table("/trunk/pose")) > 100


def _recording(folder: Path, name: str, size_bytes: int, age_s: float) -> Path:
    path = folder / name
    path.write_bytes(bytes(size_bytes))
    stamp = datetime.datetime.now().timestamp() - age_s
    os.utime(path, (stamp, stamp))
    return path


def test_the_folder_stays_under_its_cap_oldest_first_never_the_file_being_written(tmp_path):
    folder = SessionsFolder(tmp_path, cap_bytes=5 * MIB // 2, file_cap_bytes=MIB)  # 4 MiB in it
    writing = _recording(tmp_path, "session-a.mcap", MIB, age_s=500)  # the oldest, still being written
    older = _recording(tmp_path, "session-b.mcap", MIB, age_s=400)
    old = _recording(tmp_path, "session-c.mcap", MIB, age_s=300)
    newer = [_recording(tmp_path, f"session-{n}.mcap", MIB // 2, age_s=age) for n, age in (("d", 200), ("e", 100))]
    (tmp_path / "notes.txt").write_bytes(bytes(2 * MIB))  # not a recording: never counted, never deleted
    assert [f.path for f in folder.files()] == [*reversed(newer), old, older, writing]  # newest first
    removed = folder.enforce_cap({writing})
    assert removed == [older, old]
    assert folder.total_bytes() <= folder.cap_bytes and writing.exists() and all(p.exists() for p in newer)
    assert (tmp_path / "notes.txt").exists()
    assert folder.enforce_cap({writing}) == []  # under the cap: nothing more goes


def test_a_new_session_file_never_overwrites_one(tmp_path):
    folder = SessionsFolder(tmp_path)
    now = datetime.datetime(2026, 1, 2, 3, 4, 5)
    first = folder.new_path(now)
    first.write_bytes(b"")
    second = folder.new_path(now)
    assert first.name == "session-20260102-030405.mcap" and second.name == "session-20260102-030405-2.mcap"


@pytest.mark.parametrize(
    ("cap_mb", "file_mb", "flag"),
    [(0.5, 0.5, "--sessions-cap-mb"), (10, 20, "--sessions-file-mb"), (10, 0.5, "--sessions-file-mb")],
)
def test_bad_sizes_name_their_flag(tmp_path, cap_mb, file_mb, flag):
    with pytest.raises(ValueError, match=flag):
        SessionsFolder(tmp_path, int(cap_mb * MIB), int(file_mb * MIB)).validate()
