"""End to end on loopback: the real bridge (lockstep), the real companion, the recorder.

A session fixture flies the expert for 3 minutes of simulated time on task 1
while ``python -m training record`` listens; the companion also records its own
view (``--record``). Everything runs as processes via their CLIs.
"""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from bridge_fixture import start_bridge, stop_bridge
from pymavlink import mavutil

from common.policy_file import load_policy_file
from flightmath.sticks import pwm_to_stick, stick_to_pwm
from training.checkpoint import policy_path_for, save_checkpoint
from training.config import DatasetConfig, MirrorConfig, ResampleConfig, TrainConfig
from training.datafile import Dataset, load_dataset
from training.dataset import build_dataset
from training.fit import fit, set_determinism, split_dataset
from training.train import new_model

REPO = Path(__file__).resolve().parents[2]
TASK1 = REPO / "configs" / "tracks" / "task1.yaml"

pytestmark = pytest.mark.slow
PY = sys.executable
BRIDGE_ARGS = ("--aircraft", "f16", "--clock", "lockstep", "--mission", str(TASK1), "--seed", "3")
RAW_ONLY = DatasetConfig(mirror=MirrorConfig(enabled=False), resample=ResampleConfig(enabled=False))


def start_recorder(port: int, out: Path, *extra: str) -> tuple[subprocess.Popen, Path]:
    err = out.with_suffix(".stderr")
    cmd = [PY, "-m", "training", "record", "--connect", f"udpout:127.0.0.1:{port}",
           "--out", str(out), *extra]  # fmt: skip
    proc = subprocess.Popen(cmd, cwd=REPO, stderr=open(err, "w"), stdout=subprocess.DEVNULL)
    return proc, err


def wait_for_line(path: Path, text: str, proc: subprocess.Popen, timeout_s: float = 30.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if text in path.read_text():
            return
        if proc.poll() is not None:
            raise RuntimeError(f"process exited {proc.returncode}: {path.read_text()}")
        time.sleep(0.05)
    raise RuntimeError(f"{text!r} not seen in {timeout_s} s: {path.read_text()}")


def companion(port: int, pilot: str, record: Path, *extra: str, ok=(0,)) -> dict:
    summary = record.with_suffix(".summary.json")
    cmd = [PY, "-m", "companion", "--connect", f"udp:127.0.0.1:{port}", "--pilot", pilot,
           "--mission-from-vehicle", "--record", str(record), "--seed", "1", "--aircraft", "f16",
           "--summary", str(summary), "--quiet", *extra]  # fmt: skip
    r = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=600)
    assert r.returncode in ok, r.stderr[-3000:]
    return json.loads(summary.read_text())


@pytest.fixture(scope="module")
def expert_flight(tmp_path_factory):
    d = tmp_path_factory.mktemp("e2e")
    bridge, port = start_bridge(*BRIDGE_ARGS)
    try:
        rec, err = start_recorder(port, d / "recorder.tlog", "--summary", str(d / "rec.json"))
        wait_for_line(err, "items downloaded into the log", rec)
        summary = companion(port, "expert", d / "companion.tlog", "--duration", "180")
        time.sleep(0.3)
        rec.send_signal(signal.SIGTERM)
        assert rec.wait(30) == 0, err.read_text()
    finally:
        stop_bridge(bridge)
    return d, summary


def test_recorder_log_yields_the_flight(expert_flight):
    d, summary = expert_flight
    rec = json.loads((d / "rec.json").read_text())
    assert rec["mission_items"] == 7 and rec["stopped_by"] == "SIGTERM" and rec["bad_frames"] == 0
    cols, meta = build_dataset([d / "recorder.tlog"], DatasetConfig(), progress=False)
    ds = Dataset(cols, meta)
    src = meta["sources"][0]
    assert src["track"]["source"] == "mission in the log" and src["track"]["closed"]
    raw = ~cols["mirrored"]
    # 180 s of 10 Hz frames (the recorder may also see the frame after the last command).
    assert summary["frames"] - 2 <= raw.sum() <= summary["frames"] + 2
    assert src["counts"]["bad_frames"] == 0 and src["counts"]["segments"] == 1
    assert np.all(np.diff(cols["t_s"][raw]) == pytest.approx(0.1))
    # The waypoint sequencing matches the companion's live passes, frame for frame.
    k, t = cols["waypoint_k"][raw], cols["t_s"][raw]
    assert summary["waypoints_passed"] >= 2
    for p in summary["passes"]:
        first = t[np.argmax(k > p["k"])]
        assert first == pytest.approx(p["t_s"], abs=1e-6)
    assert ds.meta["counts"]["after_mirror"] == 2 * ds.meta["counts"]["after_resample"]
    # The expert does fly: at least one turn in 3 minutes, so sticks move.
    assert np.abs(cols["u"][raw, 0]).max() > 0.2


