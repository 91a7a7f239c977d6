"""Policies: neutral, bc (numpy export, matches torch, refuses mismatched specs), factory."""

import numpy as np
import pytest
import torch

from common.errors import CheckpointError, ConfigError
from common.policy_file import save_policy_file
from companion.pilots.expert import ExpertPilot
from companion.policies import BCPolicy, NeutralPolicy, Policy, make_policy
from flightmath.features import feature_spec
from flightmath.pipeline import StatePipeline
from flightmath.tracks import polygon_track

TRACK = polygon_track("t1", n_sides=5, leg_m=15000, turn_deg=72, alt_m=1524.0)
SIZES = [12, 20, 20, 20, 20, 3]


def _random_policy_file(path, *, seed=0, sizes=SIZES, spec=None):
    rng = np.random.default_rng(seed)
    ws = [rng.normal(0, 0.5, (o, i)) for i, o in zip(sizes[:-1], sizes[1:], strict=True)]
    bs = [rng.normal(0, 0.2, o) for o in sizes[1:]]
    mean, std = rng.normal(0, 0.3, sizes[0]), rng.uniform(0.2, 2.0, sizes[0])
    save_policy_file(
        path,
        weights=ws,
        biases=bs,
        activation="tanh",
        output="tanh",
        input_mean=mean,
        input_std=std,
        meta={"feature_spec": spec or feature_spec()},
    )
    return ws, bs, mean, std


def _frames(n=50, seed=1):
    rng = np.random.default_rng(seed)
    pipe = StatePipeline(TRACK)
    out = []
    for i in range(n):
        t = 0.1 * i
        pipe.on_position(t, np.array([10.0, 250.0 * t, 1524.0]), np.array([0.0, 250.0, 0.0]))
        out.append(pipe.on_attitude(t, *rng.normal(0, 0.3, 3), *rng.normal(0, 0.1, 3)))
    return out


def test_neutral_is_zero_and_a_policy():
    p = NeutralPolicy()
    assert isinstance(p, Policy)
    np.testing.assert_array_equal(p.act(_frames(1)[0]), [0, 0, 0])


def test_bc_matches_torch_sequential(tmp_path):
    ws, bs, mean, std = _random_policy_file(tmp_path / "p.npz")
    policy = make_policy(f"bc:{tmp_path / 'p.npz'}")
    assert isinstance(policy, BCPolicy) and isinstance(policy, Policy)
    layers = []
    for w, b in zip(ws, bs, strict=True):
        lin = torch.nn.Linear(w.shape[1], w.shape[0]).double()
        with torch.no_grad():
            lin.weight.copy_(torch.from_numpy(w))
            lin.bias.copy_(torch.from_numpy(b))
        layers += [lin, torch.nn.Tanh()]
    net = torch.nn.Sequential(*layers)  # tanh after the last layer too: output "tanh"
    for f in _frames():
        with torch.no_grad():
            want = net(torch.from_numpy((f.x - mean) / std)).numpy()
        np.testing.assert_allclose(policy.act(f), want, atol=1e-6, rtol=0)


def test_bc_refuses_mismatched_feature_spec_naming_it(tmp_path):
    spec = feature_spec()
    spec["names"] = [*spec["names"][:-1], "dist_i_km"]
    _random_policy_file(tmp_path / "p.npz", spec=spec)
    with pytest.raises(CheckpointError, match="dist_i_km"):
        BCPolicy(tmp_path / "p.npz")


def test_bc_refuses_wrong_network_shape(tmp_path):
    _random_policy_file(tmp_path / "p.npz", sizes=[12, 8, 4])
    with pytest.raises(CheckpointError, match="12 -> 4"):
        BCPolicy(tmp_path / "p.npz")


def test_bc_refuses_unreadable_file(tmp_path):
    (tmp_path / "p.npz").write_bytes(b"not a policy")
    with pytest.raises(CheckpointError, match="not a readable policy file"):
        BCPolicy(tmp_path / "p.npz")


def test_make_policy():
    assert isinstance(make_policy("neutral"), NeutralPolicy)
    assert isinstance(make_policy("expert", aircraft="f15"), ExpertPilot)
    with pytest.raises(ConfigError, match="unknown pilot"):
        make_policy("autopilot")
    with pytest.raises(ConfigError, match="needs a policy file path"):
        make_policy("bc:")
    with pytest.raises(ConfigError, match="no expert practice for aircraft 'b52'"):
        make_policy("expert", aircraft="b52")


def test_bc_accepts_a_checkpoint_by_its_export(tmp_path):
    """--pilot bc:MODEL.pt (what `training train` writes) flies MODEL.policy.npz beside it;
    without that export the error says what to run."""
    _random_policy_file(tmp_path / "model.policy.npz")
    (tmp_path / "model.pt").write_bytes(b"a torch checkpoint")
    policy = make_policy(f"bc:{tmp_path / 'model.pt'}")
    assert policy.path == tmp_path / "model.policy.npz"
    (tmp_path / "other.pt").write_bytes(b"a torch checkpoint")
    with pytest.raises(CheckpointError, match="python -m training export .*other.pt"):
        make_policy(f"bc:{tmp_path / 'other.pt'}")
