"""Perception delay: a policy that acts on the state it saw ``delay_s`` ago (issue 19: the
pilot's reaction time, docs/likeness.md "Perception delay").

One rule serves flight and training: at a frame stamped t the policy sees the state of the
latest frame stamped at or before t - delay_s (``SLACK_S`` absorbs the rounding of stamps in
ms). ``DelayLine`` applies it frame by frame in the companion; ``delayed_rows`` applies it
to a whole segment when a dataset pairs each label with the state its pilot reacted to.

A policy may also fly with a delay that varies as the pilot's does (``JitteredDelayLine``):
at every frame a delay is drawn uniformly from a range and the policy sees the frame whose
stamp is nearest t - delay, the synthetic expert's own rule (``companion.pilots.expert``:
with a 0.2-0.3 s range at 10 Hz, the state of 0.2 s or of 0.3 s ago, about half the time each).

A delay between two frames (``interpolated``: docs/likeness.md, "A delay between two frames"):
the state of t - delay_s interpolated linearly between the latest frame at or before it (j0)
and the next one (j1), with weight w = (t - delay_s - t_j0) / (t_j1 - t_j0) on j1; angles
(roll_n in x, roll and yaw in the attitude) across their wrap. Where w is within ``SLACK_S``
of a frame, or the two frames are not consecutive (further apart than ``MAX_INTERP_GAP_S``)
or lie on two sides of a waypoint switch (the waypoint vectors jump there), the state is
j0's: the step rule. ``interpolated_rows`` gives (j0, j1, w) for a segment,
``InterpolatedDelayLine`` the state frame by frame; both call ``interp_weight``.
"""

from __future__ import annotations

from collections import deque
from typing import Any

import numpy as np

SLACK_S = 1e-3
"""Stamps within this of t - delay_s count as at it, s."""
MAX_DELAY_S = 2.0
"""The longest delay a policy may carry, s."""


def check_delay(delay_s: float) -> float:
    """``delay_s`` as a float in [0, MAX_DELAY_S] (ValueError otherwise)."""
    d = float(delay_s)
    if not 0.0 <= d <= MAX_DELAY_S:
        raise ValueError(f"perception delay must be in [0, {MAX_DELAY_S}] s, got {delay_s!r}")
    return d


def delayed_rows(t_s: np.ndarray, delay_s: float, max_age_s: float) -> np.ndarray:
    """For each frame i of a segment (``t_s`` ascending), the index of the frame whose state
    a policy delayed by ``delay_s`` sees at t_s[i]: the latest j with
    t_s[j] <= t_s[i] - delay_s + SLACK_S; -1 where there is none (the segment's first
    frames) or where that frame is older than t_s[i] - delay_s - max_age_s (lost frames)."""
    t = np.asarray(t_s, dtype=float)
    d = check_delay(delay_s)
    j = np.searchsorted(t, t - d + SLACK_S, side="right") - 1
    jj = np.clip(j, 0, None)
    ok = (j >= 0) & (t[jj] >= t - d - max_age_s)
    return np.where(ok, j, -1)


def check_delay_range(range_s, trained_s: float = 0.0) -> tuple[float, float]:
    """``range_s`` as (lo, hi) with 0 <= lo <= hi <= MAX_DELAY_S that contains ``trained_s``,
    the delay the network was trained with (ValueError otherwise: a network flown only at
    delays it never learnt to answer is refused)."""
    try:
        lo, hi = (float(v) for v in range_s)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"perception delay range must be two numbers, got {range_s!r}") from exc
    if not (0.0 <= lo <= hi <= MAX_DELAY_S):
        raise ValueError(f"perception delay range must satisfy 0 <= lo <= hi <= {MAX_DELAY_S} s, "
                         f"got {range_s!r}")  # fmt: skip
    if not lo - SLACK_S <= trained_s <= hi + SLACK_S:
        raise ValueError(f"perception delay range {lo:g}-{hi:g} s does not contain the "
                         f"{trained_s:g} s the network was trained with")  # fmt: skip
    return lo, hi


MAX_INTERP_GAP_S = 0.15
"""Two frames further apart than this are not interpolated between, s (a lost frame)."""


def interp_weight(t_target: float, t0: float, t1: float | None, same_segment: bool) -> float:
    """The weight on the later frame (stamped t1) of the state at ``t_target``, between the
    frame stamped t0 <= t_target (+ slack) and the next one; 0 (the frame t0's state) where
    the module's rule says (module docstring)."""
    if t1 is None or not same_segment or t1 - t0 > MAX_INTERP_GAP_S or t1 <= t0:
        return 0.0
    w = (t_target - t0) / (t1 - t0)
    return 0.0 if w * (t1 - t0) <= SLACK_S else min(1.0, w)


