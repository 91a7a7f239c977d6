"""Dataset builder on pymavlink-encoded logs: shapes, labels, segments, bad input."""

import hashlib
import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from common.errors import LogFormatError
from common.mav import items_to_mission
from common.tlog import TlogWriter
from flightmath.features import FEATURE_NAMES, feature_spec
from flightmath.mission import track_from_mission
from flightmath.pipeline import StatePipeline
from training.config import DatasetConfig, MirrorConfig, ResampleConfig
from training.datafile import DatasetError, load_dataset
from training.dataset import build_dataset
from training.logread import read_vehicle_log
from training.synthlog import write_synthetic_log

REPO = Path(__file__).resolve().parents[2]
TASK1 = REPO / "configs" / "tracks" / "task1.yaml"

RAW_ONLY = DatasetConfig(mirror=MirrorConfig(enabled=False), resample=ResampleConfig(enabled=False))


def src_counts(ds):
    return ds.meta["sources"][0]["counts"]


def test_shapes_and_metadata(synth_dataset, synth_log):
    path, ds = synth_dataset
    _, flight = synth_log
    c = ds.columns
    n = ds.n_rows
    assert c["x"].shape == (n, len(FEATURE_NAMES)) and c["u"].shape == (n, 3)
    for k in ("position_enu_m", "velocity_enu_m_s", "attitude_rad", "euler_rates_rad_s"):
        assert c[k].shape == (n, 3)
    raw = ~c["mirrored"]
    # Every frame but the last of each episode has a label (the next RC_CHANNELS); after
    # a reset the first frame has no position yet (as in the companion's pipeline).
    assert raw.sum() == sum(len(t) - 1 for t in flight.t_s) - (len(flight.t_s) - 1)
    assert src_counts(ds)["no_frame"] == len(flight.t_s) - 1
    m = ds.meta
    assert m["feature_spec"] == feature_spec()
    src = m["sources"][0]
    log_path = synth_log[0]
    assert src["sha256"] == hashlib.sha256(log_path.read_bytes()).hexdigest()
    assert src["size_bytes"] == log_path.stat().st_size
    assert src["counts"]["segments"] == 2
    assert src["track"]["source"] == "mission in the log" and src["track"]["n_waypoints"] == 5
    assert m["counts"]["raw_samples"] == raw.sum()
    assert m["counts"]["after_resample"] == c["kept"][raw].sum()
    assert m["counts"]["after_mirror"] == c["kept"].sum() == 2 * m["counts"]["after_resample"]
    assert [s["step"] for s in m["steps"]] == ["labelled raw samples", "resample", "mirror"]
    back = load_dataset(path)
    assert back.n_rows == n and np.array_equal(back.columns["x"], c["x"])


def test_labels_are_next_rc_report(synth_log, task1):
    """Label of frame k = the stick applied after frame k (reported at frame k+1)."""
    path, flight = synth_log
    cols, _ = build_dataset([path], RAW_ONLY, progress=False)
    for seg, (t, sticks) in enumerate(zip(flight.t_s, flight.sticks, strict=True)):
        m = cols["segment_id"] == seg
        k = np.round(cols["t_s"][m] * 10).astype(int)
        assert np.array_equal(k, np.arange(1 if seg else 0, len(t) - 1))
        expect = np.round(sticks[k] * 500) / 500  # PWM resolution: 1 us = 1/500
        np.testing.assert_allclose(cols["u"][m], expect, atol=1e-12)
        np.testing.assert_allclose(cols["label_t_s"][m], cols["t_s"][m] + 0.1, atol=1e-9)
    # label_lag_frames = 0 takes the report of the frame itself, i.e. the previous stick.
    cols0, _ = build_dataset([path], replace(RAW_ONLY, label_lag_frames=0), progress=False)
    m0 = (cols0["segment_id"] == 0) & (cols0["t_s"] > 0)
    k0 = np.round(cols0["t_s"][m0] * 10).astype(int)
    np.testing.assert_allclose(
        cols0["u"][m0], np.round(flight.sticks[0][k0 - 1] * 500) / 500, atol=1e-12
    )


