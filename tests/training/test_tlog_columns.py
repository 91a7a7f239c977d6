"""The tlog column reader (``common.tlogcols``) against pymavlink, and its cache.

A real flight (the bridge in lockstep, the companion flying the expert with an expert
shadow, ``--record``) is read three ways: pymavlink's ``mavutil`` reader message by
message, ``pymavlink_columns`` (mavutil's index + ``MAVLink.decode``, the old path) and
the fast ``decode``. All three agree on every message: type, source, timestamp, fields.
"""

import logging
import os
import subprocess
import sys

import numpy as np
import pytest
from bridge_fixture import REPO, running_bridge
from pymavlink import mavutil

from common import tlogcols
from common.errors import LogFormatError
from training.config import DatasetConfig
from training.dataset import build_dataset
from training.logread import WANTED, read_vehicle_log

TASK1 = "configs/tracks/task1.yaml"


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """30 s of the expert on task 1 with an expert shadow, as the companion records it."""
    tlog = tmp_path_factory.mktemp("flight") / "flight.tlog"
    env = dict(os.environ, PYTHONPATH=str(REPO))
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_proc, port):
        r = subprocess.run(
            [sys.executable, "-m", "companion", "--connect", f"udp:127.0.0.1:{port}",
             "--pilot", "expert", "--shadow", "expert", "--mission-from-vehicle",
             "--duration", "30", "--seed", "2", "--record", str(tlog), "--quiet"],
            cwd=REPO, env=env, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    return tlog


def _same_columns(a: dict, b: dict) -> None:
    assert a["types"] == b["types"]
    np.testing.assert_array_equal(a["kind"], b["kind"])
    np.testing.assert_array_equal(a["row"], b["row"])
    assert (a["n_indexed"], a["tail_bytes"]) == (b["n_indexed"], b["tail_bytes"])
    for t in a["types"]:
        x, y = a["tables"][t], b["tables"][t]
        assert x.dtype == y.dtype and x.shape == y.shape, t
        assert x.tobytes() == y.tobytes(), t  # bit for bit, NaNs included


def _corrupted(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data[: len(data) - int(rng.integers(1, 200))])  # cut mid-record
    for j in rng.integers(0, len(b), 30):
        b[j] = int(rng.integers(0, 256))
    return bytes(b)


@pytest.mark.slow
def test_fast_reader_yields_pymavlinks_messages(flight):
    """Every message of the types the dataset reads, as mavutil's reader gives it."""
    cols = tlogcols.decode(flight.read_bytes(), WANTED)
    conn = mavutil.mavlink_connection(str(flight), dialect="ardupilotmega")
    got = []
    while (m := conn.recv_match(type=set(WANTED))) is not None:
        got.append(m)
    conn.close()
    assert (cols["kind"] >= 0).all() and len(cols["kind"]) == len(got) > 900
    seen = set()
    for k, r, m in zip(cols["kind"].tolist(), cols["row"].tolist(), got, strict=True):
        mtype = WANTED[k]
        assert m.get_type() == mtype
        row = cols["tables"][mtype][r]
        assert (int(row["_src_system"]), int(row["_src_component"])) == (
            m.get_srcSystem(), m.get_srcComponent())  # fmt: skip
        assert int(row["_t_us"]) * 1.0e-6 == m._timestamp
        for f in m.get_fieldnames():
            want, have = getattr(m, f), row[f]
            if isinstance(want, str):
                assert tlogcols.text(have) == want, (mtype, f)
            else:
                assert np.asarray(have).tolist() == want, (mtype, f)
        seen.add(mtype)
    # the flight holds telemetry, the mission, parameters, shadow labels and the leg length
    assert {"ATTITUDE", "MISSION_ITEM_INT", "PARAM_VALUE", "DEBUG_VECT",
            "NAMED_VALUE_FLOAT", "GPS_GLOBAL_ORIGIN"} <= seen  # fmt: skip


@pytest.mark.slow
def test_fast_reader_equals_pymavlink_columns_on_corrupt_copies(flight, tmp_path, synth_log):
    """Bad CRCs, bytes that start no frame and a cut-off tail: the same frames, the
    same BAD / TRUNCATED markers, the same index count and tail as pymavlink's."""
    rng = np.random.default_rng(7)
    sources = [flight.read_bytes(), synth_log[0].read_bytes()]
    for i, data in enumerate([*sources, *[_corrupted(d, rng) for d in sources for _ in range(4)]]):
        p = tmp_path / f"c{i}.tlog"
        p.write_bytes(data)
        fast, ref = tlogcols.decode(data, WANTED), tlogcols.pymavlink_columns(p, WANTED)
        _same_columns(fast, ref)
        if i >= len(sources):
            assert (fast["kind"] == tlogcols.BAD).any()


@pytest.mark.slow
@pytest.mark.parametrize("labels", ["rc", "auto"])
def test_dataset_through_the_cache_is_bit_identical(flight, tmp_path, labels):
    """The dataset built through the column cache (cold, then warm) is the one the
    pymavlink reader builds, bit for bit, metadata included."""
    p = tmp_path / "f.tlog"
    p.write_bytes(flight.read_bytes())
    cfg = DatasetConfig(labels=labels)
    ref, ref_meta = build_dataset([p], cfg, progress=False, decoder="pymavlink")
    assert not tlogcols.cache_path(p).exists()  # the reference path never caches
    for _ in ("cold", "warm"):
        cols, meta = build_dataset([p], cfg, progress=False)
        assert tlogcols.cache_path(p).is_file()
        assert sorted(cols) == sorted(ref)
        for k in ref:
            assert cols[k].dtype == ref[k].dtype and cols[k].tobytes() == ref[k].tobytes(), k
        meta.pop("created_unix_s"), ref_meta.pop("created_unix_s", None)
        assert meta == ref_meta


def test_cache_is_used_until_the_tlog_changes(tmp_path, synth_log, monkeypatch, caplog):
    """Unchanged tlog: not decoded again. Changed tlog: decoded again. A corrupt or
    foreign cache file: ignored (a warning when unreadable) and rebuilt. No temp files."""
    p = tmp_path / "s.tlog"
    p.write_bytes(synth_log[0].read_bytes())
    calls = []
    real = tlogcols.decode
    monkeypatch.setattr(tlogcols, "decode", lambda *a: calls.append(1) or real(*a))
    first = read_vehicle_log(p)
    assert len(calls) == 1 and tlogcols.cache_path(p).is_file()
    again = read_vehicle_log(p)
    assert len(calls) == 1  # from the cache
    assert repr(again.segments) == repr(first.segments) and again.counts == first.counts

    p.write_bytes(p.read_bytes()[:-500])  # a changed file (cut mid-record)
    changed = read_vehicle_log(p)
    assert len(calls) == 2 and changed.sha256 != first.sha256
    assert changed.counts["ATTITUDE"] < first.counts["ATTITUDE"]
    read_vehicle_log(p)
    assert len(calls) == 2

    tlogcols.cache_path(p).write_bytes(b"PK\x03\x04 not a zip at all")
    with caplog.at_level(logging.WARNING, logger="common.tlogcols"):
        rebuilt = read_vehicle_log(p)
    assert len(calls) == 3 and "unreadable tlog column cache" in caplog.text
    assert repr(rebuilt.segments) == repr(changed.segments)
    read_vehicle_log(p)
    assert len(calls) == 3  # the rebuilt cache is good

    cache = tlogcols.cache_path(p)
    other = tmp_path / "other.tlog"
    other.write_bytes(synth_log[0].read_bytes()[:-100])
    read_vehicle_log(other)
    os.replace(tlogcols.cache_path(other), cache)  # another file's columns
    assert repr(read_vehicle_log(p).segments) == repr(changed.segments)
    assert len(calls) == 5
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_corrupt_tlogs_give_the_same_clear_errors(tmp_path):
    missing = tmp_path / "none.tlog"
    with pytest.raises(LogFormatError, match="no such log file"):
        read_vehicle_log(missing)
    empty = tmp_path / "empty.tlog"
    empty.write_bytes(b"")
    with pytest.raises(LogFormatError, match="log is empty"):
        read_vehicle_log(empty)
    assert not tlogcols.cache_path(empty).exists()
    garbage = tmp_path / "garbage.tlog"
    garbage.write_bytes(np.random.default_rng(0).integers(0, 256, 20000, np.uint8).tobytes())
    with pytest.raises(LogFormatError, match="no LOCAL_POSITION_NED from vehicle system 1"):
        build_dataset([garbage], DatasetConfig(), progress=False)
    with pytest.raises(LogFormatError, match="no LOCAL_POSITION_NED from vehicle system 1"):
        build_dataset([garbage], DatasetConfig(), progress=False, decoder="pymavlink")


def test_samples_cache_is_used_for_the_same_inputs_only(tmp_path, synth_log, monkeypatch, caplog):
    """A log's samples are rebuilt when its bytes or the config change, or the cache file
    is unreadable; otherwise read back. Every build equals the reference (no cache)."""
    from training import dataset as ds

    p = tmp_path / "s.tlog"
    p.write_bytes(synth_log[0].read_bytes())
    calls = []
    real = ds.segment_samples
    monkeypatch.setattr(ds, "segment_samples", lambda *a, **k: calls.append(1) or real(*a, **k))
    samples = p.with_name(p.name + ds.SAMPLES_SUFFIX)

    def check(cfg, n_calls):
        cols, meta = build_dataset([p], cfg, progress=False)
        assert len(calls) == n_calls and samples.is_file()
        calls_before = len(calls)
        ref, ref_meta = build_dataset([p], cfg, progress=False, decoder="pymavlink")
        del calls[calls_before:]
        for k in ref:
            assert cols[k].dtype == ref[k].dtype and cols[k].tobytes() == ref[k].tobytes(), k
        assert meta["sources"] == ref_meta["sources"] and meta["counts"] == ref_meta["counts"]

    n_seg = 2  # the synthetic log holds two episodes
    check(DatasetConfig(), n_seg)
    check(DatasetConfig(), n_seg)  # from the cache
    check(DatasetConfig(label_lag_frames=0), 2 * n_seg)  # another config
    p.write_bytes(p.read_bytes()[:-500])  # another log
    check(DatasetConfig(label_lag_frames=0), 3 * n_seg)
    samples.write_bytes(b"garbage")
    with caplog.at_level(logging.WARNING, logger="training.dataset"):
        check(DatasetConfig(label_lag_frames=0), 4 * n_seg)
    assert "unreadable samples cache" in caplog.text
    check(DatasetConfig(label_lag_frames=0), 4 * n_seg)
