"""tools/elevator_fit.py: the elevator's answer to height, binned, on a known dataset."""

import sys
from pathlib import Path

import numpy as np
import pytest

from common.policy_file import save_policy_file
from companion.policies import BCPolicy
from flightmath.features import feature_spec

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
import elevator_fit  # noqa: E402


def _linear_policy(path, gain):
    """A policy with no hidden layer: elevator = gain * x[7] (x[7]: wp_i_z)."""
    w = np.zeros((3, 12))
    w[1, 7] = gain
    save_policy_file(path, weights=[w], biases=[np.zeros(3)], activation="tanh", output="clip",
                     input_mean=np.zeros(12), input_std=np.ones(12),
                     meta={"feature_spec": feature_spec()})  # fmt: skip
    return path


def test_a_policy_at_half_the_labels_reads_half(tmp_path, capsys):
    n = 4000
    rng = np.random.default_rng(0)
    above = rng.uniform(-250, 250, n)
    x = np.zeros((n, 12))
    x[:, 7] = above / 10000.0  # height reaches the state through the waypoint's direction
    u = np.zeros((n, 3))
    u[:, 1] = -10.0 * x[:, 7]  # the pilot pushes in proportion to being high
    att = np.zeros((n, 3))
    att[: n // 4, 0] = 1.0  # a quarter of the rows in a steep bank
    data = {"x": x, "u": u, "attitude_rad": att, "waypoint_k": np.arange(n) % 5,
            "position_enu_m": np.c_[np.zeros((n, 2)), 1524.0 + above]}  # fmt: skip
    full = _linear_policy(tmp_path / "full.policy.npz", -10.0)
    half = _linear_policy(tmp_path / "half.policy.npz", -5.0)
    answers = {"full": BCPolicy(full).net(x), "half": BCPolicy(half).net(x)}
    rows = elevator_fit.elevator_table(data, answers, np.full(5, 1524.0))
    assert [r["rows"] for r in rows][-1] == "bank > 0.8 rad"
    level = [r for r in rows if r["rows"] != "bank > 0.8 rad"]
    assert len(level) == len(elevator_fit.BINS_M)
    assert sum(r["n"] for r in level) == n - n // 4
    for r in level:
        assert r["full"] == pytest.approx(r["label"])
        assert r["half"] == pytest.approx(0.5 * r["label"])
    # The outer bins: high pushes, low pulls.
    assert level[0]["label"] > 0.1 and level[-1]["label"] < -0.1
    np.savez(tmp_path / "d.npz", **data)
    assert elevator_fit.main([str(tmp_path / "d.npz"), f"full={full}", f"half={half}"]) == 0
    assert "bank > 0.8 rad" in capsys.readouterr().out
