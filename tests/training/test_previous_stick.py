"""The previous stick as an input (issue 19, "state that carries the pilot's dynamics"): a
dataset built with ``previous_stick`` appends to each frame's state the stick the vehicle
reported being flown then; training, the checkpoint and the policy file carry the 15-input
spec; the companion feeds the network its own last command; mismatches are refused."""

import argparse
from pathlib import Path

import numpy as np
import pytest

from common.errors import CheckpointError
from common.policy_file import load_policy_file, save_policy_file
from companion.policies import BCPolicy, flown_stick
from flightmath.features import (
    FEATURE_VERSION_PREVIOUS_STICK,
    N_FEATURES,
    feature_spec,
)
from flightmath.pipeline import Frame
from training import finetune, train
from training.checkpoint import load_checkpoint
from training.config import DatasetConfig, MirrorConfig, ResampleConfig
from training.datafile import DatasetError, load_dataset, save_dataset
from training.dataset import build_dataset
from training.minari_export import export
from training.minari_io import MinariIOError

REPO = Path(__file__).resolve().parents[2]
RAW = dict(mirror=MirrorConfig(enabled=False), resample=ResampleConfig(enabled=False))


def test_each_frame_carries_the_stick_flown_when_it_was_observed(synth_log):
    """With RC labels (lag 1), the label of frame k is u_k and the vehicle reports u_k at
    frame k + 1: so the previous stick of frame k + 1 is exactly the label of frame k."""
    path, flight = synth_log
    plain, _ = build_dataset([path], DatasetConfig(**RAW), progress=False)
    prev, meta = build_dataset([path], DatasetConfig(previous_stick=True, **RAW), progress=False)
    assert meta["feature_spec"] == feature_spec(True)
    assert prev["x"].shape == (len(prev["t_s"]), N_FEATURES + 3)
    # the same frames' states and labels as without it (none lacks a report here but the
    # very first of each segment, if any)
    by_t = {(s, round(t, 3)): i for i, (s, t) in enumerate(zip(plain["segment_id"], plain["t_s"], strict=True))}  # fmt: skip
    rows = [by_t[(s, round(t, 3))] for s, t in zip(prev["segment_id"], prev["t_s"], strict=True)]
    np.testing.assert_array_equal(prev["x"][:, :N_FEATURES], plain["x"][rows])
    np.testing.assert_array_equal(prev["u"], plain["u"][rows])
    dropped = meta["sources"][0]["counts"]["no_previous_stick"]
    assert len(prev["t_s"]) == len(plain["t_s"]) - dropped and dropped <= 2
    consecutive = (np.diff(prev["segment_id"]) == 0) & np.isclose(np.diff(prev["t_s"]), 0.1)
    assert consecutive.sum() > 2000
    np.testing.assert_array_equal(
        prev["x"][1:, N_FEATURES:][consecutive], prev["u"][:-1][consecutive]
    )
    # the stick really moves (the check above is not of zeros)
    assert np.std(prev["x"][:, N_FEATURES]) > 0.05


def test_the_mirrored_twin_mirrors_the_previous_stick_as_an_action(synth_log):
    path, _ = synth_log
    cols, _ = build_dataset([path], DatasetConfig(previous_stick=True,
                            resample=ResampleConfig(enabled=False)), progress=False)  # fmt: skip
    twins = np.flatnonzero(cols["mirrored"])
    src = cols["twin_of"][twins]
    np.testing.assert_array_equal(cols["x"][twins, N_FEATURES:],
                                  cols["x"][src, N_FEATURES:] * [-1, 1, -1])  # fmt: skip


def _train(data, out, *extra):
    p = argparse.ArgumentParser()
    train.add_arguments(p)
    args = [str(data), "--out", str(out), "--epochs", "1", "--config",
            str(REPO / "configs/train/paper.yaml"), "--no-plot", "--no-progress", *extra]  # fmt: skip
    return train.run(p.parse_args(args))


def _frame(k, x):
    z = np.zeros(3)
    return Frame(t_s=round(0.1 * k, 3), x=x, position_enu=z, velocity_enu=z, attitude_rad=z,
                 euler_rates_rad_s=z, waypoint_k=0, passed=None)  # fmt: skip