def interpolated_rows(
    t_s: np.ndarray, delay_s: float, max_age_s: float, segment_key: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For each frame i of a segment, (j0, j1, w): the state a policy delayed by ``delay_s``
    sees at t_s[i] is (1 - w) state[j0] + w state[j1] (``interp_weight``; j1 = j0 where w is
    0). j0 is ``delayed_rows``' frame, -1 where there is none (then j1 = -1 and w = 0).
    ``segment_key`` (e.g. the waypoint index per frame): frames with different keys are not
    interpolated between."""
    t = np.asarray(t_s, dtype=float)
    d = check_delay(delay_s)
    j0 = delayed_rows(t, d, max(max_age_s, MAX_INTERP_GAP_S))  # the frame before, checked below
    j1 = j0.copy()
    w = np.zeros(len(t))
    for i in np.flatnonzero(j0 >= 0):
        a = int(j0[i])
        nxt = a + 1 < len(t)
        same = nxt and (segment_key is None or segment_key[a] == segment_key[a + 1])
        wi = interp_weight(t[i] - d, t[a], t[a + 1] if nxt else None, bool(same))
        if wi > 0.0:
            j1[i], w[i] = a + 1, wi
        elif t[a] < t[i] - d - max_age_s - SLACK_S:  # the step rule's frame, too old
            j0[i] = j1[i] = -1
    return j0, j1, w


def _wrapped(d: np.ndarray, period: float) -> np.ndarray:
    """Differences ``d`` wrapped into [-period / 2, period / 2)."""
    return (d + 0.5 * period) % period - 0.5 * period


def _back_in_range(v: np.ndarray, period: float) -> np.ndarray:
    """Angles pushed past +-period / 2 by an interpolation across the wrap, brought back."""
    half = 0.5 * period
    return np.where(v > half, v - period, np.where(v < -half, v + period, v))


def interpolate_states(a, b, w, wrap_turns=(), wrap_rad=()) -> np.ndarray:
    """(1 - w) a + w b, written a + w (b - a), over the last axis; the columns in
    ``wrap_turns`` (angles in turns, e.g. roll_n) and ``wrap_rad`` (angles in rad) across
    their wrap, the shorter way round. ``w``: a number, or one per row of 2-D ``a``, ``b``."""
    a = np.asarray(a, dtype=float)
    diff = np.asarray(b, dtype=float) - a
    w = np.asarray(w, dtype=float)
    if w.ndim == 1:
        w = w[:, None]
    cols = [(c, 1.0) for c in wrap_turns] + [(c, 2.0 * np.pi) for c in wrap_rad]
    for c, period in cols:
        diff[..., c] = _wrapped(diff[..., c], period)
    out = a + w * diff
    for c, period in cols:
        out[..., c] = _back_in_range(out[..., c], period)
    return out


class DelayLine:
    """``delayed_rows``'s rule frame by frame: ``push(t_s, value)`` returns the value pushed
    with the latest stamp at or before t_s - delay_s, or the oldest one kept while the
    episode is younger than the delay (there is nothing older to see)."""

    def __init__(self, delay_s: float) -> None:
        self.delay_s = check_delay(delay_s)
        self._buf: deque[tuple[float, Any]] = deque()

    def reset(self) -> None:
        self._buf.clear()

    def push(self, t_s: float, value: Any) -> Any:
        buf = self._buf
        buf.append((float(t_s), value))
        seen = float(t_s) - self.delay_s + SLACK_S
        while len(buf) > 1 and buf[1][0] <= seen:
            buf.popleft()
        return buf[0][1]


class JitteredDelayLine:
    """A delay drawn afresh every frame, uniformly in ``range_s``: ``push(t_s, value)`` returns
    the value pushed with the stamp nearest t_s - delay (of two equally near, the older), or
    the oldest one kept while the episode is younger than the delay. The draws come from the
    generator given to ``reset`` (the same generator, the same flight)."""

    def __init__(self, range_s, trained_s: float = 0.0) -> None:
        self.range_s = check_delay_range(range_s, trained_s)
        self._buf: deque[tuple[float, Any]] = deque()
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        self._buf.clear()
        if rng is not None:
            self._rng = rng

    def push(self, t_s: float, value: Any) -> Any:
        buf = self._buf
        t = float(t_s)
        buf.append((t, value))
        lo, hi = self.range_s
        oldest = t - hi + SLACK_S  # no draw looks further back than the latest frame before it
        while len(buf) > 1 and buf[1][0] <= oldest:
            buf.popleft()
        target = t - float(self._rng.uniform(lo, hi))
        best = min(range(len(buf)), key=lambda i: abs(buf[i][0] - target))
        return buf[best][1]


class InterpolatedDelayLine:
    """``interpolated_rows``' rule frame by frame: ``push(t_s, value, key)`` returns the value
    of t_s - delay_s interpolated between the two frames around it (``interpolate_states``,
    the ``wrap_turns`` columns across their wrap), or the oldest one kept while the episode is
    younger than the delay. ``key`` (the waypoint index): frames with different keys are not
    interpolated between."""

    def __init__(self, delay_s: float, wrap_turns=()) -> None:
        self.delay_s = check_delay(delay_s)
        self.wrap_turns = tuple(wrap_turns)
        self._buf: deque[tuple[float, Any, Any]] = deque()

    def reset(self) -> None:
        self._buf.clear()

    def push(self, t_s: float, value, key=None):
        buf = self._buf
        buf.append((float(t_s), value, key))
        target = float(t_s) - self.delay_s
        seen = target + SLACK_S
        while len(buf) > 1 and buf[1][0] <= seen:
            buf.popleft()
        t0, v0, k0 = buf[0]
        if len(buf) < 2 or t0 > seen:  # younger than the delay: the oldest frame kept
            return v0
        t1, v1, k1 = buf[1]
        w = interp_weight(target, t0, t1, k0 == k1)
        return v0 if w == 0.0 else interpolate_states(v0, v1, w, wrap_turns=self.wrap_turns)