def test_features_come_from_the_state_pipeline(synth_log, task1):
    """Feeding the same messages to a StatePipeline by hand gives the same frames: x and
    every other column the builder takes from a frame, bit for bit (the builder collects
    ``frame_values``, the numbers ``on_attitude`` wraps in a Frame)."""
    path, _ = synth_log
    cols, _ = build_dataset([path], RAW_ONLY, progress=False)
    log = read_vehicle_log(path)
    # The companion flies the track rebuilt from the downloaded mission (degE7), as here.
    track, _ = track_from_mission(items_to_mission(log.mission_items))
    assert np.abs(track.waypoints_enu - task1[0].waypoints_enu).max() < 0.05
    pipe = StatePipeline(track)
    frames = {}
    for ev in log.segments[0].events:
        if ev[0] == 1:
            f = pipe.on_attitude_ms(*ev[1:])
            if f is not None:
                frames[round(f.t_s, 3)] = f
        else:
            pipe.on_local_position_ned(*ev[1:])
    m = (cols["segment_id"] == 0) & ~cols["mirrored"]
    got = [frames[round(t, 3)] for t in cols["t_s"][m]]
    assert len(got) > 100
    for column, field in (("x", "x"), ("position_enu_m", "position_enu"),
                          ("velocity_enu_m_s", "velocity_enu"), ("attitude_rad", "attitude_rad"),
                          ("euler_rates_rad_s", "euler_rates_rad_s"), ("t_s", "t_s"),
                          ("waypoint_k", "waypoint_k")):  # fmt: skip
        np.testing.assert_array_equal(np.array([getattr(f, field) for f in got]), cols[column][m])


