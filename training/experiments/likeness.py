"""Can a classifier tell the clone from its pilot? A discriminator on 10-s windows of flights.

What it sees. Each flight (its per-frame columns, rebuilt from its tlog by the shared
pipeline: ``scoring.flight_trajectory``) is cut into non-overlapping windows of
``WINDOW_S`` (100 control frames at 10 Hz). A window's features are, for every channel of
the (state, stick) sequence, its mean, its standard deviation and its mean absolute
frame-to-frame change (``window_features``). The channels: the sticks u (aileron,
elevator, rudder), bank and pitch (ATTITUDE), the three Euler-angle rates, and the 12-D
state x (eq. 7-11) the policy reads.

How it is judged. An L2-regularised logistic regression (``fit_logistic``, Newton steps,
numpy) is trained and tested by flight: the flights are dealt into k folds
(``flight_folds``; in the study, whole groups of flights flown from the same task and seed,
so a clone and the expert on one start are on the same side), every fold's windows are
scored by a model trained on the other folds' flights only, so no flight has windows on
both sides. The AUC (``auc``: the
probability that a random expert window scores above a random clone window, ties half)
is taken over every window's out-of-fold score. Its 95 % interval is a percentile
bootstrap over flights: flights are resampled with replacement within each class, and
their windows' scores taken with them (``discriminate``). AUC 0.5: the two cannot be told
apart; 1.0: every expert window looks more like the expert than every clone window.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from flightmath.features import FEATURE_NAMES

#: Window length, s (the issue's 10 s).
WINDOW_S = 10.0
#: Control frame period, s (10 Hz).
FRAME_S = 0.1
#: L2 penalty on the standardised features' weights (not on the bias).
L2 = 1.0
#: Folds by flight (fewer when a class has fewer flights).
FOLDS = 5
#: Bootstrap resamples of the AUC interval.
BOOTSTRAP = 1000


#: The 20 channels of a window, in ``window_features``' order.
CHANNELS: tuple[str, ...] = ("aileron", "elevator", "rudder", "bank", "pitch", "roll_rate",
                             "pitch_rate", "yaw_rate") + tuple(f"x.{n}" for n in FEATURE_NAMES)  # fmt: skip
#: The 60 window features' names: mean, std and mean |frame-to-frame change| of each channel.
FEATURES: tuple[str, ...] = tuple(
    f"{stat}({c})" for stat in ("mean", "std", "mad") for c in CHANNELS
)


def window_features(cols: dict[str, np.ndarray], window_s: float = WINDOW_S) -> np.ndarray:
    """(W, F) features of a flight's non-overlapping windows (module docstring); a flight
    shorter than one window gives (0, F). F = 3 x 20 channels."""
    chans = np.concatenate(
        [cols["u"], cols["attitude_rad"][:, :2], cols["euler_rates_rad_s"], cols["x"]], axis=1
    )  # (N, 20)
    n = int(round(window_s / FRAME_S))
    w = len(chans) // n
    if w == 0:
        return np.zeros((0, 3 * chans.shape[1]))
    seg = chans[: w * n].reshape(w, n, -1)  # (W, n, C)
    return np.concatenate(
        [seg.mean(axis=1), seg.std(axis=1), np.abs(np.diff(seg, axis=1)).mean(axis=1)], axis=1
    )


# ---------------------------------------------------------------------------
# The classifier
# ---------------------------------------------------------------------------


def fit_logistic(x: np.ndarray, y: np.ndarray, *, l2: float = L2, steps: int = 50) -> dict:
    """L2-regularised logistic regression on standardised features (Newton's method).
    ``x`` (N, F), ``y`` (N,) in {0, 1}; returns the model for ``predict``."""
    mu, sd = x.mean(axis=0), x.std(axis=0)
    sd = np.where(sd > 1e-12, sd, 1.0)
    z = np.c_[(x - mu) / sd, np.ones(len(x))]  # (N, F + 1), bias last
    w = np.zeros(z.shape[1])
    pen = np.full(z.shape[1], l2)
    pen[-1] = 0.0
    for _ in range(steps):
        p = 1.0 / (1.0 + np.exp(-np.clip(z @ w, -30, 30)))
        grad = z.T @ (p - y) + pen * w
        hess = (z * (p * (1 - p))[:, None]).T @ z + np.diag(pen + 1e-9)
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.max(np.abs(step)) < 1e-8:
            break
    return {"mu": mu, "sd": sd, "w": w}


def predict(model: dict, x: np.ndarray) -> np.ndarray:
    """P(class 1) of each row of ``x`` (N, F)."""
    z = np.c_[(x - model["mu"]) / model["sd"], np.ones(len(x))]
    return 1.0 / (1.0 + np.exp(-np.clip(z @ model["w"], -30, 30)))


def auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve: P(score of a random positive > that of a random
    negative), ties counted half (Mann-Whitney U / (n1 n0)). NaN without both classes."""
    s = np.asarray(scores, dtype=float)
    y = np.asarray(labels).astype(bool)
    n1, n0 = int(y.sum()), int((~y).sum())
    if n1 == 0 or n0 == 0:
        return float("nan")
    _, inv, counts = np.unique(s, return_inverse=True, return_counts=True)
    ends = np.cumsum(counts)
    ranks = ((ends - counts + 1 + ends) / 2.0)[inv]  # 1-based ranks, ties averaged
    return float((ranks[y].sum() - n1 * (n1 + 1) / 2) / (n1 * n0))


# ---------------------------------------------------------------------------
# Split by flight, out-of-fold scores, bootstrap over flights
# ---------------------------------------------------------------------------


def flight_folds(
    flight_labels: Sequence[int], folds: int, rng: np.random.Generator,
    groups: Sequence | None = None,
) -> list[np.ndarray]:  # fmt: skip
    """Deal flights into ``folds`` test folds; returns, per fold, the indices of its (test)
    flights, every flight in exactly one fold. Without ``groups`` each class is shuffled and
    dealt round-robin, so every fold holds both classes (when each class has at least
    ``folds`` flights). With ``groups`` (one hashable per flight: the study's task and
    seed), the groups are shuffled and dealt whole, so flights flown on the same conditions
    are always on the same side (a clone and the expert on one start never train against
    each other's twin)."""
    lab = np.asarray(flight_labels)
    out: list[list[int]] = [[] for _ in range(folds)]
    if groups is not None:
        names = sorted(set(groups), key=str)
        for n, g in enumerate(rng.permutation(len(names))):
            out[n % folds] += [i for i, h in enumerate(groups) if h == names[g]]
    else:
        for c in (0, 1):
            idx = rng.permutation(np.flatnonzero(lab == c))
            for n, i in enumerate(idx):
                out[n % folds].append(int(i))
    return [np.array(sorted(f), dtype=int) for f in out]


def out_of_fold_scores(
    windows: Sequence[np.ndarray], flight_labels: Sequence[int], *, folds: int = FOLDS,
    seed: int = 0, l2: float = L2, groups: Sequence | None = None,
) -> tuple[list[np.ndarray], list[tuple[set[int], set[int]]]]:  # fmt: skip
    """Each flight's windows scored by a model trained on the other folds' flights only.
    ``windows``: one (W_i, F) array per flight. Returns the scores per flight, and per fold
    the (train, test) flight sets, which never share a flight (``groups``: ``flight_folds``)."""
    lab = np.asarray(flight_labels)
    k = max(2, min(folds, int(min(np.sum(lab == 0), np.sum(lab == 1)))))
    if groups is not None:
        k = max(2, min(folds, len(set(groups))))
    scores = [np.zeros(len(w)) for w in windows]
    splits = []
    for test in flight_folds(lab, k, np.random.default_rng(seed), groups):
        train = [i for i in range(len(windows)) if i not in set(test.tolist())]
        splits.append((set(train), set(test.tolist())))
        xs = [windows[i] for i in train if len(windows[i])]
        ys = [np.full(len(windows[i]), lab[i]) for i in train if len(windows[i])]
        if not xs or len(np.unique(np.concatenate(ys))) < 2:
            for i in test:
                scores[i][:] = 0.5
            continue
        model = fit_logistic(np.concatenate(xs), np.concatenate(ys).astype(float), l2=l2)
        for i in test:
            if len(windows[i]):
                scores[i] = predict(model, windows[i])
    return scores, splits


def discriminate(
    windows: Sequence[np.ndarray], flight_labels: Sequence[int], *, folds: int = FOLDS,
    seed: int = 0, n_boot: int = BOOTSTRAP, groups: Sequence | None = None,
) -> dict:  # fmt: skip
    """AUC of telling class 1 (the expert) from class 0 (the clone) by flight-split
    logistic regression, with a 95 % bootstrap interval over flights (module docstring).
    NaN where a class has fewer than 2 flights with a window. ``groups``: ``flight_folds``."""
    lab = np.asarray(flight_labels)
    has = np.array([len(w) > 0 for w in windows], dtype=bool)
    n = {c: int(np.sum(has & (lab == c))) for c in (0, 1)}
    base = {"flights": {"clone": n[0], "expert": n[1]},
            "windows": {"clone": int(sum(len(w) for w, c in zip(windows, lab, strict=True) if c == 0)),
                        "expert": int(sum(len(w) for w, c in zip(windows, lab, strict=True) if c == 1))}}  # fmt: skip
    if min(n.values()) < 2:
        return {**base, "auc": math.nan, "auc_ci95": [math.nan, math.nan], "folds": 0}
    keep = np.flatnonzero(has)
    ws = [windows[i] for i in keep]
    lab = lab[keep]
    grp = None if groups is None else [groups[i] for i in keep]
    scores, splits = out_of_fold_scores(ws, lab, folds=folds, seed=seed, groups=grp)
    value = auc(
        np.concatenate(scores),
        np.concatenate([np.full(len(s), c) for s, c in zip(scores, lab, strict=True)]),
    )
    rng = np.random.default_rng(seed + 1)
    by_class = [np.flatnonzero(lab == c) for c in (0, 1)]
    boots = []
    for _ in range(n_boot):
        pick = np.concatenate([rng.choice(ix, size=len(ix), replace=True) for ix in by_class])
        s = np.concatenate([scores[i] for i in pick])
        y = np.concatenate([np.full(len(scores[i]), lab[i]) for i in pick])
        boots.append(auc(s, y))
    lo, hi = np.nanpercentile(boots, [2.5, 97.5])
    return {**base, "auc": value, "auc_ci95": [float(lo), float(hi)], "folds": len(splits)}


def feature_cues(clone_windows: np.ndarray, expert_windows: np.ndarray, top: int = 3) -> list[dict]:
    """What still tells the two apart, one window feature at a time: each feature's AUC of
    expert against clone windows (above 0.5: larger in the expert's windows, below: in the
    clone's), the ``top`` furthest from 0.5 first. Descriptive, not cross-validated: one
    feature and its direction are all a single-feature AUC fits. [] without both classes."""
    c, e = np.asarray(clone_windows), np.asarray(expert_windows)
    if not len(c) or not len(e):
        return []
    x = np.vstack([c, e])
    y = np.r_[np.zeros(len(c)), np.ones(len(e))]
    a = np.array([auc(x[:, j], y) for j in range(x.shape[1])])
    order = np.argsort(-np.abs(a - 0.5), kind="stable")[:top]
    return [{"feature": FEATURES[j], "auc": float(a[j])} for j in order]
