"""How a pilot flies, beyond where it flies: the behaviour the paper names as future work.

The paper judges a clone by d-bar (eq. 12) and by d-bar tau* against its pilot (eq. 13,
``flightmath.metrics.trajectory_deviation``). Its future work asks how far the clone
imitates the pilot "in reaction time and in mistakes", such as "attempting to roll 90
degrees but overshooting". These are pure functions of a flight's per-frame columns
(10 Hz control frames; ``training.samples``), so they read the same for the expert, a
clone or a person:

===========================  ======  ==============================================
metric                       unit    definition
===========================  ======  ==============================================
reaction time                s       waypoint switch -> first deliberate stick response
                                     (``reaction_times_s``)
roll overshoot               deg     peak bank in a turn's first half minus its settled
                                     bank (``roll_overshoots_deg``)
bank in the turns            deg     settled bank of each turn (``turn_banks_deg``)
turn radius                  m       median V_h / |d chi / dt| over each turn
                                     (``turn_radii_m``)
stick Wasserstein-1          stick   per axis, W1 between two samples of stick
                                     positions (``stick_wasserstein``)
large-stick share            1       share of frames with ||u|| > 0.6 (``large_stick_share``)
stick roughness              stick   mean |u_k - u_(k-1)| per axis (``stick_roughness``)
===========================  ======  ==============================================

``fit_ar1`` fits the texture of a stick residual (the pilot's stick minus a policy's) as a
first-order autoregressive process per axis, the noise model a sampling policy carries
(``companion.policies.StickNoise``, docs/likeness.md).

Sticks are in [-1, 1] (aileron, elevator, rudder); bank is ATTITUDE roll, rad in, degrees
out where the name says so. A turn is a stretch of at least ``TURN_MIN_S`` with |bank| above
``TURN_BANK_DEG`` on one side. No I/O here: ``training.experiments.likeness`` reads the logs.
"""

from __future__ import annotations

import math

import numpy as np

#: A stick movement counts as a deliberate response when the stick, averaged over the last
#: ``REACTION_WINDOW`` frames, has moved this far (stick units, either aileron or elevator)
#: from where it was held over the same span before the switch. The synthetic pilot's white
#: tremor (sigma 0.06 aileron, configs/companion/expert_f16.yaml) averages to 0.027 over 5
#: frames, so 0.15 is more than five of its sigmas, and a roll-in moves the aileron 0.3-1.
REACTION_THRESHOLD = 0.15
#: Frames averaged (trailing, 0.5 s at 10 Hz) before the reaction threshold is applied. The
#: average is causal: a response is never found before it began.
REACTION_WINDOW = 5
#: A switch without a response within this long (s), or before the next switch, has no
#: reaction time (NaN): a waypoint straight ahead needs no input.
REACTION_MAX_S = 5.0
#: Stick axes the reaction time watches: aileron and elevator.
REACTION_AXES = (0, 1)
#: A turn: |bank| above this, deg ...
TURN_BANK_DEG = 20.0
#: ... for at least this long, s, on one side.
TURN_MIN_S = 4.0
#: ||u|| above this is a large input (the paper's resampling keeps every such frame).
LARGE_STICK = 0.6


# ---------------------------------------------------------------------------
# Reaction time
# ---------------------------------------------------------------------------


def switch_indices(waypoint_k: np.ndarray) -> np.ndarray:
    """Frames at which the current waypoint changed (the frame after it was passed)."""
    k = np.asarray(waypoint_k)
    return np.flatnonzero(np.diff(k) != 0) + 1


