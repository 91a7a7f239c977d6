"""``training export`` sampling options (issue 19, lever 2): AR(1) stick noise fitted to the
policy's residuals on a dataset, one member per segment; off by default (real torch
training on the synthetic flight)."""

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from common.policy_file import load_policy_file
from companion.policies import BCPolicy
from flightmath.noise_scale import LogVarianceModel
from training import export, train
from training.datafile import save_dataset
from training.export import attach_sampling, residual_noise

REPO = Path(__file__).resolve().parents[2]
BCPILOT = str(REPO / "configs" / "train" / "bcpilot.yaml")


def _run(module, *argv) -> int:
    p = argparse.ArgumentParser()
    module.add_arguments(p)
    return module.run(p.parse_args([str(a) for a in argv]))


@pytest.fixture(scope="module")
def model(tmp_path_factory, synth_dataset):
    data, _ = synth_dataset
    out = tmp_path_factory.mktemp("export") / "m.pt"
    assert _run(train, data, "--out", out, "--config", BCPILOT, "--epochs", 1, "--no-plot",
                "--no-progress") == 0  # fmt: skip
    return out


def _meta(path) -> dict:
    with np.load(path) as z:
        return json.loads(str(z["meta"]))


def test_default_export_carries_no_sampling(model, tmp_path):
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out) == 0
    assert "sampling" not in _meta(out)
    assert not BCPolicy(out).samples


def test_stick_noise_and_member_options_make_a_sampling_policy(model, synth_dataset, tmp_path):
    data, _ = synth_dataset
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out, "--stick-noise", data, "--noise-scale", 0.5,
                "--member-per-segment") == 0  # fmt: skip
    rec = _meta(out)["sampling"]
    assert rec["version"] == 1 and rec["member"] == "per_segment"
    assert rec["noise"]["kind"] == "ar1" and rec["noise"]["scale"] == 0.5
    assert rec["noise"]["fitted_on"]["dataset"] == str(data)
    p = BCPolicy(out)
    assert p.samples and p.member_mode == "per_segment"
    np.testing.assert_allclose(p.noise.sigma, 0.5 * np.array(rec["noise"]["sigma"]))
    attach_sampling(out)  # no noise, mean: the record goes, the file flies the mean again
    assert "sampling" not in _meta(out) and not BCPolicy(out).samples


def test_residual_noise_recovers_a_known_texture(model, synth_dataset, tmp_path):
    """Labels = the policy's answer + AR(1) noise of known rho/sigma on the original rows
    (mirrored twins get other noise): the fit finds that noise and skips the twins."""
    _, ds = synth_dataset
    net, _ = load_policy_file(model.with_name(model.stem + ".policy.npz"))
    cols = {k: v.copy() for k, v in ds.columns.items()}
    rng = np.random.default_rng(0)
    rho, sigma = np.array([0.6, 0.0, 0.3]), np.array([0.1, 0.05, 0.02])
    u = net(cols["x"])
    orig = np.flatnonzero(~cols["mirrored"])
    noise = np.zeros((len(orig), 3))
    for k in range(len(orig)):
        prev = noise[k - 1] if k else sigma * rng.standard_normal(3)
        noise[k] = rho * prev + sigma * np.sqrt(1 - rho**2) * rng.standard_normal(3)
    u[orig] += noise
    twins = np.flatnonzero(cols["mirrored"])
    u[twins] += 0.5 * rng.standard_normal((len(twins), 3))  # would ruin a fit that used them
    cols["u"] = u
    path = save_dataset(tmp_path / "d.npz", cols, ds.meta)
    rec = residual_noise(net, path)
    np.testing.assert_allclose(rec["rho"], rho, atol=0.06)
    np.testing.assert_allclose(rec["sigma"], sigma, rtol=0.1)
    assert rec["fitted_on"]["rows"] == len(orig)


