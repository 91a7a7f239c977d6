"""Warm starts (``training train --init``, issue 18's warm-started DAgger rounds): the new
training begins as the initial checkpoint's function under its own split's input statistics.
Real torch training on tiny synthetic datasets."""

import argparse
from pathlib import Path

import numpy as np
import pytest
import torch

from training import train
from training.checkpoint import load_checkpoint
from training.config import DatasetConfig
from training.datafile import save_dataset
from training.dataset import build_dataset
from training.model import ModelArgs, PolicyNet
from training.synthlog import write_synthetic_log

REPO = Path(__file__).resolve().parents[2]
PAPER = str(REPO / "configs" / "train" / "paper.yaml")
BCPILOT = str(REPO / "configs" / "train" / "bcpilot.yaml")


def _train(*argv) -> int:
    p = argparse.ArgumentParser()
    train.add_arguments(p)
    return train.run(p.parse_args([str(a) for a in argv]))


def _net(members: int, seed: int, clip: bool = False) -> PolicyNet:
    net = PolicyNet(ModelArgs(n_inputs=12, hidden=(20, 20), activation="tanh",
                              output="clip", clip_inputs=clip, members=members))  # fmt: skip
    net.init_weights(kind="xavier_uniform", gain=1.0,
                     generator=torch.Generator().manual_seed(seed))  # fmt: skip
    with torch.no_grad():  # non-zero biases, so the shift in the first layer matters
        for layers in net.member_layers:
            for la in layers:
                la.bias.uniform_(-0.5, 0.5, generator=torch.Generator().manual_seed(seed + 1))
    return net


@pytest.mark.parametrize("members", [1, 3])
def test_restandardised_weights_compute_the_base_function(members):
    rng = np.random.default_rng(0)
    base, new = _net(members, 1), _net(members, 2)
    base.set_normalisation(rng.normal(0, 3, 12), rng.uniform(0.5, 4, 12))
    new.set_normalisation(rng.normal(0, 3, 12), rng.uniform(0.5, 4, 12))
    x = torch.as_tensor(rng.normal(0, 5, (500, 12)), dtype=torch.float32)
    before = new(x)
    new.load_weights_restandardised(base)
    with torch.no_grad():
        got, want = new(x), base(x)
    assert not torch.allclose(before, want, atol=1e-3)  # the check can fail
    torch.testing.assert_close(got, want, rtol=0, atol=2e-5)
    # the buffers are the new network's own: only the weights moved
    assert not torch.equal(new.input_mean, base.input_mean)


def test_restandardising_refuses_another_architecture():
    with pytest.raises(ValueError, match="initial network"):
        _net(3, 1).load_weights_restandardised(_net(1, 1))


@pytest.fixture(scope="module")
def datasets(tmp_path_factory, task1):
    """Two synthetic flights: the initial policy's data and a bigger aggregate."""
    track, origin = task1
    d = tmp_path_factory.mktemp("warm")
    out = []
    for name, secs, seed in (("small", (200.0,), 3), ("big", (200.0, 120.0), 4)):
        write_synthetic_log(d / f"{name}.tlog", track, origin, episode_s=secs,
                            rng=np.random.default_rng(seed))  # fmt: skip
        cols, meta = build_dataset([d / f"{name}.tlog"], DatasetConfig(), progress=False)
        out.append(save_dataset(d / f"{name}.npz", cols, meta))
    return out


@pytest.mark.parametrize("config", [PAPER, BCPILOT])
def test_a_warm_start_begins_as_its_initial_policy(datasets, tmp_path, config):
    small, big = datasets
    first = tmp_path / "first.pt"
    assert _train(small, "--out", first, "--config", config, "--epochs", 2, "--no-plot",
                  "--no-progress") == 0  # fmt: skip
    warm = tmp_path / "warm.pt"
    assert _train(big, "--out", warm, "--config", config, "--epochs", 2, "--init", first,
                  "--save-every", "0", "--lr", "0.005", "--no-plot", "--no-progress") == 0  # fmt: skip
    m0, c0 = load_checkpoint(first)
    mw0, cw0 = load_checkpoint(train.epoch_path(warm, 0))
    mw, cw = load_checkpoint(warm)
    # its own split's statistics, not the initial policy's
    assert cw0["normalisation"]["mean"] != c0["normalisation"]["mean"]
    # at epoch 0 the same function on states inside both input ranges
    x = np.load(small)["x"].astype(np.float32)
    if m0.args.clip_inputs:
        lo = torch.maximum(m0.input_low, mw0.input_low)
        hi = torch.minimum(m0.input_high, mw0.input_high)
        xt = torch.minimum(torch.maximum(torch.as_tensor(x), lo), hi)
    else:
        xt = torch.as_tensor(x)
    with torch.no_grad():
        torch.testing.assert_close(mw0(xt), m0(xt), rtol=0, atol=1e-5)
        assert not torch.allclose(mw(xt), m0(xt), atol=1e-4)  # and then it trains
    assert cw["init"]["path"] == str(first) and cw["init"]["epoch"] == 2
    assert cw["history"]["lr"][1] == pytest.approx(0.005)
    # a training from scratch records no init
    assert "init" not in c0


def test_a_warm_start_from_another_network_is_refused(datasets, tmp_path, caplog):
    small, big = datasets
    first = tmp_path / "first.pt"
    assert _train(small, "--out", first, "--config", PAPER, "--epochs", 1, "--no-plot",
                  "--no-progress") == 0  # fmt: skip
    out = tmp_path / "warm.pt"
    assert _train(big, "--out", out, "--config", BCPILOT, "--epochs", 1, "--init", first,
                  "--no-plot", "--no-progress") == 1  # fmt: skip
    assert "--init" in caplog.text and "initial network" in caplog.text
    assert not out.exists()
    assert _train(big, "--out", out, "--config", PAPER, "--epochs", 1, "--init",
                  tmp_path / "missing.pt", "--no-plot", "--no-progress") == 1  # fmt: skip
    assert "no such checkpoint" in caplog.text and not out.exists()