def trailing_mean(x: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last ``window`` rows up to and including each row (fewer at the start);
    (N, ...) -> (N, ...)."""
    x = np.asarray(x, dtype=float)
    c = np.cumsum(np.concatenate([np.zeros((1, *x.shape[1:])), x]), axis=0)
    i = np.arange(1, len(x) + 1)
    lo = np.maximum(i - window, 0)
    n = (i - lo).reshape(-1, *([1] * (x.ndim - 1)))
    return (c[i] - c[lo]) / n


def reaction_times_s(
    t_s: np.ndarray,
    u: np.ndarray,
    switches: np.ndarray,
    *,
    threshold: float = REACTION_THRESHOLD,
    window: int = REACTION_WINDOW,
    max_s: float = REACTION_MAX_S,
    axes: tuple[int, ...] = REACTION_AXES,
) -> np.ndarray:
    """Reaction time of each waypoint switch, s (NaN: no deliberate response).

    For a switch at frame i0 (time t0), the held stick is the mean of u over the
    ``window`` frames before i0. The response is the first frame i >= i0 at which the
    trailing ``window``-frame mean of u differs from the held stick by more than
    ``threshold`` on any of ``axes``; its reaction time is t_i - t0. Only frames before the
    next switch and within ``max_s`` count. A switch with fewer than ``window`` frames
    before it has no held stick (NaN). ``t_s`` (N,), ``u`` (N, 3), ``switches`` frame indices.
    """
    t = np.asarray(t_s, dtype=float)
    u = np.asarray(u, dtype=float)[:, list(axes)]
    sm = trailing_mean(u, window)
    sw = np.asarray(switches, dtype=int)
    out = np.full(len(sw), np.nan)
    for n, i0 in enumerate(sw):
        if i0 < window or i0 >= len(t):
            continue
        held = u[i0 - window : i0].mean(axis=0)
        end = sw[n + 1] if n + 1 < len(sw) else len(t)
        span = np.arange(i0, end)
        span = span[t[span] - t[i0] <= max_s + 1e-9]
        moved = np.flatnonzero(np.max(np.abs(sm[span] - held), axis=1) > threshold)
        if moved.size:
            out[n] = t[span[moved[0]]] - t[i0]
    return out


# ---------------------------------------------------------------------------
# Turns: overshoot, bank, radius
# ---------------------------------------------------------------------------


def turn_segments(
    t_s: np.ndarray, bank_rad: np.ndarray, *, bank_deg: float = TURN_BANK_DEG,
    min_s: float = TURN_MIN_S,
) -> list[slice]:  # fmt: skip
    """The turns of a flight: maximal runs of frames with bank beyond ``bank_deg`` on one
    side (left or right), lasting at least ``min_s`` (first to last frame)."""
    t = np.asarray(t_s, dtype=float)
    b = np.asarray(bank_rad, dtype=float)
    side = np.where(b > math.radians(bank_deg), 1, np.where(b < -math.radians(bank_deg), -1, 0))
    out = []
    edges = np.flatnonzero(np.diff(side) != 0) + 1
    for lo, hi in zip(np.r_[0, edges], np.r_[edges, len(side)], strict=True):
        if side[lo] != 0 and t[hi - 1] - t[lo] >= min_s:
            out.append(slice(int(lo), int(hi)))
    return out


def _settled_and_peak_deg(bank_rad: np.ndarray) -> tuple[float, float]:
    """(settled, peak) bank of one turn's frames, deg, both on the turn's side (> 0)."""
    b = np.degrees(np.asarray(bank_rad, dtype=float))
    b = b * np.sign(np.mean(b))
    half = len(b) // 2
    return float(np.median(b[half:])), float(np.max(b[: max(half, 1)]))


def turn_banks_deg(t_s: np.ndarray, bank_rad: np.ndarray, **kw) -> np.ndarray:
    """Settled bank of each turn (``turn_segments``), deg > 0: the median |bank| over the
    turn's second half (after the roll-in and its overshoot)."""
    return np.array(
        [_settled_and_peak_deg(bank_rad[s])[0] for s in turn_segments(t_s, bank_rad, **kw)]
    )


def roll_overshoots_deg(t_s: np.ndarray, bank_rad: np.ndarray, **kw) -> np.ndarray:
    """Roll overshoot of each turn, deg: the peak |bank| over the turn's first half (the
    roll-in) minus its settled bank (``turn_banks_deg``). 0 for a roll-in that stops at its
    bank; negative where the pilot keeps steepening through the turn."""
    out = []
    for s in turn_segments(t_s, bank_rad, **kw):
        settled, peak = _settled_and_peak_deg(bank_rad[s])
        out.append(peak - settled)
    return np.array(out)


def turn_radii_m(
    t_s: np.ndarray, position_enu_m: np.ndarray, bank_rad: np.ndarray, **kw
) -> np.ndarray:
    """Radius of each turn, m: the median over its frames of V_h / |d chi / dt|, with the
    horizontal speed V_h and course chi from the ENU positions (central differences)."""
    t = np.asarray(t_s, dtype=float)
    p = np.asarray(position_enu_m, dtype=float)
    if len(t) < 3:
        return np.zeros(0)
    v = np.gradient(p[:, :2], t, axis=0)
    chi = np.unwrap(np.arctan2(v[:, 1], v[:, 0]))
    rate = np.abs(np.gradient(chi, t))
    speed = np.hypot(v[:, 0], v[:, 1])
    with np.errstate(divide="ignore"):
        r = np.where(rate > 0, speed / rate, np.inf)
    return np.array([float(np.median(r[s])) for s in turn_segments(t, bank_rad, **kw)])


# ---------------------------------------------------------------------------
# Sticks
# ---------------------------------------------------------------------------


def wasserstein1(a: np.ndarray, b: np.ndarray) -> float:
    """Wasserstein-1 distance between two 1-D samples (same unit as the samples): the
    integral of |F_a(x) - F_b(x)| dx over their empirical CDFs. NaN if either is empty."""
    a = np.sort(np.asarray(a, dtype=float).ravel())
    b = np.sort(np.asarray(b, dtype=float).ravel())
    if not a.size or not b.size:
        return float("nan")
    x = np.sort(np.concatenate([a, b]))
    dx = np.diff(x)
    fa = np.searchsorted(a, x[:-1], side="right") / a.size
    fb = np.searchsorted(b, x[:-1], side="right") / b.size
    return float(np.sum(np.abs(fa - fb) * dx))


def stick_wasserstein(u: np.ndarray, u_ref: np.ndarray) -> np.ndarray:
    """Per-axis W1 (``wasserstein1``) of stick samples ``u`` (N, 3) against ``u_ref`` (M, 3)."""
    u, r = np.asarray(u, dtype=float), np.asarray(u_ref, dtype=float)
    return np.array([wasserstein1(u[:, k], r[:, k]) for k in range(u.shape[1])])


def large_stick_share(u: np.ndarray, threshold: float = LARGE_STICK) -> float:
    """Share of frames with ||u|| (all three axes) above ``threshold``; NaN for no frames."""
    u = np.asarray(u, dtype=float)
    return float(np.mean(np.linalg.norm(u, axis=1) > threshold)) if len(u) else float("nan")


def stick_roughness(u: np.ndarray) -> np.ndarray:
    """Mean |u_k - u_(k-1)| per axis (stick units per frame): the texture of the inputs."""
    u = np.asarray(u, dtype=float)
    return np.abs(np.diff(u, axis=0)).mean(axis=0) if len(u) > 1 else np.full(u.shape[1], np.nan)


def consecutive(t_s: np.ndarray, group: np.ndarray | None = None, max_dt_s: float = 0.15):
    """Boolean mask: row k follows row k-1 as the next control frame (same ``group``, e.g.
    one log's segment, and 0 < t_k - t_(k-1) <= ``max_dt_s``). Row 0 is never consecutive."""
    t = np.asarray(t_s, dtype=float)
    ok = np.zeros(len(t), dtype=bool)
    if len(t) > 1:
        dt = np.diff(t)
        ok[1:] = (dt > 0) & (dt <= max_dt_s)
        if group is not None:
            g = np.asarray(group)
            ok[1:] &= g[1:] == g[:-1]
    return ok


def fit_ar1(r: np.ndarray, follows: np.ndarray) -> dict[str, list[float]]:
    """Per-axis AR(1) fit of a residual ``r`` (N, A): n_k = rho n_(k-1) + sqrt(1 - rho^2)
    sigma e_k, e_k ~ N(0, 1), so sigma is the stationary standard deviation.

    ``follows[k]`` says row k is the frame after row k-1 (``consecutive``); only those
    pairs enter rho. The pooled mean is removed first (a policy's bias is not texture).
    rho is the lag-1 autocorrelation over the pairs, clipped to [-0.99, 0.99]; sigma the
    pooled standard deviation. The fit reproduces the residual's variance and its mean
    squared frame-to-frame change, 2 sigma^2 (1 - rho). Returns {"rho", "sigma", "mean",
    "rows", "pairs"}; ValueError with fewer than 10 pairs."""
    r = np.asarray(r, dtype=float)
    follows = np.asarray(follows, dtype=bool)
    if r.ndim != 2 or len(follows) != len(r):
        raise ValueError(f"residual {r.shape} and follows {follows.shape} do not match")
    pairs = int(np.count_nonzero(follows[1:])) if len(r) else 0
    if pairs < 10:
        raise ValueError(f"AR(1) fit needs at least 10 consecutive pairs, got {pairs}")
    mean = r.mean(axis=0)
    c = r - mean
    sigma = c.std(axis=0)
    k = np.flatnonzero(follows)
    cur, prev = c[k], c[k - 1]
    denom = np.sqrt((cur**2).sum(axis=0) * (prev**2).sum(axis=0))
    with np.errstate(invalid="ignore", divide="ignore"):
        rho = np.where(denom > 0, (cur * prev).sum(axis=0) / denom, 0.0)
    rho = np.clip(rho, -0.99, 0.99)
    return {"rho": rho.tolist(), "sigma": sigma.tolist(), "mean": mean.tolist(),
            "rows": int(len(r)), "pairs": pairs}  # fmt: skip


# ---------------------------------------------------------------------------
# One flight
# ---------------------------------------------------------------------------


def altitude_spread_m(alt_m: np.ndarray) -> float:
    """How tightly a flight holds its height: the standard deviation of its altitude over the
    flight, m (NaN for fewer than 2 samples). Two pilots on the same track share the track's
    own altitude profile, so the difference between them is how each holds it."""
    a = np.asarray(alt_m, dtype=float)
    return float(a.std()) if a.size >= 2 else float("nan")


def flight_behaviour(cols: dict[str, np.ndarray]) -> dict[str, list[float]]:
    """Every per-event metric of one flight from its columns (``t_s``, ``u`` (N, 3),
    ``waypoint_k``, ``attitude_rad`` (N, 3), ``position_enu_m`` (N, 3)): lists of reaction
    times (s, finite only), roll overshoots (deg), turn banks (deg), turn radii (m), and the
    flight's large-stick share, per-axis roughness and altitude spread (m)."""
    t, u, att = cols["t_s"], cols["u"], cols["attitude_rad"]
    rt = reaction_times_s(t, u, switch_indices(cols["waypoint_k"]))
    return {
        "reaction_s": [float(x) for x in rt if np.isfinite(x)],
        "roll_overshoot_deg": roll_overshoots_deg(t, att[:, 0]).tolist(),
        "turn_bank_deg": turn_banks_deg(t, att[:, 0]).tolist(),
        "turn_radius_m": turn_radii_m(t, cols["position_enu_m"], att[:, 0]).tolist(),
        "large_stick_share": large_stick_share(u),
        "roughness": stick_roughness(u).tolist(),
        "altitude_spread_m": altitude_spread_m(cols["position_enu_m"][:, 2]),
    }
