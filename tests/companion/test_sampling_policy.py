"""The sampling BC policy (issue 19, lever 2): a policy file's sampling record, AR(1) stick
noise and one ensemble member per segment, drawn from the companion's seed."""

import dataclasses
import json

import numpy as np
import pytest

from common.errors import CheckpointError
from common.policy_file import load_policy_file, save_policy_file
from companion.policies import BCPolicy, StateStickNoise, StickNoise, make_policy, member_net
from flightmath.features import feature_spec
from flightmath.noise_scale import LogVarianceModel
from flightmath.pipeline import StatePipeline
from flightmath.tracks import polygon_track

TRACK = polygon_track("t1", n_sides=5, leg_m=15000, turn_deg=72, alt_m=1524.0)
SIZES = [12, 16, 16, 3]
NOISE = {"kind": "ar1", "rho": [0.5, 0.2, 0.0], "sigma": [0.1, 0.04, 0.01], "scale": 1.0}


def _policy_file(path, *, members=3, sampling=None, seed=0, delay_s=None):
    rng = np.random.default_rng(seed)
    lead = (members,) if members > 1 else ()
    ws = [rng.normal(0, 0.4, (*lead, o, i)) for i, o in zip(SIZES[:-1], SIZES[1:], strict=True)]
    bs = [rng.normal(0, 0.1, (*lead, o)) for o in SIZES[1:]]
    meta = {"feature_spec": feature_spec()}
    if sampling is not None:
        meta["sampling"] = sampling
    if delay_s is not None:
        meta["perception_delay_s"] = delay_s
    save_policy_file(path, weights=ws, biases=bs, activation="tanh", output="clip",
                     input_mean=np.zeros(12), input_std=np.ones(12), meta=meta)  # fmt: skip
    return path