def test_noise_offset_is_the_bias_mirroring_leaves(model, synth_dataset, tmp_path):
    """A policy that is the labels plus a constant: on the originals and their twins alike
    the residual is minus that constant, and the offset cancels it."""
    _, ds = synth_dataset
    net, _ = load_policy_file(model.with_name(model.stem + ".policy.npz"))
    cols = {k: v.copy() for k, v in ds.columns.items()}
    bias = np.array([0.01, -0.02, 0.003])
    cols["u"] = net(cols["x"]) - bias
    path = save_dataset(tmp_path / "d.npz", cols, ds.meta)
    rec = residual_noise(net, path, offset=True)
    np.testing.assert_allclose(rec["offset"], -bias, atol=1e-12)
    assert "offset" not in residual_noise(net, path)
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out, "--stick-noise", path, "--noise-offset") == 0
    np.testing.assert_allclose(BCPolicy(out).noise.offset, -bias, atol=1e-12)
    assert _run(export, model, "--out", out, "--noise-offset") == 1  # needs --stick-noise


def test_noise_state_fits_a_size_that_follows_the_state(model, synth_dataset, tmp_path):
    """Labels = the policy's answer + white noise whose aileron log variance is linear in the
    distance to the waypoint (input 11, a saw-tooth over each leg): --noise-state finds that
    input and its slope, the elevator's size stays flat, rho is the noise's over its size (0
    here), and the policy flies it; without --stick-noise it is refused, nothing written."""
    _, ds = synth_dataset
    net, _ = load_policy_file(model.with_name(model.stem + ".policy.npz"))
    cols = {k: v.copy() for k, v in ds.columns.items()}
    rng = np.random.default_rng(0)
    x = cols["x"]
    orig = ~cols["mirrored"].astype(bool)
    d = np.abs(x[:, 11])
    z = (d - d[orig].mean()) / d[orig].std()
    sigma = np.c_[0.05 * np.exp(0.5 * 0.8 * z), np.full(len(x), 0.03), np.full(len(x), 0.005)]
    cols["u"] = net(x) + sigma * rng.standard_normal(sigma.shape)
    path = save_dataset(tmp_path / "d.npz", cols, ds.meta)
    rec = residual_noise(net, path, state=True)
    assert rec["kind"] == "ar1_state"
    w = np.array(rec["state"]["weights"])
    assert np.argmax(np.abs(w[0])) == 11 and w[0, 11] == pytest.approx(0.8, abs=0.15)
    fitted = LogVarianceModel.from_record(rec["state"]).sigma(x[orig])
    assert np.corrcoef(fitted[:, 0], sigma[orig, 0])[0, 1] > 0.9
    p5, p95 = np.percentile(fitted[:, 1], [5, 95])
    assert p95 / p5 < 1.3 and p5 < 0.03 < p95  # the elevator's stays about 0.03 everywhere
    np.testing.assert_allclose(rec["rho"], 0.0, atol=0.06)
    np.testing.assert_allclose(rec["fitted_on"]["unit_sigma"], 1.0, atol=0.05)
    assert residual_noise(net, path)["kind"] == "ar1"  # the default is one size per axis
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out, "--stick-noise", path, "--noise-state",
                "--noise-offset") == 0  # fmt: skip
    p = BCPolicy(out)
    assert p.samples and type(p.noise).__name__ == "StateStickNoise" and "offset" in _meta(out)[
        "sampling"]["noise"]  # fmt: skip
    assert _run(export, model, "--out", tmp_path / "q.npz", "--noise-state") == 1
    assert not (tmp_path / "q.npz").exists()
    from training.experiments.study_config import SamplingSettings

    assert SamplingSettings(noise_state=True).noise_state
    with pytest.raises(ValueError, match="noise_state"):
        SamplingSettings(noise=False, noise_state=True, member_per_segment=True)


