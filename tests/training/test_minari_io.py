"""Minari datasets: export from a tlog and from a built dataset, read back by minari, and
trained on by ``python -m training train``; wrong spaces or features are refused."""

import json
import os

import gymnasium as gym
import minari
import numpy as np
import pytest

from envs.spaces import action_space, observation_space
from flightmath.features import FEATURE_VERSION
from training import __main__ as cli
from training.checkpoint import load_checkpoint
from training.config import DatasetConfig, MirrorConfig, ResampleConfig
from training.dataset import build_dataset
from training.minari_export import export
from training.minari_io import MinariIOError, minari_to_dataset


@pytest.fixture
def minari_root(tmp_path, monkeypatch):
    root = tmp_path / "minari"
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(root))
    return root


def flights(columns):
    """Raw rows grouped by flight, in order: {(log_id, segment_id): row indices}."""
    out = {}
    for i in np.flatnonzero(~columns["mirrored"]):
        out.setdefault((int(columns["log_id"][i]), int(columns["segment_id"][i])), []).append(i)
    return list(out.values())


def test_tlog_export_round_trips_through_minari(synth_log, minari_root, capsys):
    path, flight = synth_log
    code = cli.main(["export-minari", str(path), "--dataset-id", "bcpilot/synth-expert-v0",
                     "--algorithm-name", "synthetic pilot", "--no-progress"])  # fmt: skip
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["episodes"] == len(flight.t_s) == 2 and summary["task"] == "task1"

    ds = minari.load_dataset("bcpilot/synth-expert-v0")
    plain = DatasetConfig(
        mirror=MirrorConfig(enabled=False), resample=ResampleConfig(enabled=False)
    )
    cols, _ = build_dataset([path], plain, progress=False)
    rows = flights(cols)
    assert ds.total_episodes == len(rows)
    for ep, idx in zip(ds.iterate_episodes(), rows, strict=True):
        np.testing.assert_array_equal(ep.observations, cols["x"][idx].astype(np.float32))
        np.testing.assert_array_equal(ep.actions, cols["u"][idx[:-1]].astype(np.float32))
        assert len(ep.rewards) == len(idx) - 1 and np.all(np.isfinite(ep.rewards))
        assert ep.truncations[-1] and not ep.truncations[:-1].any() and not ep.terminations.any()
        np.testing.assert_array_equal(ep.infos["waypoint_k"], cols["waypoint_k"][idx])
    assert ds.observation_space == observation_space() and ds.action_space == action_space()
    meta = ds.storage.metadata["bcpilot"]
    assert meta["feature_version"] == FEATURE_VERSION and meta["aircraft"] == "f16"
    assert meta["tracks"] == [f"mission:{path.name}"] and meta["task"] == "task1"
    assert ds.env_spec.id == "bcpilot/Waypoints-v0"
    assert ds.env_spec.kwargs == {"task": "task1", "aircraft": "f16"}


def test_dataset_export_keeps_the_raw_rows_and_refuses_to_overwrite(synth_dataset, minari_root):
    path, dataset = synth_dataset
    export([str(path)], "bcpilot/synth-npz-v0", progress=False)
    ds = minari.load_dataset("bcpilot/synth-npz-v0")
    rows = flights(dataset.columns)
    for ep, idx in zip(ds.iterate_episodes(), rows, strict=True):
        np.testing.assert_array_equal(ep.observations, dataset.columns["x"][idx].astype(np.float32))
        np.testing.assert_array_equal(ep.actions, dataset.columns["u"][idx[:-1]].astype(np.float32))
    steps = ds.total_steps
    with pytest.raises(MinariIOError, match="exists .* --overwrite"):
        export([str(path)], "bcpilot/synth-npz-v0", progress=False)
    assert minari.load_dataset("bcpilot/synth-npz-v0").total_steps == steps  # untouched
    export([str(path)], "bcpilot/synth-npz-v0", progress=False, overwrite=True, description="again")
    again = minari.load_dataset("bcpilot/synth-npz-v0")
    assert again.total_steps == steps and again.storage.metadata["description"] == "again"
    assert not [p for p in minari_root.parent.iterdir() if p.name.startswith(".bcpilot-minari")]


