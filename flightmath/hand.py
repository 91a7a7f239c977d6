"""The pilot's hand: a first-order lag between the stick it wants and the stick it holds.

The synthetic expert (``companion.pilots.expert``) moves its stick towards the stick it
wants with a time constant ``hand_lag_s``; a clone may fly with a hand of its own
(issue 19, docs/likeness.md "A hand for the clone"): the network's answer is then the stick
wanted, and what is flown follows it with the same lag. One rule serves both, frame by frame
on the frames' stamps:

    alpha = 1 - exp(-dt / lag_s)        (1 when lag_s = 0: no hand)
    held  = held + alpha (wanted - held)

from ``held = 0`` (neutral sticks, as the vehicle starts) and ``dt = FIRST_DT_S`` at an
episode's first frame. A lag of tau at 10 Hz delays a slow input by about
(1 - alpha) / alpha frames: 0.016 s at 0.05 s, 0.06 s at 0.1 s, 0.1 s at 0.15 s.
"""

from __future__ import annotations

import math

import numpy as np

FIRST_DT_S = 0.1
"""The step of an episode's first frame, s (the control period: the expert's own rule)."""
MAX_LAG_S = 2.0
"""The longest hand lag a policy may carry, s."""


def check_lag(lag_s) -> float:
    """``lag_s`` as a float in [0, MAX_LAG_S] (ValueError otherwise)."""
    try:
        lag = float(lag_s)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"hand lag must be a number of seconds, got {lag_s!r}") from exc
    if not 0.0 <= lag <= MAX_LAG_S:  # NaN fails too
        raise ValueError(f"hand lag must be in [0, {MAX_LAG_S}] s, got {lag_s!r}")
    return lag


def lag_alpha(dt_s: float, lag_s: float) -> float:
    """How far the held stick moves towards the wanted one in ``dt_s``: 1 - exp(-dt / lag)."""
    return 1.0 if lag_s == 0 else 1.0 - math.exp(-dt_s / lag_s)


class HandLag:
    """The held stick, frame by frame (module docstring).

    ``push(t_s, wanted)`` returns the stick held at ``t_s``. A wanted stick that is not
    finite everywhere is returned as it is (the companion's rule for a bad output then flies
    neutral and counts it) and leaves the hand where it was, so one bad answer cannot stay in
    every later frame."""

    def __init__(self, lag_s: float, n_axes: int = 3) -> None:
        self.lag_s = check_lag(lag_s)
        self.n_axes = int(n_axes)
        self.reset()

    def reset(self) -> None:
        self.held = np.zeros(self.n_axes)
        self._t_last: float | None = None

    def push(self, t_s: float, wanted) -> np.ndarray:
        wanted = np.asarray(wanted, dtype=float)
        if wanted.shape != (self.n_axes,) or not np.all(np.isfinite(wanted)):
            return wanted
        dt = FIRST_DT_S if self._t_last is None else max(0.0, t_s - self._t_last)
        self._t_last = t_s
        self.held = self.held + lag_alpha(dt, self.lag_s) * (wanted - self.held)
        return self.held
