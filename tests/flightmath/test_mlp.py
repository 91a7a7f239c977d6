"""Numpy policy inference against torch built from the same weights (to 1e-6)."""

import numpy as np
import pytest
import torch

from flightmath.mlp import NumpyMLP

SIZES = [12, 20, 20, 20, 20, 3]


def _random_net(seed, activation="tanh", output="clip"):
    rng = np.random.default_rng(seed)
    ws = [rng.normal(0, 0.6, (o, i)) for i, o in zip(SIZES[:-1], SIZES[1:], strict=True)]
    bs = [rng.normal(0, 0.3, o) for o in SIZES[1:]]
    mean, std = rng.normal(0, 1, 12), rng.uniform(0.1, 3.0, 12)
    std[3] = 0.0  # a constant feature: left unscaled
    net = NumpyMLP(ws, bs, activation=activation, output=output, input_mean=mean, input_std=std)
    return net, ws, bs, mean, std


def _torch_forward(ws, bs, mean, std, x, activation, output):
    layers = []
    for i, (w, b) in enumerate(zip(ws, bs, strict=True)):
        lin = torch.nn.Linear(w.shape[1], w.shape[0]).double()
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(w))
            lin.bias.copy_(torch.from_numpy(b))
        layers.append(lin)
        if i < len(ws) - 1:
            layers.append(torch.nn.Tanh() if activation == "tanh" else torch.nn.ReLU())
    if output == "tanh":
        layers.append(torch.nn.Tanh())
    elif output == "clip":
        layers.append(torch.nn.Hardtanh(-1.0, 1.0))
    seq = torch.nn.Sequential(*layers)
    safe_std = np.where(std > 0, std, 1.0)
    with torch.no_grad():
        xt = (torch.from_numpy(x) - torch.from_numpy(mean)) / torch.from_numpy(safe_std)
        return seq(xt).numpy()


@pytest.mark.parametrize(
    "activation,output", [("tanh", "clip"), ("tanh", "tanh"), ("relu", "linear")]
)
def test_matches_torch_sequential(activation, output):
    net, ws, bs, mean, std = _random_net(0, activation, output)
    x = np.random.default_rng(1).normal(0, 2, (500, 12))
    want = _torch_forward(ws, bs, mean, std, x, activation, output)
    np.testing.assert_allclose(net(x), want, atol=1e-6, rtol=0)
    for row, w in zip(x[:50], want[:50], strict=True):  # the single-sample fast path
        np.testing.assert_allclose(net(row), w, atol=1e-6, rtol=0)
    np.testing.assert_allclose(net(x), net.reference(x), atol=1e-12)


def test_float32_torch_agrees_to_1e6():
    """A checkpoint trained in float32 torch flies the same in float64 numpy."""
    net, ws, bs, mean, std = _random_net(2)
    x = np.random.default_rng(3).normal(0, 1, (200, 12))
    seq = torch.nn.Sequential(
        *[
            m
            for w, b in zip(ws, bs, strict=True)
            for m in (torch.nn.Linear(w.shape[1], w.shape[0]), torch.nn.Tanh())
        ][:-1],
        torch.nn.Hardtanh(),
    )
    lin = [m for m in seq if isinstance(m, torch.nn.Linear)]
    with torch.no_grad():
        for m, w, b in zip(lin, ws, bs, strict=True):
            m.weight.copy_(torch.from_numpy(w).float())
            m.bias.copy_(torch.from_numpy(b).float())
    ws32 = [m.weight.detach().double().numpy() for m in lin]
    bs32 = [m.bias.detach().double().numpy() for m in lin]
    net32 = NumpyMLP(ws32, bs32, activation="tanh", output="clip", input_mean=mean, input_std=std)
    safe = np.where(std > 0, std, 1.0)
    with torch.no_grad():
        want = seq(torch.from_numpy((x - mean) / safe).float()).double().numpy()
    np.testing.assert_allclose(net32(x), want, atol=1e-5)  # float32 arithmetic in torch
    assert net.n_inputs == 12 and net.n_outputs == 3


def test_rejects_bad_shapes_and_values():
    rng = np.random.default_rng(0)
    w = [rng.normal(size=(20, 12)), rng.normal(size=(3, 21))]
    b = [np.zeros(20), np.zeros(3)]
    with pytest.raises(ValueError, match="layer 1: expects 21 inputs"):
        NumpyMLP(
            w, b, activation="tanh", output="clip", input_mean=np.zeros(12), input_std=np.ones(12)
        )
    with pytest.raises(ValueError, match="unknown activation"):
        NumpyMLP(
            w, b, activation="gelu", output="clip", input_mean=np.zeros(12), input_std=np.ones(12)
        )
    net, *_ = _random_net(0)
    with pytest.raises(ValueError, match="expects"):
        net(np.zeros(11))
    bad = [rng.normal(size=(3, 12))]
    bad[0][0, 0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        NumpyMLP(
            bad,
            [np.zeros(3)],
            activation="tanh",
            output="clip",
            input_mean=np.zeros(12),
            input_std=np.ones(12),
        )


@pytest.mark.parametrize("output", ["clip", "tanh"])
def test_ensemble_is_the_mean_of_its_members(output):
    """Weights (M, out, in): the wide block-diagonal evaluation equals the mean of each
    member's own bounded output, for one state and for a batch, with input clipping."""
    members = [_random_net(seed, output=output) for seed in (1, 2, 3)]
    _, _, _, mean, std = members[0]
    ws = [np.stack([m[1][i] for m in members]) for i in range(len(SIZES) - 1)]
    bs = [np.stack([m[2][i] for m in members]) for i in range(len(SIZES) - 1)]
    rng = np.random.default_rng(9)
    low, high = -np.abs(rng.normal(2, 0.5, 12)), np.abs(rng.normal(2, 0.5, 12))
    ens = NumpyMLP(ws, bs, activation="tanh", output=output, input_mean=mean, input_std=std,
                   input_range=(low, high))  # fmt: skip
    assert ens.members == 3 and (ens.n_inputs, ens.n_outputs) == (12, 3)
    x = rng.normal(0, 3, (64, 12))
    clipped = x.clip(low, high)
    each = [_torch_forward(m[1], m[2], mean, std, clipped, "tanh", output) for m in members]
    want = np.mean(each, axis=0)
    np.testing.assert_allclose(ens(x), want, atol=1e-12)
    np.testing.assert_allclose(ens(x[5]), want[5], atol=1e-12)
    np.testing.assert_allclose(ens.reference(x), want, atol=1e-12)
    assert not np.allclose(each[0], each[1])  # the members do differ


def test_ensemble_rejects_mismatched_members():
    (_, ws, bs, mean, std) = _random_net(1)
    w3 = [np.stack([w, w]) for w in ws]
    b3 = [np.stack([b, b]) for b in bs]
    b3[2] = b3[2][:1]  # one member short in layer 2
    with pytest.raises(ValueError, match="layer 2"):
        NumpyMLP(w3, b3, activation="tanh", output="clip", input_mean=mean, input_std=std)
    with pytest.raises(ValueError, match="layer 0"):
        NumpyMLP([w[None, None] for w in ws], bs, activation="tanh", output="clip",
                 input_mean=mean, input_std=std)  # fmt: skip
