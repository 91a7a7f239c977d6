"""Perception delay (issue 19, the pilot's reaction time): a dataset pairs each label with the
state of ``perception_delay_s`` earlier, the checkpoint and policy file carry the delay, and
the companion feeds the network that old a state. A mismatched fine-tune is refused."""

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from common.errors import CheckpointError
from common.policy_file import load_policy_file
from companion.policies import BCPolicy
from flightmath.pipeline import Frame
from training import finetune, train
from training.checkpoint import load_checkpoint
from training.config import DatasetConfig, MirrorConfig, ResampleConfig
from training.datafile import load_dataset, save_dataset
from training.dataset import build_dataset
from training.samples import STATE_COLUMNS, delay_states, empty_columns

REPO = Path(__file__).resolve().parents[2]


def test_delay_states_takes_the_state_columns_from_that_long_ago():
    cols = empty_columns(6)
    cols["t_s"][:] = [0.0, 0.1, 0.2, 0.3, 0.6, 0.7]  # 0.4 and 0.5 were not labelled
    cols["x"][:, 0] = np.arange(6)
    cols["u"][:, 0] = 10 + np.arange(6)
    cols["label_t_s"][:] = cols["t_s"] + 0.1
    out, dropped = delay_states(cols, 0.2)
    # at 0.2 the state of 0.0; at 0.3 that of 0.1; at 0.6 the state of 0.4 is missing and
    # the latest older one (0.3) is not it; at 0.7 that of 0.5, missing too
    assert dropped == 4 and out["x"][:, 0].tolist() == [0.0, 1.0]
    assert out["u"][:, 0].tolist() == [12.0, 13.0]  # labels stay theirs
    assert out["t_s"].tolist() == [0.0, 0.1]
    assert out["label_t_s"].tolist() == pytest.approx([0.3, 0.4])
    same, none = delay_states(cols, 0.0)
    assert same is cols and none == 0
    assert {"x", "t_s", "waypoint_k"} <= set(STATE_COLUMNS) and "u" not in STATE_COLUMNS


def test_a_delayed_dataset_pairs_each_label_with_the_older_state(synth_log):
    path, _ = synth_log
    plain, _ = build_dataset([path], DatasetConfig(mirror=MirrorConfig(enabled=False),
                             resample=ResampleConfig(enabled=False)), progress=False)  # fmt: skip
    delayed, meta = build_dataset([path], DatasetConfig(perception_delay_s=0.2,
                                  mirror=MirrorConfig(enabled=False), resample=ResampleConfig(enabled=False)),
                                  progress=False)  # fmt: skip
    assert meta["config"]["perception_delay_s"] == 0.2
    n_segments = len(np.unique(plain["segment_id"]))
    assert len(delayed["x"]) == len(plain["x"]) - 2 * n_segments  # each segment's first two
    by_t = {
        (s, round(t, 3)): i
        for i, (s, t) in enumerate(zip(plain["segment_id"], plain["t_s"], strict=True))
    }
    for r in range(0, len(delayed["x"]), 97):
        seg = delayed["segment_id"][r]
        state = by_t[(seg, round(delayed["t_s"][r], 3))]
        label = by_t[(seg, round(delayed["t_s"][r] + 0.2, 3))]
        assert np.array_equal(delayed["x"][r], plain["x"][state])
        assert np.array_equal(delayed["u"][r], plain["u"][label])
        assert delayed["label_t_s"][r] == plain["label_t_s"][label]
    assert meta["sources"][0]["counts"]["no_delayed_state"] == 2 * n_segments


def _train(data, out, *extra):
    p = argparse.ArgumentParser()
    train.add_arguments(p)
    args = [str(data), "--out", str(out), "--epochs", "1", "--config",
            str(REPO / "configs/train/paper.yaml"), "--no-plot", "--no-progress", *extra]  # fmt: skip
    return train.run(p.parse_args(args))


def _finetune(base, data, out):
    p = argparse.ArgumentParser()
    finetune.add_arguments(p)
    return finetune.run(p.parse_args([str(base), str(data), "--out", str(out), "--epochs", "1",
                                      "--no-plot", "--no-progress"]))  # fmt: skip


