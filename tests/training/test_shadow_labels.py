"""DAgger labels end to end: the companion flies one pilot with ``--shadow expert``; the
dataset built with ``--labels shadow`` holds exactly what the expert would have commanded
on those frames (replayed here on the frames rebuilt from the same tlog)."""

import os
import subprocess
import sys

import numpy as np
import pytest
from bridge_fixture import REPO, running_bridge

from common.trackfile import load_track
from companion.pilots.expert import ExpertPilot, load_expert_config
from flightmath.pipeline import StatePipeline
from training.config import DatasetConfig, MirrorConfig, ResampleConfig
from training.dataset import build_dataset
from training.logread import ATTITUDE, read_vehicle_log

pytestmark = pytest.mark.slow
TASK1 = "configs/tracks/task1.yaml"
PLAIN = DatasetConfig(mirror=MirrorConfig(enabled=False), resample=ResampleConfig(enabled=False))


def _replay_expert(tlog, seed: int) -> dict[float, np.ndarray]:
    """The expert the companion ran as its shadow, re-run on the tlog's frames."""
    track, _ = load_track(REPO / TASK1)
    seg = read_vehicle_log(tlog).segments[-1]
    pipe = StatePipeline(track, PLAIN.estimator)
    expert = ExpertPilot(load_expert_config("f16"))
    companion_rng = np.random.default_rng(seed)
    expert.reset(track, rng=np.random.default_rng(companion_rng.integers(2**63)))
    out, last = {}, None
    for ev in seg.events:
        if ev[0] != ATTITUDE:
            pipe.on_local_position_ned(*ev[1:])
        elif ev[1] != last:
            last = ev[1]
            frame = pipe.on_attitude_ms(*ev[1:])
            if frame is not None:
                out[round(frame.t_s, 3)] = np.clip(expert.act(frame), -1, 1)
    return out


def test_shadow_labels_are_the_experts_commands(tmp_path):
    tlog, seed = tmp_path / "shadow.tlog", 5
    env = dict(os.environ, PYTHONPATH=str(REPO))
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_proc, port):
        r = subprocess.run(
            [sys.executable, "-m", "companion", "--connect", f"udp:127.0.0.1:{port}",
             "--pilot", "neutral", "--shadow", "expert", "--mission-from-vehicle",
             "--duration", "30", "--seed", str(seed), "--record", str(tlog), "--quiet"],
            cwd=REPO, env=env, capture_output=True, text=True, timeout=120,
        )  # fmt: skip
    assert r.returncode == 0, r.stderr
    shadow, meta = build_dataset([tlog], DatasetConfig(**{**PLAIN.__dict__, "labels": "shadow"}),
                                 progress=False)  # fmt: skip
    rc, _ = build_dataset([tlog], PLAIN, progress=False)
    assert meta["counts"]["raw_samples"] > 250  # ~300 frames in 30 s
    # The vehicle flew neutral sticks: RC labels are zero, shadow labels are the expert's.
    assert np.abs(rc["u"]).max() < 0.01
    assert np.abs(shadow["u"][:, 0]).max() > 0.02
    replayed = _replay_expert(tlog, seed)
    want = np.array([replayed[round(t, 3)] for t in shadow["t_s"]])
    np.testing.assert_allclose(shadow["u"], want, atol=1e-6)  # float32 on the wire
    np.testing.assert_allclose(shadow["label_t_s"], shadow["t_s"], atol=1e-9)
    auto, _ = build_dataset([tlog], DatasetConfig(**{**PLAIN.__dict__, "labels": "auto"}),
                            progress=False)  # fmt: skip
    np.testing.assert_array_equal(auto["u"], shadow["u"])
