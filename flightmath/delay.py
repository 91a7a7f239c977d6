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
