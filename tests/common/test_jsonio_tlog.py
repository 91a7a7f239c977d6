"""common.jsonio (strict, atomic JSON) and common.tlog (crash-safe tlog writer)."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from common.jsonio import to_jsonable, write_json_atomic
from common.tlog import TlogExistsError, TlogWriter


def test_json_is_strict_and_atomic(tmp_path):
    p = write_json_atomic(
        tmp_path / "r.json", {"a": math.nan, "b": np.float32(1.5), "c": np.arange(3)}
    )
    assert json.loads(p.read_text()) == {"a": None, "b": 1.5, "c": [0, 1, 2]}
    assert [f.name for f in tmp_path.iterdir()] == ["r.json"]  # no temp file left behind
    assert to_jsonable({"x": (np.int64(2), math.inf)}) == {"x": [2, None]}


def test_json_failure_keeps_the_old_file(tmp_path):
    p = write_json_atomic(tmp_path / "r.json", {"ok": 1})
    with pytest.raises(TypeError):
        write_json_atomic(p, {"bad": object()})
    assert json.loads(p.read_text()) == {"ok": 1}


def _messages(n):
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    out = []
    for i in range(n):
        m = mavlink2.MAVLink_attitude_message(i * 100, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0)
        m.pack(mav)
        out.append(m)
    return out


def test_tlog_round_trip_with_pymavlink(tmp_path):
    path = tmp_path / "x.tlog"
    with TlogWriter(path) as w:
        for m in _messages(50):
            w.write_message(m)
    conn = mavutil.mavlink_connection(str(path))
    got = []
    while (m := conn.recv_match(type="ATTITUDE")) is not None:
        got.append(m.time_boot_ms)
    assert got == [i * 100 for i in range(50)]


def test_tlog_refuses_to_overwrite(tmp_path):
    path = tmp_path / "x.tlog"
    path.write_bytes(b"precious")
    with pytest.raises(TlogExistsError):
        TlogWriter(path)
    assert path.read_bytes() == b"precious"
    TlogWriter(path, overwrite=True).close()
    assert path.read_bytes() == b""


def test_tlog_is_readable_without_close(tmp_path):
    """Every record reaches the OS at once: a writer that never closes (kill -9) loses nothing."""
    path = tmp_path / "x.tlog"
    w = TlogWriter(path)
    for m in _messages(10):
        w.write_message(m)
    fd_copy = path.read_bytes()  # as another process would see it now
    assert len(fd_copy) == sum(8 + len(m.get_msgbuf()) for m in _messages(10))
    conn = mavutil.mavlink_connection(str(path))
    n = 0
    while conn.recv_match(type="ATTITUDE") is not None:
        n += 1
    assert n == 10
    os.close(w._fd)


def test_truncated_policy_file_is_a_clear_error(tmp_path):
    from common.errors import CheckpointError
    from common.policy_file import load_policy_file, save_policy_file
    from flightmath.features import feature_spec

    rng = np.random.default_rng(0)
    p = save_policy_file(
        tmp_path / "p.npz",
        weights=[rng.standard_normal((3, 12))],
        biases=[np.zeros(3)],
        activation="tanh",
        output="clip",
        input_mean=np.zeros(12),
        input_std=np.ones(12),
        meta={"feature_spec": feature_spec()},
    )
    load_policy_file(p)
    p.write_bytes(p.read_bytes()[:200])  # a copy cut short
    with pytest.raises(CheckpointError, match="not a readable policy file"):
        load_policy_file(p)


def test_a_batched_tlog_writes_the_same_bytes_and_loses_at_most_what_was_not_flushed(tmp_path):
    """The companion's batched recorder (issue 18): the same file as the unbatched one;
    before close only what was flushed is on disk (a kill -9 loses at most that frame)."""
    frames = [
        bytes([0xFD, 9, 0, 0, i % 256, 1, 1, 0, 0, 0]) + bytes(range(i % 50)) for i in range(300)
    ]
    plain, batched = tmp_path / "p.tlog", tmp_path / "b.tlog"
    with TlogWriter(plain) as w:
        for i, f in enumerate(frames):
            w.write(f, t_unix_s=1e9 + i)
    b = TlogWriter(batched, batched=True)
    for i, f in enumerate(frames[:100]):
        b.write(f, t_unix_s=1e9 + i)
    assert batched.stat().st_size == 0  # nothing flushed yet
    b.flush()
    on_disk = batched.stat().st_size
    for i, f in enumerate(frames[100:], start=100):
        b.write(f, t_unix_s=1e9 + i)
    assert batched.stat().st_size == on_disk  # the rest waits for the next flush
    b.close()
    assert batched.read_bytes() == plain.read_bytes()
    assert b.records == 300


def test_a_batched_tlog_flushes_itself_every_64_kib(tmp_path):
    b = TlogWriter(tmp_path / "big.tlog", batched=True)
    frame = bytes(250)
    for _ in range(400):  # 258 bytes a record: past 64 KiB after 255 records
        b.write(frame, t_unix_s=1.0)
    size = (tmp_path / "big.tlog").stat().st_size
    assert 0 < size <= 400 * 258 and size % 258 == 0
    b.close()
    assert (tmp_path / "big.tlog").stat().st_size == 400 * 258