def test_the_delay_travels_to_the_policy_file_and_the_companion_flies_it(synth_log, tmp_path):
    path, _ = synth_log
    columns, meta = build_dataset([path], DatasetConfig(perception_delay_s=0.3), progress=False)
    data = tmp_path / "delayed.npz"
    save_dataset(data, columns, meta)
    assert _train(data, tmp_path / "m.pt") == 0
    _, ck = load_checkpoint(tmp_path / "m.pt")
    assert ck["perception_delay_s"] == 0.3
    npz = tmp_path / "m.policy.npz"
    _, pmeta = load_policy_file(npz)
    assert pmeta["perception_delay_s"] == 0.3
    policy = BCPolicy(npz)
    assert policy.perception_delay_s == 0.3
    policy.reset(None, rng=np.random.default_rng(0))
    xs = np.random.default_rng(1).normal(size=(8, 12))

    def frame(k):
        z = np.zeros(3)
        return Frame(t_s=round(0.1 * k, 3), x=xs[k], position_enu=z, velocity_enu=z,
                     attitude_rad=z, euler_rates_rad_s=z, waypoint_k=0, passed=None)  # fmt: skip

    got = [policy.act(frame(k)) for k in range(8)]
    want = [policy.net(xs[max(k - 3, 0)]) for k in range(8)]  # 0.3 s = three frames back
    assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
    policy.reset(None, rng=np.random.default_rng(0))  # a new episode forgets the old states
    assert np.array_equal(policy.act(frame(5)), policy.net(xs[5]))
    # an undelayed dataset trains a policy whose file has no delay at all (as before)
    plain = load_dataset(data)
    plain.meta["config"]["perception_delay_s"] = 0.0
    save_dataset(tmp_path / "plain.npz", plain.columns, plain.meta)
    assert _train(tmp_path / "plain.npz", tmp_path / "p.pt") == 0
    assert "perception_delay_s" not in load_policy_file(tmp_path / "p.policy.npz")[1]
    assert BCPolicy(tmp_path / "p.policy.npz").perception_delay_s == 0.0


def test_a_fine_tune_on_data_of_another_delay_is_refused(
    synth_log, synth_dataset, tmp_path, caplog
):
    plain_data, _ = synth_dataset
    assert _train(plain_data, tmp_path / "base.pt") == 0
    path, _ = synth_log
    columns, meta = build_dataset([path], DatasetConfig(perception_delay_s=0.2), progress=False)
    save_dataset(tmp_path / "d.npz", columns, meta)
    assert _finetune(tmp_path / "base.pt", tmp_path / "d.npz", tmp_path / "ft.pt") == 1
    assert "perception delay of 0.2 s" in caplog.text and not (tmp_path / "ft.pt").exists()


def test_a_bad_delay_in_a_policy_file_is_refused(synth_dataset, tmp_path):
    data, _ = synth_dataset
    assert _train(data, tmp_path / "m.pt") == 0
    net, meta = load_policy_file(tmp_path / "m.policy.npz")
    with np.load(tmp_path / "m.policy.npz") as z:
        arrays = {k: z[k] for k in z.files}
    for bad in (-0.1, 5.0, "soon"):
        m = json.loads(str(arrays["meta"]))
        m["perception_delay_s"] = bad
        arrays["meta"] = np.array(json.dumps(m))
        np.savez(tmp_path / "bad.policy.npz", **arrays)
        with pytest.raises(CheckpointError, match="perception_delay_s"):
            BCPolicy(tmp_path / "bad.policy.npz")


def test_a_delay_between_two_frames_interpolates_the_state_columns():
    """0.25 s at 10 Hz: the state halfway between the frames of 0.2 and 0.3 s earlier; the
    labels stay theirs; not across a waypoint switch (the earlier frame's state there); roll
    and yaw the shorter way round their wrap; a state with a lost frame beside it dropped."""
    cols = empty_columns(8)
    cols["t_s"][:] = [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 0.8]  # 0.6 was not labelled
    cols["x"][:, 0] = np.arange(8)
    cols["x"][:, 1] = [0.0, 0.1, 0.2, 0.45, -0.45, -0.3, -0.2, -0.1]  # roll_n across +-0.5
    cols["waypoint_k"][:] = [0, 0, 0, 0, 0, 1, 1, 1]
    cols["u"][:, 0] = 10 + np.arange(8)
    out, dropped = delay_states(cols, 0.25, interpolated=True)
    # 0.3: between 0.0 and 0.1; 0.4: 0.1-0.2; 0.5: 0.2-0.3; 0.7: 0.4-0.5 cross a waypoint
    # switch, so 0.4's own; 0.8: 0.5-0.6, and 0.6 is missing: the 0.5 frame is 0.05 s old, kept
    assert dropped == 3
    assert out["x"][:, 0].tolist() == pytest.approx([0.5, 1.5, 2.5, 4.0, 5.0])
    assert out["t_s"].tolist() == pytest.approx([0.05, 0.15, 0.25, 0.4, 0.5])
    assert out["u"][:, 0].tolist() == [13.0, 14.0, 15.0, 16.0, 17.0]
    assert out["waypoint_k"].tolist() == [0, 0, 0, 0, 1]
    assert out["x"][:, 1].tolist() == pytest.approx([0.05, 0.15, 0.325, -0.45, -0.3])
    cols["x"][:, 1] = [0.0, 0.0, 0.45, -0.45, 0.0, 0.0, 0.0, 0.0]
    cols["attitude_rad"][:, 2] = [0, 0, 3.1, -3.1, 0, 0, 0, 0]  # yaw across +-pi
    out, _ = delay_states(cols, 0.25, interpolated=True)
    assert out["x"][2, 1] == pytest.approx(0.5)  # 0.45 -> -0.45 the short way: through 0.5
    assert out["attitude_rad"][2, 2] == pytest.approx(np.pi)  # 3.1 -> -3.1 through pi
    assert out["attitude_rad"][1, 2] == pytest.approx(1.55)  # 0 -> 3.1: no wrap
    assert out["attitude_rad"][3, 2] == 0.0  # the 0.4 frame's own (the waypoint switch)
    step, _ = delay_states(cols, 0.2, interpolated=True)  # a whole number of frames
    same, _ = delay_states(cols, 0.2)
    assert all(np.array_equal(step[k], same[k]) for k in same)