def test_recorder_and_companion_logs_agree(expert_flight):
    """Two independent recordings of the same flight give the same samples.

    Not bit for bit: while lockstep holds frame 0 the bridge re-publishes it, and
    each listener logs its own number of repeats; the repeated position fixes
    tighten the Kalman filter's covariance differently (~1e-7 in x).
    """
    d, _ = expert_flight
    a, _ = build_dataset([d / "recorder.tlog"], RAW_ONLY, progress=False)
    b, _ = build_dataset([d / "companion.tlog"], RAW_ONLY, progress=False)
    ta = {round(t, 3): i for i, t in enumerate(a["t_s"])}
    pairs = [(ta[round(t, 3)], j) for j, t in enumerate(b["t_s"]) if round(t, 3) in ta]
    assert len(pairs) >= len(b["t_s"]) - 2
    i, j = (list(v) for v in zip(*pairs, strict=True))
    np.testing.assert_allclose(a["x"][i], b["x"][j], atol=1e-5, rtol=0)
    np.testing.assert_array_equal(a["u"][i], b["u"][j])


def test_features_identical_to_the_companions_live_ones(expert_flight, tmp_path):
    """Fly a BC policy with the companion; rebuild its states from the log and run the
    same policy: every frame must give exactly the stick the companion sent live
    (RC_CHANNELS reports the applied override one frame later: the label)."""
    d, _ = expert_flight
    cols, meta = build_dataset([d / "recorder.tlog"], DatasetConfig(), progress=False)
    cfg = TrainConfig(epochs=10)
    set_determinism(1)
    split = split_dataset(Dataset(cols, meta), cfg)
    gen = torch.Generator().manual_seed(0)
    model = new_model(cfg, split, gen)
    fit(model, split, cfg, generator=gen, progress=False)
    ckpt = save_checkpoint(tmp_path / "bc.pt", model, {"feature_spec": meta["feature_spec"]})
    policy = policy_path_for(ckpt)
    bridge, port = start_bridge(*BRIDGE_ARGS)
    try:
        # A quick policy may crash the aircraft (exit 4): the frames up to then still count.
        flight = companion(
            port, f"bc:{policy}", tmp_path / "bc.tlog", "--duration", "40", ok=(0, 4)
        )
    finally:
        stop_bridge(bridge)
    assert flight["frames"] >= 100, flight
    flown, _ = build_dataset([tmp_path / "bc.tlog"], RAW_ONLY, progress=False)
    net, _ = load_policy_file(policy)
    sent = np.array([[pwm_to_stick(stick_to_pwm(v)) for v in net(x)] for x in flown["x"]])
    assert len(flown["x"]) >= flight["frames"] - 2
    np.testing.assert_array_equal(sent, flown["u"])
    assert np.abs(flown["u"]).max() > 0  # not a trivially neutral policy


def test_dataset_cli_and_training_on_the_real_flight(expert_flight, tmp_path):
    d, _ = expert_flight
    data = tmp_path / "expert.npz"
    r = subprocess.run([PY, "-m", "training", "dataset", str(d / "recorder.tlog"), "--out",
                        str(data), "--no-progress"], cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    ds = load_dataset(data)
    assert ds.meta["counts"]["raw_samples"] >= 1790
    r = subprocess.run([PY, "-m", "training", "train", str(data), "--out", str(tmp_path / "m.pt"),
                        "--epochs", "5", "--no-progress", "--no-plot"],
                       cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert r.returncode == 0, r.stderr
    hist = json.loads((tmp_path / "m.history.json").read_text())
    assert hist["val_loss"][-1] < hist["val_loss"][0]


def test_recorder_kill9_leaves_a_readable_log(tmp_path):
    bridge, port = start_bridge("--clock", "realtime", "--mission", str(TASK1))
    try:
        out = tmp_path / "killed.tlog"
        rec, err = start_recorder(port, out)
        wait_for_line(err, "items downloaded into the log", rec)
        time.sleep(1.5)
        rec.kill()  # SIGKILL: no chance to flush or close
        t_kill = time.time()
        rec.wait(10)
    finally:
        stop_bridge(bridge)
    conn = mavutil.mavlink_connection(str(out))
    kinds: dict[str, int] = {}
    last_t = None
    while (m := conn.recv_msg()) is not None:
        kinds[m.get_type()] = kinds.get(m.get_type(), 0) + 1
        last_t = m._timestamp
    assert kinds.get("BAD_DATA", 0) <= 1  # at most the record being written at the kill
    assert kinds["MISSION_ITEM_INT"] == 7 and kinds["ATTITUDE"] >= 10
    assert t_kill - last_t < 0.5  # written as it arrived, not buffered


def test_recorder_refuses_to_overwrite(tmp_path):
    out = tmp_path / "keep.tlog"
    out.write_bytes(b"precious")
    r = subprocess.run([PY, "-m", "training", "record", "--connect", "udpout:127.0.0.1:9",
                        "--out", str(out), "--duration", "1"], cwd=REPO, capture_output=True,
                       text=True, timeout=60)  # fmt: skip
    assert r.returncode == 1 and "exists" in r.stderr
    assert out.read_bytes() == b"precious"