@pytest.fixture(scope="module")
def prev_data(synth_log, tmp_path_factory):
    path, _ = synth_log
    cols, meta = build_dataset([path], DatasetConfig(previous_stick=True), progress=False)
    out = tmp_path_factory.mktemp("prev") / "prev.npz"
    save_dataset(out, cols, meta)
    return out


def test_the_spec_travels_to_the_policy_and_the_companion_feeds_its_own_last_command(
    prev_data, tmp_path
):
    assert _train(prev_data, tmp_path / "m.pt") == 0
    model, ck = load_checkpoint(tmp_path / "m.pt")
    assert ck["feature_spec"]["version"] == FEATURE_VERSION_PREVIOUS_STICK
    assert model.args.n_inputs == 15
    net, meta = load_policy_file(tmp_path / "m.policy.npz")
    assert net.n_inputs == 15 and meta["feature_spec"] == feature_spec(True)
    policy = BCPolicy(tmp_path / "m.policy.npz")
    assert policy.previous_stick
    xs = np.random.default_rng(1).normal(size=(6, N_FEATURES)) * 0.3
    for _ in range(2):  # a new episode starts again from neutral sticks
        policy.reset(None, rng=np.random.default_rng(0))
        prev, got = np.zeros(3), []
        for k in range(6):
            u = policy.act(_frame(k, xs[k]))
            np.testing.assert_array_equal(u, net(np.concatenate([xs[k], prev])))
            prev = np.clip(u, -1, 1)
            got.append(u)
        assert not np.allclose(got[0], got[1])


def test_what_the_companion_flies_is_what_the_policy_remembers():
    np.testing.assert_array_equal(flown_stick(np.array([0.2, -1.5, 0.1])), [0.2, -1.0, 0.1])
    np.testing.assert_array_equal(flown_stick(np.array([np.nan, 0.1, 0.1])), [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(flown_stick([1.0, 2.0]), [0.0, 0.0, 0.0])


def test_a_network_of_the_wrong_width_for_its_spec_is_refused(prev_data, synth_dataset, tmp_path):
    plain_data, _ = synth_dataset
    assert _train(plain_data, tmp_path / "p.pt") == 0
    net, meta = load_policy_file(tmp_path / "p.policy.npz")
    with np.load(tmp_path / "p.policy.npz") as z:
        arrays = {k: z[k] for k in z.files}
    n = sum(1 for k in arrays if k.startswith("W"))
    save_policy_file(tmp_path / "bad.policy.npz",
                     weights=[arrays[f"W{i}"] for i in range(n)],
                     biases=[arrays[f"b{i}"] for i in range(n)], activation=meta["activation"],
                     output=meta["output"], input_mean=arrays["input_mean"],
                     input_std=arrays["input_std"], meta={**meta, "feature_spec": feature_spec(True)})  # fmt: skip
    with pytest.raises(CheckpointError, match="needs 15 -> 3"):
        BCPolicy(tmp_path / "bad.policy.npz")
    # a dataset whose x does not have its spec's width is refused on loading
    ds = load_dataset(prev_data)
    save_dataset(
        tmp_path / "cut.npz", {**ds.columns, "x": ds.columns["x"][:, :N_FEATURES]}, ds.meta
    )
    with pytest.raises(DatasetError, match="15 inputs"):
        load_dataset(tmp_path / "cut.npz")


def test_fine_tuning_across_the_two_specs_is_refused(prev_data, synth_dataset, tmp_path, caplog):
    plain_data, _ = synth_dataset
    assert _train(plain_data, tmp_path / "base.pt") == 0
    p = argparse.ArgumentParser()
    finetune.add_arguments(p)
    args = p.parse_args([str(tmp_path / "base.pt"), str(prev_data), "--out",
                         str(tmp_path / "ft.pt"), "--epochs", "1", "--no-plot", "--no-progress"])  # fmt: skip
    assert finetune.run(args) == 1
    assert "feature" in caplog.text and not (tmp_path / "ft.pt").exists()


def test_a_previous_stick_dataset_is_not_exported_to_minari(prev_data, tmp_path, monkeypatch):
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path / "minari"))
    with pytest.raises(MinariIOError, match="previous_stick"):
        export([str(prev_data)], "bcpilot/prev-v0", progress=False)