def test_train_on_a_minari_dataset(synth_dataset, minari_root, tmp_path):
    path, _ = synth_dataset
    export([str(path)], "bcpilot/synth-train-v0", progress=False)
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("epochs: 2\nbatch_size: 256\nmodel: {hidden: [8]}\n")
    out = tmp_path / "model.pt"
    code = cli.main(["train", "minari:bcpilot/synth-train-v0", "--config", str(cfg),
                     "--out", str(out), "--no-plot", "--no-progress"])  # fmt: skip
    assert code == 0
    _, ckpt = load_checkpoint(out)
    assert ckpt["epoch"] == 2
    assert ckpt["data"]["dataset"] == "minari:bcpilot/synth-train-v0"
    # the folder works too, and gives the same rows
    folder = minari_root / "bcpilot" / "synth-train-v0"
    a = minari_to_dataset("minari:bcpilot/synth-train-v0")
    b = minari_to_dataset(str(folder))
    np.testing.assert_array_equal(a.columns["x"], b.columns["x"])
    assert a.meta["minari"]["sha256"] == b.meta["minari"]["sha256"]


def _foreign_dataset(dataset_id, obs_space, *, bcpilot=None):
    from minari.data_collector import EpisodeBuffer

    n = 5
    obs = np.zeros((n + 1, *obs_space.shape), np.float32)
    buf = EpisodeBuffer(observations=obs, actions=np.zeros((n, 3), np.float32),
                        rewards=np.zeros(n), terminations=np.zeros(n, bool),
                        truncations=np.eye(n, dtype=bool)[-1])  # fmt: skip
    with pytest.warns(UserWarning):  # minari's "no author / permalink" advice
        ds = minari.create_dataset_from_buffers(dataset_id, [buf], observation_space=obs_space,
                                                action_space=action_space())  # fmt: skip
    if bcpilot is not None:
        ds.storage.update_metadata({"bcpilot": bcpilot})


def test_a_dataset_with_other_spaces_or_features_is_refused(minari_root, tmp_path, caplog):
    _foreign_dataset("other/cartpole-v0", gym.spaces.Box(-1, 1, (4,), np.float32))
    with pytest.raises(
        MinariIOError, match=r"observation space has shape \(4,\), expected \(12,\)"
    ):
        minari_to_dataset("minari:other/cartpole-v0")
    out = tmp_path / "m.pt"
    assert cli.main(["train", "minari:other/cartpole-v0", "--out", str(out), "--no-plot"]) == 1
    assert not out.exists()

    old = {"feature_spec": {"version": "bcpilot-state-v0"}}
    _foreign_dataset("other/old-features-v0", observation_space(), bcpilot=old)
    with pytest.raises(MinariIOError, match="feature spec mismatch: version"):
        minari_to_dataset("minari:other/old-features-v0")

    _foreign_dataset("other/unlabelled-v0", observation_space())
    ds = minari_to_dataset("minari:other/unlabelled-v0")  # same spaces: accepted, with a warning
    assert len(ds.columns["x"]) == 5 and "records no bcpilot feature spec" in caplog.text

    with pytest.raises(MinariIOError, match="not a readable Minari dataset"):
        minari_to_dataset("minari:bcpilot/missing-v0")


def test_export_errors_are_clear(synth_dataset, minari_root, tmp_path):
    path, _ = synth_dataset
    with pytest.raises(MinariIOError, match="not both"):
        export([str(path), "x.tlog"], "bcpilot/x-v0")
    assert (
        cli.main(["export-minari", str(tmp_path / "none.tlog"), "--dataset-id", "bcpilot/x-v0"])
        == 1
    )
    assert not os.path.exists(minari_root / "bcpilot" / "x-v0")