def _frames(n=300):
    """Frames along task 1 (waypoint_k advances every 60 frames, as if waypoints passed)."""
    rng = np.random.default_rng(1)
    pipe = StatePipeline(TRACK)
    out = []
    for i in range(n):
        t = 0.1 * i
        pipe.on_position(t, np.array([10.0, 250.0 * t, 1524.0]), np.array([0.0, 250.0, 0.0]))
        f = pipe.on_attitude(t, *rng.normal(0, 0.3, 3), *rng.normal(0, 0.1, 3))
        out.append(dataclasses.replace(f, waypoint_k=i // 60))
    return out


def _fly(policy, frames, seed):
    policy.reset(TRACK, rng=np.random.default_rng(seed))
    return np.array([policy.act(f) for f in frames])


def test_a_file_without_a_record_flies_the_mean_and_draws_nothing(tmp_path):
    p = make_policy(f"bc:{_policy_file(tmp_path / 'p.npz')}")
    assert p.name == "bc" and not p.samples
    frames = _frames(50)
    rng = np.random.default_rng(5)
    p.reset(TRACK, rng=rng)
    u = np.array([p.act(f) for f in frames])
    np.testing.assert_allclose(u, p.net(np.array([f.x for f in frames])), atol=1e-12)
    assert rng.integers(2**63) == np.random.default_rng(5).integers(2**63)  # untouched


def test_ar1_noise_is_seeded_and_has_the_fitted_texture(tmp_path):
    rec = {"version": 1, "member": "mean", "noise": NOISE}
    p = BCPolicy(_policy_file(tmp_path / "p.npz", sampling=rec))
    assert p.name == "bc-sampling" and p.samples
    frames = _frames(300)
    a, b, c = _fly(p, frames, 7), _fly(p, frames, 7), _fly(p, frames, 8)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-3
    mean = p.net(np.array([f.x for f in frames]))
    assert np.abs(a - mean).max() > 0.05 and np.all(np.abs(a) <= 1.0)


def test_stick_noise_process_statistics():
    n = StickNoise(NOISE["rho"], NOISE["sigma"], scale=2.0)
    n.reset(np.random.default_rng(0))
    x = np.array([n.step() for _ in range(40000)])
    np.testing.assert_allclose(x.std(axis=0), 2.0 * np.array(NOISE["sigma"]), rtol=0.05)
    lag1 = [np.corrcoef(x[1:, k], x[:-1, k])[0, 1] for k in range(3)]
    np.testing.assert_allclose(lag1, NOISE["rho"], atol=0.03)
    with pytest.raises(ValueError):
        StickNoise([1.0, 0, 0], [0.1, 0.1, 0.1])


def test_member_per_segment_follows_one_member_until_the_waypoint_changes(tmp_path):
    rec = {"version": 1, "member": "per_segment", "noise": None}
    path = _policy_file(tmp_path / "p.npz", members=3, sampling=rec)
    p = BCPolicy(path)
    net, _ = load_policy_file(path)
    members = [member_net(net, m) for m in range(3)]
    frames = _frames(300)
    x = np.array([f.x for f in frames])
    np.testing.assert_allclose(np.mean([m(x) for m in members], axis=0), net(x), atol=1e-12)
    u = _fly(p, frames, 3)
    chosen = []
    for seg in range(5):  # each segment is exactly one member's answers
        rows = slice(60 * seg, 60 * seg + 60)
        hits = [m for m in range(3) if np.allclose(u[rows], members[m](x[rows]), atol=1e-12)]
        assert len(hits) == 1
        chosen.append(hits[0])
    assert len(set(chosen)) > 1  # segments follow different members
    np.testing.assert_array_equal(_fly(p, frames, 3), u)  # the same seed, the same members
    assert any(not np.allclose(_fly(p, frames, s), u) for s in range(4, 12))


@pytest.mark.parametrize(
    "record, why",
    [
        ({"version": 2, "member": "mean", "noise": None}, "version"),
        ({"version": 1, "member": "vote", "noise": None}, "member"),
        ({"version": 1, "member": "mean", "noise": None, "temperature": 1}, "unknown keys"),
        ({"version": 1, "member": "mean", "noise": {"kind": "gauss"}}, "ar1"),
        ({"version": 1, "member": "mean", "noise": {"kind": "ar1", "rho": [0, 0]}}, "AR"),
        ({"version": 1, "member": "mean", "noise": {**NOISE, "kind": "ar1_state"}}, "AR"),
        (
            {
                "version": 1,
                "member": "mean",
                "noise": {**NOISE, "kind": "ar1_state", "state": {"weights": []}},
            },
            "AR",
        ),
    ],
)
def test_an_unknown_record_is_refused(tmp_path, record, why):
    path = _policy_file(tmp_path / "p.npz", sampling=record)
    with pytest.raises(CheckpointError, match=why):
        BCPolicy(path)


def test_member_per_segment_needs_an_ensemble(tmp_path):
    rec = {"version": 1, "member": "per_segment", "noise": None}
    with pytest.raises(CheckpointError, match="ensemble"):
        BCPolicy(_policy_file(tmp_path / "p.npz", members=1, sampling=rec))


def test_the_record_is_plain_json_in_the_file(tmp_path):
    rec = {"version": 1, "member": "mean", "noise": NOISE}
    path = _policy_file(tmp_path / "p.npz", sampling=rec)
    with np.load(path) as z:
        assert json.loads(str(z["meta"]))["sampling"] == rec


def test_the_noise_offset_is_added_to_every_frame():
    n = StickNoise([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], offset=[0.01, -0.02, 0.003])
    n.reset(np.random.default_rng(0))
    np.testing.assert_array_equal(n.step(), [0.01, -0.02, 0.003])
    old = StickNoise(NOISE["rho"], NOISE["sigma"])  # a record without one: zero offset
    np.testing.assert_array_equal(old.offset, 0.0)
    with pytest.raises(ValueError):
        StickNoise(NOISE["rho"], NOISE["sigma"], offset=[np.nan, 0, 0])


def test_a_delay_range_feeds_the_state_of_a_fresh_delay_every_frame(tmp_path):
    rec = {"version": 1, "member": "mean", "noise": None,
           "delay": {"kind": "uniform", "range_s": [0.2, 0.3]}}  # fmt: skip
    p = BCPolicy(_policy_file(tmp_path / "p.npz", sampling=rec, delay_s=0.2))
    assert p.samples and p.name == "bc-sampling"
    frames = _frames(200)
    x = np.array([f.x for f in frames])
    u = _fly(p, frames, 3)
    ages = []
    for i in range(3, len(frames)):  # the network's answer to the state of 2 or 3 frames ago
        hits = [k for k in (2, 3) if np.allclose(u[i], p.net(x[i - k]), atol=1e-12)]
        assert len(hits) == 1, i
        ages.append(hits[0])
    assert 0.35 < np.mean(np.array(ages) == 2) < 0.65
    np.testing.assert_array_equal(_fly(p, frames, 3), u)  # the same seed, the same flight
    assert not np.array_equal(_fly(p, frames, 4), u)
    fixed = BCPolicy(_policy_file(tmp_path / "f.npz", delay_s=0.2))  # no record: 0.2 s always
    assert not fixed.samples
    np.testing.assert_allclose(_fly(fixed, frames, 3)[2:], fixed.net(x[:-2]), atol=1e-12)


@pytest.mark.parametrize(
    "delay, why",
    [
        ({"kind": "uniform", "range_s": [0.25, 0.3]}, "does not contain the 0.2 s"),
        ({"kind": "normal", "range_s": [0.2, 0.3]}, "delay must be"),
        ({"kind": "uniform", "range_s": [0.2, 0.3], "p": 1}, "delay must be"),
        ({"kind": "uniform", "range_s": [0.3, 0.2]}, "lo <= hi"),
    ],
)
def test_a_bad_delay_range_is_refused(tmp_path, delay, why):
    rec = {"version": 1, "member": "mean", "noise": None, "delay": delay}
    with pytest.raises(CheckpointError, match=why):
        BCPolicy(_policy_file(tmp_path / "p.npz", sampling=rec, delay_s=0.2))


def _state_model(weights_aileron=(0.0,) * 12, sigma=(0.1, 0.04, 0.01), n_inputs=12):
    """A log-variance record: log sigma^2 = log sigma0^2 + w . |x| on the aileron (abs_mean 0,
    abs_std 1), a wide clip range."""
    w = np.zeros((3, n_inputs))
    w[0, : len(weights_aileron)] = weights_aileron
    b = 2 * np.log(sigma)
    return LogVarianceModel(abs_mean=np.zeros(n_inputs), abs_std=np.ones(n_inputs), intercept=b,
                            weights=w, log_var_range=np.c_[b - 20, b + 20])  # fmt: skip


def test_a_flat_state_model_flies_the_ar1_noise_of_that_size(tmp_path):
    """kind ar1_state with no weights is the ar1 noise of its intercept's size, draw for draw."""
    flat = {**NOISE, "kind": "ar1_state", "state": _state_model().to_record()}
    a = BCPolicy(_policy_file(tmp_path / "a.npz", sampling={"version": 1, "noise": flat}))
    b = BCPolicy(_policy_file(tmp_path / "b.npz", sampling={"version": 1, "noise": NOISE}))
    assert isinstance(a.noise, StateStickNoise) and a.name == "bc-sampling"
    frames = _frames(200)
    np.testing.assert_allclose(_fly(a, frames, 4), _fly(b, frames, 4), atol=1e-12)
    np.testing.assert_array_equal(_fly(a, frames, 4), _fly(a, frames, 4))


def test_the_state_sized_noise_grows_where_the_state_says():
    """Aileron log variance + 2 |x_2|: at |x_2| = 1 the noise is e times the size at 0."""
    model = _state_model(weights_aileron=(0.0, 0.0, 2.0))
    n = StateStickNoise(NOISE["rho"], model, scale=0.5)
    n.reset(np.random.default_rng(0))
    calm, busy = np.zeros(12), np.zeros(12)
    busy[2] = -1.0  # the sign does not matter: |x|
    a = np.array([n.step(calm) for _ in range(20_000)])
    b = np.array([n.step(busy) for _ in range(20_000)])
    np.testing.assert_allclose(a.std(0), 0.5 * np.array([0.1, 0.04, 0.01]), rtol=0.05)
    assert b[:, 0].std() / a[:, 0].std() == pytest.approx(np.e, rel=0.05)
    np.testing.assert_allclose(b[:, 1:].std(0), a[:, 1:].std(0), rtol=0.05)
    with pytest.raises(ValueError, match="state"):
        n.step()


def test_a_state_model_for_other_inputs_is_refused(tmp_path):
    rec = {**NOISE, "kind": "ar1_state", "state": _state_model(n_inputs=15).to_record()}
    with pytest.raises(CheckpointError, match="15 inputs"):
        BCPolicy(_policy_file(tmp_path / "p.npz", sampling={"version": 1, "noise": rec}))


def _lagged(u, t_s, lag_s):
    """The expert's hand rule written out: held += (1 - exp(-dt / lag)) (wanted - held)."""
    held, out, t_last = np.zeros(3), [], None
    for ui, t in zip(u, t_s, strict=True):
        dt = 0.1 if t_last is None else t - t_last
        t_last = t
        held = held + (1.0 - np.exp(-dt / lag_s)) * (ui - held)
        out.append(held)
    return np.array(out)


def test_a_hand_flies_the_network_through_the_lag_and_draws_nothing(tmp_path):
    rec = {"version": 1, "member": "mean", "noise": None,
           "hand": {"kind": "first_order", "lag_s": 0.15}}  # fmt: skip
    p = BCPolicy(_policy_file(tmp_path / "p.npz", sampling=rec))
    assert p.name == "bc-sampling" and not p.samples and p.hand.lag_s == 0.15
    frames = _frames(120)
    rng = np.random.default_rng(5)
    p.reset(TRACK, rng=rng)
    u = np.array([p.act(f) for f in frames])
    wanted = p.net(np.array([f.x for f in frames]))
    np.testing.assert_allclose(u, _lagged(wanted, [f.t_s for f in frames], 0.15), atol=1e-12)
    assert np.abs(u - wanted).max() > 0.05  # it does lag
    assert rng.integers(2**63) == np.random.default_rng(5).integers(2**63)  # untouched
    np.testing.assert_allclose(_fly(p, frames, 9), u, atol=0)  # reset: from neutral again


def test_the_noise_is_added_after_the_hand_draw_for_draw(tmp_path):
    """With a hand, the flown stick is the lagged answer plus the very noise the same file
    without a hand flies from the same seed (the expert's tremor on the stick its hand holds)."""
    hand = {"kind": "first_order", "lag_s": 0.1}
    a = BCPolicy(_policy_file(tmp_path / "a.npz", sampling={"version": 1, "noise": NOISE,
                                                             "hand": hand}))  # fmt: skip
    b = BCPolicy(_policy_file(tmp_path / "b.npz", sampling={"version": 1, "noise": NOISE}))
    frames = _frames(200)
    t = [f.t_s for f in frames]
    wanted = a.net(np.array([f.x for f in frames]))
    ua, ub = _fly(a, frames, 4), _fly(b, frames, 4)
    inside = (np.abs(ua) < 1) & (np.abs(ub) < 1)  # away from the [-1, 1] bound
    assert inside.mean() > 0.9
    np.testing.assert_allclose((ua - _lagged(wanted, t, 0.1))[inside], (ub - wanted)[inside],
                               atol=1e-12)  # fmt: skip


def test_a_bad_answer_does_not_stay_in_the_hand(tmp_path):
    rec = {"version": 1, "member": "mean", "noise": None,
           "hand": {"kind": "first_order", "lag_s": 0.1}}  # fmt: skip
    p = BCPolicy(_policy_file(tmp_path / "p.npz", sampling=rec))
    frames = _frames(40)
    good = _fly(p, frames, 0)
    real = p.net
    p.reset(TRACK, rng=np.random.default_rng(0))
    out = []
    for i, f in enumerate(frames):
        p.net = (lambda x: np.full(3, np.nan)) if i == 10 else real
        out.append(p.act(f))
    assert np.all(np.isnan(out[10]))  # the companion's rule flies neutral and counts it
    held = _lagged(real(np.array([f.x for f in frames])), [f.t_s for f in frames], 0.1)
    np.testing.assert_allclose(out[9], good[9], atol=0)
    # frame 11 moves from the stick held at frame 9 over the 0.2 s since it
    expect = held[9] + (1 - np.exp(-0.2 / 0.1)) * (real(frames[11].x) - held[9])
    np.testing.assert_allclose(out[11], expect, atol=1e-12)


@pytest.mark.parametrize(
    "hand, why",
    [
        ({"kind": "first_order", "lag_s": -0.1}, "hand lag must be in"),
        ({"kind": "first_order", "lag_s": float("nan")}, "hand lag must be in"),
        ({"kind": "first_order", "lag_s": "slow"}, "a number of seconds"),
        ({"kind": "second_order", "lag_s": 0.1}, "hand must be"),
        ({"kind": "first_order"}, "hand must be"),
        ([0.1], "hand must be"),
    ],
)
def test_a_bad_hand_is_refused(tmp_path, hand, why):
    with pytest.raises(CheckpointError, match=why):
        BCPolicy(_policy_file(tmp_path / "p.npz", sampling={"version": 1, "hand": hand}))
