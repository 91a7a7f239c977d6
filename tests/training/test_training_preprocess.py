"""Mirror, resample and split (SPEC.md section 4) on data and as properties."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flightmath.features import mirror_action, mirror_state
from training.preprocess import input_noise_std, lap_groups, resample_mask, split_mask


def test_mirror_involution_on_the_dataset(synth_dataset):
    _, ds = synth_dataset
    c = ds.columns
    twins = np.flatnonzero(c["mirrored"])
    src = c["twin_of"][twins]
    assert len(twins) == c["kept"][~c["mirrored"]].sum()
    assert np.all(c["kept"][src]) and not np.any(c["mirrored"][src])
    # Mirroring the twin gives the original back, exactly.
    np.testing.assert_array_equal(mirror_state(c["x"][twins]), c["x"][src])
    np.testing.assert_array_equal(mirror_action(c["u"][twins]), c["u"][src])
    # And the twin differs where it should: roll, roll rate, yaw rate, waypoint y, aileron, rudder.
    np.testing.assert_array_equal(
        c["x"][twins][:, [1, 2, 4, 6, 9]], -c["x"][src][:, [1, 2, 4, 6, 9]]
    )
    np.testing.assert_array_equal(c["u"][twins][:, [0, 2]], -c["u"][src][:, [0, 2]])
    for k in ("t_s", "lap_id", "log_id", "segment_id", "position_enu_m"):
        np.testing.assert_array_equal(c[k][twins], c[k][src])


def test_resample_counts_on_the_dataset(synth_dataset):
    _, ds = synth_dataset
    c = ds.columns
    raw = ~c["mirrored"]
    big = np.linalg.norm(c["u"][raw], axis=1) > 0.6
    kept = c["kept"][raw]
    assert np.all(kept[big])  # every strong manoeuvre is kept
    assert kept[~big].sum() == round(0.5 * (~big).sum())  # and half of the rest
    steps = {s["step"]: s for s in ds.meta["steps"]}
    assert steps["resample"]["above_threshold"] == big.sum()


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(0, 400),
    frac=st.floats(0.0, 1.0),
    thr=st.floats(0.0, 1.5),
    seed=st.integers(0, 2**31),
)
def test_resample_property(n, frac, thr, seed):
    u = np.random.default_rng(seed).uniform(-1, 1, size=(n, 3))
    keep = resample_mask(u, threshold=thr, keep_fraction=frac, rng=np.random.default_rng(seed))
    big = np.linalg.norm(u, axis=1) > thr
    assert np.all(keep[big])
    assert keep[~big].sum() == round(frac * (~big).sum())
    again = resample_mask(u, threshold=thr, keep_fraction=frac, rng=np.random.default_rng(seed))
    np.testing.assert_array_equal(keep, again)  # seeded


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 500), frac=st.floats(0.05, 0.95), seed=st.integers(0, 2**31))
def test_random_split_sizes(n, frac, seed):
    m = split_mask(
        n, mode="random", train_fraction=frac, groups=None, rng=np.random.default_rng(seed)
    )
    assert m.sum() == round(frac * n)


@settings(max_examples=60, deadline=None)
@given(
    sizes=st.lists(st.integers(1, 50), min_size=2, max_size=12),
    frac=st.floats(0.1, 0.95),
    seed=st.integers(0, 2**31),
)
def test_lap_split_keeps_groups_whole(sizes, frac, seed):
    groups = np.repeat(np.arange(len(sizes)), sizes)
    np.random.default_rng(seed).shuffle(groups)
    m = split_mask(len(groups), mode="lap", train_fraction=frac, groups=groups,
                   rng=np.random.default_rng(seed))  # fmt: skip
    for g in np.unique(groups):
        assert len(np.unique(m[groups == g])) == 1  # a lap is on one side only
    assert (~m).sum() > 0 and m.sum() > 0


def test_lap_split_needs_two_laps():
    with pytest.raises(ValueError, match="at least two laps"):
        split_mask(10, mode="lap", train_fraction=0.8, groups=np.zeros(10, int),
                   rng=np.random.default_rng(0))  # fmt: skip


def test_lap_groups_distinguish_logs_segments_laps():
    g = lap_groups(np.array([0, 0, 0, 1, 1]), np.array([0, 0, 1, 0, 0]), np.array([0, 1, 0, 0, 0]))
    assert len(np.unique(g)) == 4 and g[3] == g[4]


def test_noise_scale_is_sigma_over_20():
    x = np.random.default_rng(0).normal(size=(1000, 12)) * np.arange(1, 13)
    np.testing.assert_allclose(input_noise_std(x, 1 / 20), x.std(axis=0) / 20)
