"""The paper's preprocessing (SPEC.md section 4, paper section IV-D), pure numpy.

Order: resample the raw samples, then add the mirrored twin of every kept one,
so D = {(x_t, u_t)} U {(x_t^aug, u_t^aug)} as in the paper (its N = 9,506 is
even: twice the kept count). ||u|| is unchanged by mirroring, so the order only
decides whether a twin shares its original's fate (here: always).

The split (80/20) is drawn at training time from the rows a dataset keeps:
random, as in the paper, or by lap, where every (log, segment, lap) group -- a
sample's mirrored twin included -- lands wholly on one side.
"""

from __future__ import annotations

import numpy as np

from flightmath.features import mirror_action, mirror_state


def resample_mask(
    u: np.ndarray, *, threshold: float, keep_fraction: float, rng: np.random.Generator
) -> np.ndarray:
    """Keep every sample with ||u|| > threshold and a uniform ``keep_fraction`` of the
    rest (round(keep_fraction * n_rest) of them, without replacement). (N,) bool."""
    u = np.asarray(u, dtype=float).reshape(-1, 3)
    big = np.linalg.norm(u, axis=1) > threshold
    rest = np.flatnonzero(~big)
    n_keep = int(round(keep_fraction * len(rest)))
    keep = big.copy()
    keep[rng.choice(rest, size=n_keep, replace=False)] = True
    return keep


def mirror_rows(columns: dict[str, np.ndarray], rows: np.ndarray) -> dict[str, np.ndarray]:
    """The mirrored twins of ``rows``: x and u mirrored, everything else copied.

    Position, attitude and rates stay those of the flight that was flown (they
    describe where the original sample came from); only (x, u) are the twin.
    """
    twin = {k: v[rows].copy() for k, v in columns.items()}
    twin["x"] = mirror_state(twin["x"])
    twin["u"] = mirror_action(twin["u"])
    return twin


def split_mask(
    n_rows: int,
    *,
    mode: str,
    train_fraction: float,
    groups: np.ndarray | None,
    rng: np.random.Generator,
) -> np.ndarray:
    """(N,) bool, True = training split.

    random: exactly round(train_fraction * N) rows, uniformly.
    lap:    groups in random order go to training until it holds at least
            train_fraction of the rows; at least one group is held out when
            there are two or more.
    none:   every row trains.
    """
    if mode == "none" or train_fraction >= 1.0:
        return np.ones(n_rows, dtype=bool)
    if mode == "random":
        mask = np.zeros(n_rows, dtype=bool)
        mask[rng.permutation(n_rows)[: int(round(train_fraction * n_rows))]] = True
        return mask
    if mode != "lap":
        raise ValueError(f"unknown split mode {mode!r}")
    if groups is None or len(groups) != n_rows:
        raise ValueError("a lap split needs one group id per row")
    ids, inverse, sizes = np.unique(groups, return_inverse=True, return_counts=True)
    if len(ids) < 2:
        raise ValueError(
            f"a lap split needs at least two laps, the data has {len(ids)}; "
            "use split.mode: random, or record more laps"
        )
    order = rng.permutation(len(ids))
    target = train_fraction * n_rows
    in_train = np.zeros(len(ids), dtype=bool)
    total = 0
    for g in order[:-1]:  # the last group always validates
        if total >= target:
            break
        in_train[g] = True
        total += sizes[g]
    return in_train[inverse]


def lap_groups(log_id: np.ndarray, segment_id: np.ndarray, lap_id: np.ndarray) -> np.ndarray:
    """One integer per (log, segment, lap)."""
    keys = np.stack([log_id, segment_id, lap_id], axis=1).astype(np.int64)
    _, inverse = np.unique(keys, axis=0, return_inverse=True)
    return inverse.reshape(-1)


def input_noise_std(x_train: np.ndarray, scale: float) -> np.ndarray:
    """scale * sigma_k, sigma_k = each feature's std over the training split (eq. of
    SPEC.md section 5: x~_k = x_k + (sigma_k / 20) eps with scale = 1/20)."""
    return scale * np.asarray(x_train, dtype=float).std(axis=0)