def test_a_delay_between_frames_travels_to_the_policy_and_is_flown_so(synth_log, tmp_path, caplog):
    path, _ = synth_log
    cfg = DatasetConfig(perception_delay_s=0.25, perception_delay_interpolated=True)
    columns, meta = build_dataset([path], cfg, progress=False)
    assert meta["config"]["perception_delay_interpolated"] is True
    data = tmp_path / "between.npz"
    save_dataset(data, columns, meta)
    assert _train(data, tmp_path / "m.pt") == 0
    _, ck = load_checkpoint(tmp_path / "m.pt")
    assert ck["perception_delay_s"] == 0.25 and ck["perception_delay_interpolated"] is True
    npz = tmp_path / "m.policy.npz"
    assert load_policy_file(npz)[1]["perception_delay_interpolated"] is True
    policy = BCPolicy(npz)
    assert policy.delay_interpolated
    xs = np.random.default_rng(1).normal(size=(8, 12))
    xs[:, 1] = np.linspace(-0.2, 0.2, 8)  # roll_n inside its range

    def frame(k, wp=0):
        z = np.zeros(3)
        return Frame(t_s=round(0.1 * k, 3), x=xs[k], position_enu=z, velocity_enu=z,
                     attitude_rad=z, euler_rates_rad_s=z, waypoint_k=wp, passed=None)  # fmt: skip

    policy.reset(None, rng=np.random.default_rng(0))
    got = [policy.act(frame(k)) for k in range(8)]
    for k in range(3, 8):  # halfway between the states of 3 and 2 frames back
        assert np.allclose(got[k], policy.net(0.5 * (xs[k - 3] + xs[k - 2])), atol=1e-12)
    assert np.array_equal(got[0], policy.net(xs[0]))  # younger than the delay: the first state
    policy.reset(None, rng=np.random.default_rng(0))
    got = [policy.act(frame(k, wp=int(k >= 4))) for k in range(8)]
    assert np.array_equal(got[6], policy.net(xs[3]))  # frames 3 and 4 straddle the switch
    # a fine-tune of this base on data paired at whole frames is refused
    plain, pmeta = build_dataset([path], DatasetConfig(perception_delay_s=0.25), progress=False)
    save_dataset(tmp_path / "step.npz", plain, pmeta)
    assert _finetune(tmp_path / "m.pt", tmp_path / "step.npz", tmp_path / "ft.pt") == 1
    assert "perception_delay_interpolated" in caplog.text and not (tmp_path / "ft.pt").exists()
    with pytest.raises(ValueError, match="needs perception_delay_s"):
        DatasetConfig(perception_delay_interpolated=True)


def test_a_bad_interpolation_flag_or_a_drawn_delay_with_it_is_refused(synth_dataset, tmp_path):
    data, _ = synth_dataset
    assert _train(data, tmp_path / "m.pt") == 0
    with np.load(tmp_path / "m.policy.npz") as z:
        arrays = {k: z[k] for k in z.files}
    for extra in ({"perception_delay_interpolated": True},  # no delay
                  {"perception_delay_s": 0.25, "perception_delay_interpolated": "yes"},
                  {"perception_delay_s": 0.25, "perception_delay_interpolated": True,
                   "sampling": {"version": 1, "delay": {"kind": "uniform",
                                                         "range_s": [0.2, 0.3]}}}):  # fmt: skip
        m = {**json.loads(str(arrays["meta"])), **extra}
        arrays["meta"] = np.array(json.dumps(m))
        np.savez(tmp_path / "bad.policy.npz", **arrays)
        with pytest.raises(CheckpointError, match="perception_delay_interpolated|between two"):
            BCPolicy(tmp_path / "bad.policy.npz")
