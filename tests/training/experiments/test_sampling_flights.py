"""Issue 19's levers in real flights (in process, the bridge and companion cores): a
sampling policy file flies the same flight from the same seed and another from another,
moving its stick more frame to frame than the mean policy; the expert's shadow outputs
reach the tlog as DAgger labels."""

import argparse
from pathlib import Path

import numpy as np
import pytest

from training import export, train
from training.experiments import pathcheck
from training.experiments.rollout import EpisodeSpec, fly_episode

REPO = Path(__file__).resolve().parents[3]
BCPILOT = str(REPO / "configs" / "train" / "bcpilot.yaml")
TRACK = "configs/tracks/task1.yaml"


def _run(module, *argv) -> int:
    p = argparse.ArgumentParser()
    module.add_arguments(p)
    return module.run(p.parse_args([str(a) for a in argv]))


@pytest.fixture(scope="module")
def policies(tmp_path_factory, synth_dataset):
    """(mean policy file, sampling policy file) of one checkpoint trained 2 epochs."""
    data, _ = synth_dataset
    d = tmp_path_factory.mktemp("sampling")
    assert _run(train, data, "--out", d / "m.pt", "--config", BCPILOT, "--epochs", 2,
                "--no-plot", "--no-progress") == 0  # fmt: skip
    assert _run(export, d / "m.pt", "--out", d / "noise.npz", "--stick-noise", data) == 0
    return d / "m.policy.npz", d / "noise.npz"


def _fly(tmp_path, name, pilot, seed=3, path="inprocess", **kw):
    spec = EpisodeSpec(name=name, out_dir=str(tmp_path), pilot=pilot, track=TRACK, seed=seed,
                       max_sim_s=30.0, bridge_config="configs/bridge/eval.yaml",
                       path=path, **kw)  # fmt: skip
    return fly_episode(spec)


def _aileron(tlog) -> np.ndarray:
    f = pathcheck.flight_frames(tlog)
    a = f["RC_CHANNELS_OVERRIDE.chan1_raw"]
    return (a[~np.isnan(a)] - 1500.0) / 500.0


def test_a_sampling_policy_is_seeded_and_rougher_than_the_mean(policies, tmp_path):
    mean, noisy = policies
    a = _fly(tmp_path, "a", f"bc:{noisy}")
    b = _fly(tmp_path, "b", f"bc:{noisy}")
    c = _fly(tmp_path, "c", f"bc:{noisy}", seed=4)
    m = _fly(tmp_path, "m", f"bc:{mean}")
    assert a["summary"]["frames"] > 200  # 30 s of flight, not a stub
    assert pathcheck.compare_flights(a["tlog"], b["tlog"])["identical"]
    assert not pathcheck.compare_flights(a["tlog"], c["tlog"])["identical"]
    assert a["summary"]["pilot"] == "bc-sampling" and m["summary"]["pilot"] == "bc"
    rough = {k: np.abs(np.diff(_aileron(r["tlog"]))).mean() for k, r in (("a", a), ("m", m))}
    assert rough["a"] > 3 * rough["m"]


def test_the_shadow_outputs_label_the_tlog(tmp_path):
    full = _fly(tmp_path, "full", "expert", shadow="expert")
    calm = _fly(tmp_path, "calm", "expert", shadow="expert:no-tremor")
    assert calm["summary"]["shadow"]["pilot"] == "expert:no-tremor"

    def labels(r):
        x = pathcheck.flight_frames(r["tlog"])["DEBUG_VECT.x"]
        return x[~np.isnan(x)]

    lf, lc = labels(full), labels(calm)
    assert len(lc) > 200 and len(lf) == len(lc)
    # the same flight (the flying pilot's draws are its own), and the labels differ by the
    # shadow's tremor alone (the same draws): its aileron sigma, 0.06 (expert_f16.yaml)
    np.testing.assert_array_equal(_aileron(full["tlog"]), _aileron(calm["tlog"]))
    inside = np.abs(lf) < 1.0
    assert np.std((lf - lc)[inside]) == pytest.approx(0.06, rel=0.25)


def _same_both_ways(tmp_path, policy_file, other_file) -> None:
    """``policy_file`` flies the same flight in process and over MAVLink from one seed, and
    not ``other_file``'s."""
    mem = _fly(tmp_path, "mem", f"bc:{policy_file}")
    udp = _fly(tmp_path, "udp", f"bc:{policy_file}", path="mavlink")
    # the 2-epoch network flies about 13 s before the vehicle's envelope ends the flight, the
    # same way on both paths: every frame up to it is compared
    assert mem["summary"]["frames"] > 100 and mem["summary"]["pilot"] == "bc-sampling"
    assert mem["exit_reason"] == udp["exit_reason"]
    result = pathcheck.compare_flights(mem["tlog"], udp["tlog"])
    assert result["identical"], result["differences"]
    other = _fly(tmp_path, "other", f"bc:{other_file}")
    assert not pathcheck.compare_flights(mem["tlog"], other["tlog"])["identical"]


def test_a_delay_drawn_every_frame_is_the_same_flight_both_ways(policies, tmp_path):
    """A policy file that draws its perception delay every frame (``--delay-range``) flies
    the same flight in process and over MAVLink from one seed, and not the fixed delay's."""
    mean, _ = policies
    jitter = tmp_path / "jitter.npz"
    assert _run(export, mean.with_name("m.pt"), "--out", jitter, "--delay-range", 0.0, 0.1) == 0
    _same_both_ways(tmp_path, jitter, mean)


def test_a_noise_sized_by_the_state_is_the_same_flight_both_ways(policies, synth_dataset, tmp_path):
    """A policy file whose noise follows the state (``--noise-state``) flies the same flight in
    process and over MAVLink from one seed, and not the flight of the noise of one size."""
    mean, sized_once = policies
    data, _ = synth_dataset
    sized = tmp_path / "state.npz"
    assert _run(export, mean.with_name("m.pt"), "--out", sized, "--stick-noise", data,
                "--noise-state") == 0  # fmt: skip
    _same_both_ways(tmp_path, sized, sized_once)


def test_a_hand_is_the_same_flight_both_ways(policies, tmp_path):
    """A policy file that flies its answer through a hand lag (``--hand-lag``), with no draw
    at all, flies the same flight in process and over MAVLink, and not the mean policy's."""
    mean, _ = policies
    hand = tmp_path / "hand.npz"
    assert _run(export, mean.with_name("m.pt"), "--out", hand, "--hand-lag", 0.15) == 0
    _same_both_ways(tmp_path, hand, mean)
