"""The expert-vs-clone discriminator (training.experiments.likeness) on synthetic flights."""

import itertools

import numpy as np
import pytest

from training.experiments import likeness as lk


def _flight(rng: np.random.Generator, tremor: float, seconds: float = 60.0) -> dict:
    """Columns of a made-up flight: a slow weave plus white stick tremor of ``tremor``."""
    n = int(seconds / lk.FRAME_S)
    t = np.arange(n) * lk.FRAME_S
    phase = rng.uniform(0, 2 * np.pi)
    u = np.c_[0.3 * np.sin(0.2 * t + phase), 0.1 + 0.05 * np.cos(0.2 * t), np.zeros(n)]
    u += tremor * rng.standard_normal((n, 3)) * [1.0, 0.5, 0.1]
    roll = np.cumsum(u[:, 0]) * 0.02
    att = np.c_[roll, 0.05 + 0.1 * u[:, 1], np.zeros(n)]
    rates = np.gradient(att, lk.FRAME_S, axis=0)
    x = np.c_[att[:, :2], rates, rng.normal(0, 0.1, size=(n, 7))]
    return {"t_s": t, "u": u, "attitude_rad": att, "euler_rates_rad_s": rates, "x": x}


def _windows(tremors: list[float], seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [lk.window_features(_flight(rng, s)) for s in tremors]


def test_window_features_shape_and_values():
    rng = np.random.default_rng(0)
    f = _flight(rng, 0.06, seconds=35.0)  # 350 frames: three whole windows
    w = lk.window_features(f)
    assert w.shape == (3, 60)
    np.testing.assert_allclose(w[1, :3], f["u"][100:200].mean(axis=0))
    np.testing.assert_allclose(w[2, 20:23], f["u"][200:300].std(axis=0))
    np.testing.assert_allclose(w[0, 40:43], np.abs(np.diff(f["u"][:100], axis=0)).mean(axis=0))
    assert lk.window_features(_flight(rng, 0.06, seconds=5.0)).shape == (0, 60)


def test_auc_against_a_pairwise_loop():
    rng = np.random.default_rng(1)
    s = np.round(rng.normal(size=40), 1)  # rounded: with ties
    y = rng.integers(0, 2, size=40)
    pos, neg = s[y == 1], s[y == 0]
    ref = np.mean(
        [1.0 if a > b else 0.5 if a == b else 0.0 for a, b in itertools.product(pos, neg)]
    )
    assert lk.auc(s, y) == pytest.approx(ref)
    assert lk.auc([0.1, 0.2, 0.8, 0.9], [0, 0, 1, 1]) == 1.0
    assert lk.auc([0.9, 0.8, 0.2, 0.1], [0, 0, 1, 1]) == 0.0
    assert lk.auc([0.5] * 4, [0, 1, 0, 1]) == 0.5
    assert np.isnan(lk.auc([0.1, 0.2], [1, 1]))


def test_the_split_is_by_flight():
    """No flight has windows on both sides of any fold; every flight is tested once."""
    windows = _windows([0.06] * 7 + [0.003] * 9, seed=2)
    labels = [1] * 7 + [0] * 9
    scores, splits = lk.out_of_fold_scores(windows, labels, folds=5, seed=3)
    tested = []
    for train, test in splits:
        assert not train & test, f"flights {train & test} on both sides"
        assert train | test == set(range(len(windows)))
        assert {labels[i] for i in test} == {0, 1}  # both classes in every test fold
        tested += sorted(test)
    assert sorted(tested) == list(range(len(windows)))
    assert [len(s) for s in scores] == [len(w) for w in windows]


def test_fold_dealing_covers_every_flight_once():
    folds = lk.flight_folds([0, 1] * 6 + [0] * 3, 4, np.random.default_rng(4))
    flat = np.concatenate(folds)
    assert sorted(flat.tolist()) == list(range(15))


def test_same_distribution_gives_about_one_half():
    windows = _windows([0.06] * 40, seed=5)
    res = lk.discriminate(windows, [1] * 20 + [0] * 20, seed=6, n_boot=200)
    assert 0.3 < res["auc"] < 0.7
    lo, hi = res["auc_ci95"]
    assert lo < 0.5 < hi
    assert res["flights"] == {"clone": 20, "expert": 20}


def test_identical_flights_give_one_half():
    """Each flight in both classes, the twins grouped (the study groups a task and seed):
    nothing tells them apart. Ungrouped, a twin in training teaches the opposite label, which
    is why the study keeps flights of one start together."""
    windows = _windows([0.06] * 12, seed=7)
    twins = windows + [w.copy() for w in windows]
    res = lk.discriminate(
        twins, [1] * 12 + [0] * 12, seed=8, n_boot=200, groups=list(range(12)) * 2
    )
    assert res["auc"] == pytest.approx(0.5, abs=1e-6)


def test_grouped_folds_keep_a_group_on_one_side():
    groups = [("task1", s) for s in (0, 1, 2, 3)] * 3
    labels = [1] * 4 + [0] * 8
    _, splits = lk.out_of_fold_scores(_windows([0.06] * 12, seed=12), labels, groups=groups)
    assert len(splits) == 4
    for train, test in splits:
        assert not {groups[i] for i in train} & {groups[i] for i in test}
        assert {labels[i] for i in test} == {0, 1}


def test_clearly_different_flights_give_nearly_one():
    """The expert's tremor against a clone 20x smoother (the issue's finding)."""
    windows = _windows([0.06] * 10 + [0.003] * 10, seed=9)
    res = lk.discriminate(windows, [1] * 10 + [0] * 10, seed=10, n_boot=200)
    assert res["auc"] > 0.95
    assert res["auc_ci95"][0] > 0.8


def test_too_few_flights_is_no_figure():
    windows = _windows([0.06, 0.003, 0.003], seed=11)
    res = lk.discriminate(windows, [1, 0, 0])
    assert np.isnan(res["auc"]) and res["flights"] == {"clone": 2, "expert": 1}


def test_feature_cues_name_the_feature_that_differs():
    """Windows alike in every feature but one: that feature leads the cues, with its AUC
    and direction (larger in the clone's windows: below 0.5)."""
    rng = np.random.default_rng(0)
    c, e = rng.normal(size=(300, 60)), rng.normal(size=(300, 60))
    j = lk.FEATURES.index("std(elevator)")
    c[:, j] += 3.0
    cues = lk.feature_cues(c, e)
    assert cues[0]["feature"] == "std(elevator)" and cues[0]["auc"] < 0.05
    assert len(cues) == 3 and all(abs(x["auc"] - 0.5) < 0.15 for x in cues[1:])
    assert len(lk.FEATURES) == 60 and lk.FEATURES[0] == "mean(aileron)"
    assert lk.FEATURES[-1] == "mad(x.dist_i_n)"
    assert lk.feature_cues(c[:0], e) == []