def test_the_noise_scale_may_be_one_per_axis(model, synth_dataset, tmp_path, caplog):
    data, _ = synth_dataset
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out, "--stick-noise", data,
                "--noise-scale", 0.85, 1.0, 1.2) == 0  # fmt: skip
    rec = _meta(out)["sampling"]["noise"]
    assert rec["scale"] == [0.85, 1.0, 1.2]
    np.testing.assert_allclose(BCPolicy(out).noise.sigma, [0.85, 1.0, 1.2] * np.array(rec["sigma"]))
    assert _run(export, model, "--out", tmp_path / "q.npz", "--stick-noise", data,
                "--noise-scale", 0.5, 1.0) == 1  # fmt: skip
    assert "one value or three" in caplog.text and not (tmp_path / "q.npz").exists()
    # a study row asks for it in its config, and the export command carries the three values
    from training.experiments.study_config import SamplingSettings

    s = SamplingSettings(noise_scale=(0.85, 1.0, 1.0))
    assert s.noise_scales == (0.85, 1.0, 1.0) and SamplingSettings().noise_scales == (1.0,)
    with pytest.raises(ValueError, match="noise_scale"):
        SamplingSettings(noise_scale=(0.85, -1.0, 1.0))


def test_a_failed_noise_fit_leaves_the_file_at_out_as_it_was(model, tmp_path, caplog):
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out) == 0
    before = out.read_bytes()
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a dataset")
    assert _run(export, model, "--out", out, "--stick-noise", bad) == 1
    assert out.read_bytes() == before  # the plain policy is not rewritten, nor half-written
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.npz", "p.npz"]  # no temp left
    fresh = tmp_path / "new.npz"
    assert _run(export, model, "--out", fresh, "--stick-noise", bad) == 1
    assert not fresh.exists()  # nothing where nothing good could be written


def test_a_delay_range_is_carried_and_one_without_the_trained_delay_is_refused(
    model, synth_dataset, tmp_path, caplog
):
    data, _ = synth_dataset
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out, "--delay-range", 0.0, 0.1) == 0
    rec = _meta(out)["sampling"]
    assert rec["delay"] == {"kind": "uniform", "range_s": [0.0, 0.1]} and rec["noise"] is None
    p = BCPolicy(out)
    assert p.samples and p.noise is None and p.member_mode == "mean"
    assert _run(export, model, "--out", out, "--stick-noise", data, "--delay-range", 0, 0.1) == 0
    assert BCPolicy(out).noise is not None and "delay" in _meta(out)["sampling"]
    before = out.read_bytes()
    # this network was trained on the current state (0 s): a range without it is refused
    assert _run(export, model, "--out", out, "--delay-range", 0.1, 0.2) == 1
    assert "does not contain the 0 s" in caplog.text
    assert out.read_bytes() == before
    assert sorted(q.name for q in tmp_path.iterdir()) == ["p.npz"]


def test_a_hand_lag_is_carried_and_a_bad_one_refused(model, synth_dataset, tmp_path, caplog):
    data, _ = synth_dataset
    out = tmp_path / "p.npz"
    assert _run(export, model, "--out", out, "--hand-lag", 0.1) == 0
    rec = _meta(out)["sampling"]
    assert rec["hand"] == {"kind": "first_order", "lag_s": 0.1} and rec["noise"] is None
    p = BCPolicy(out)
    assert not p.samples and p.hand.lag_s == 0.1 and p.name == "bc-sampling"
    assert _run(export, model, "--out", out, "--stick-noise", data, "--hand-lag", 0.2) == 0
    p = BCPolicy(out)
    assert p.noise is not None and p.hand.lag_s == 0.2
    before = out.read_bytes()
    for bad in (-0.1, 3.0, float("nan")):
        assert _run(export, model, "--out", out, "--hand-lag", bad) == 1
        assert "--hand-lag: hand lag must be in" in caplog.text
    assert out.read_bytes() == before
    assert sorted(q.name for q in tmp_path.iterdir()) == ["p.npz"]