def test_lap_and_waypoint_ids(synth_dataset, synth_log):
    _, ds = synth_dataset
    c = ds.columns
    raw = ~c["mirrored"] & (c["segment_id"] == 0)
    k = c["waypoint_k"][raw]
    assert np.all(np.diff(k) >= 0) and k.max() >= 2  # 200 s at 230 m/s passes waypoints
    np.testing.assert_array_equal(c["lap_id"][raw], k // 5)
    # The second episode restarts from the first waypoint.
    assert c["waypoint_k"][~c["mirrored"] & (c["segment_id"] == 1)][0] == 0


def test_other_sources_are_ignored(tmp_path, task1):
    """An ATTITUDE from another system (a second vehicle, a GCS) must not make frames."""
    track, origin = task1
    path = tmp_path / "two.tlog"
    write_synthetic_log(path, track, origin, episode_s=(5.0,), rng=np.random.default_rng(0))
    good, _ = build_dataset([path], RAW_ONLY, progress=False)
    other = mavlink2.MAVLink(None, srcSystem=2, srcComponent=1)
    with open(path, "ab") as fh:
        for k in range(50):
            msg = mavlink2.MAVLink_attitude_message(k * 100 + 50, 1.0, 0.5, 0.1, 0, 0, 0)
            fh.write((1_700_000_100_000_000 + k).to_bytes(8, "big") + msg.pack(other))
    mixed, meta = build_dataset([path], RAW_ONLY, progress=False)
    np.testing.assert_array_equal(mixed["x"], good["x"])
    assert meta["sources"][0]["counts"]["other_source"] >= 50


def test_missing_rc_channels_is_named(tmp_path, task1):
    track, origin = task1
    src = tmp_path / "full.tlog"
    write_synthetic_log(src, track, origin, episode_s=(3.0,), rng=np.random.default_rng(0))
    # Rewrite without RC_CHANNELS, record by record, with pymavlink.
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(str(src))
    out = tmp_path / "norc.tlog"
    with TlogWriter(out) as w:
        while (m := conn.recv_msg()) is not None:
            if m.get_type() != "RC_CHANNELS":
                w.write(m.get_msgbuf(), m._timestamp)
    with pytest.raises(LogFormatError, match="RC_CHANNELS"):
        build_dataset([out], RAW_ONLY, progress=False)


def test_no_mission_needs_track(tmp_path, task1):
    track, origin = task1
    path = tmp_path / "nomission.tlog"
    write_synthetic_log(
        path, track, origin, episode_s=(5.0,), rng=np.random.default_rng(0), include_mission=False
    )
    with pytest.raises(LogFormatError, match="no complete mission.*--track"):
        build_dataset([path], RAW_ONLY, progress=False)
    cols, meta = build_dataset([path], RAW_ONLY, track_file=str(TASK1), progress=False)
    assert len(cols["x"]) == 49 and "track file" in meta["sources"][0]["track"]["source"]


def test_corrupted_copy_keeps_good_samples(tmp_path, synth_log):
    """Flip bytes inside some frames and truncate the tail: the rest still builds."""
    path, _ = synth_log
    good, _ = build_dataset([path], RAW_ONLY, progress=False)
    data = bytearray(path.read_bytes())
    rng = np.random.default_rng(5)
    for pos in rng.integers(2000, len(data) - 2000, size=40):
        data[pos] ^= 0xFF
    bad_path = tmp_path / "corrupt.tlog"
    bad_path.write_bytes(bytes(data[:-37]))  # truncated mid-frame
    cols, meta = build_dataset([bad_path], RAW_ONLY, progress=False)
    counts = meta["sources"][0]["counts"]
    assert counts["bad_frames"] + counts["unreadable_frames"] > 0
    # Most samples survive, and every surviving label is one of the good ones.
    assert len(cols["x"]) > 0.9 * len(good["x"])
    key = {
        (s, round(t, 3)): i
        for i, (s, t) in enumerate(zip(good["segment_id"], good["t_s"], strict=True))
    }
    idx = np.array(
        [key[(s, round(t, 3))] for s, t in zip(cols["segment_id"], cols["t_s"], strict=True)]
    )
    same_u = np.all(cols["u"] == good["u"][idx], axis=1)
    assert same_u.mean() > 0.99
    # Features agree except right after a lost position sample (the filter extrapolates).
    close = np.all(np.abs(cols["x"] - good["x"][idx]) < 1e-3, axis=1)
    assert close.mean() > 0.97


def test_cli_writes_atomically_and_reports(tmp_path, synth_log):
    path, _ = synth_log
    out = tmp_path / "d.npz"
    summary = tmp_path / "d.json"
    cmd = [sys.executable, "-m", "training", "dataset", str(path), "--out", str(out),
           "--summary", str(summary), "--no-progress"]  # fmt: skip
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    printed = json.loads(r.stdout)
    assert printed["counts"] == json.loads(summary.read_text())["counts"]
    assert load_dataset(out).meta["counts"] == printed["counts"]
    # A failing build leaves the previous good file untouched and no temp files behind.
    before = out.read_bytes()
    bad = tmp_path / "empty.tlog"
    bad.write_bytes(b"")
    r = subprocess.run([*cmd[:4], str(bad), *cmd[5:]], cwd=REPO, capture_output=True, text=True)
    assert r.returncode == 1 and "empty" in r.stderr
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.json", "d.npz", "empty.tlog"]


def test_load_rejects_other_feature_spec(tmp_path, synth_dataset):
    from training.datafile import save_dataset

    _, ds = synth_dataset
    meta = json.loads(json.dumps(ds.meta))
    meta["feature_spec"]["version"] = "someone-elses-v9"
    p = tmp_path / "other.npz"
    save_dataset(p, ds.columns, meta)
    with pytest.raises(DatasetError, match="someone-elses-v9"):
        load_dataset(p)


@pytest.mark.parametrize("cut_bytes", [5, 37])
def test_truncated_tail_is_counted(tmp_path, synth_log, cut_bytes):
    """A log cut mid-record (a crash while writing) loses only that record."""
    path, _ = synth_log
    full = read_vehicle_log(path)
    p = tmp_path / "cut.tlog"
    p.write_bytes(path.read_bytes()[:-cut_bytes])
    cut = read_vehicle_log(p)
    assert cut.counts["unreadable_frames"] == 1 and cut.counts["bad_frames"] == 0
    assert cut.counts["ATTITUDE"] == full.counts["ATTITUDE"] - 1  # the last record is an ATTITUDE
