"""Seeded disturbances on the control surfaces (DART-style demonstrations).

Laskey et al., "DART: Noise Injection for Robust Imitation Learning" (CoRL 2017):
demonstrations in which the executed controls are perturbed show the pilot
correcting the resulting errors, so the clone learns recoveries from states it
would otherwise never see. Here the bridge adds piecewise-constant pulses to
the pilot's sticks before they reach the FDM:

    u_surface = clip(u_pilot + d_t, -1, 1)

d_t is zero except during pulses. Pulses start as a Poisson process of rate
``rate_hz``; each lasts U(duration_s) and has, per axis, amplitude N(0, amplitude_axis).
RC_CHANNELS keeps reporting the pilot's input (the label), SERVO_OUTPUT_RAW
reports the surfaces (pilot + disturbance). All zero by default; seeded by the
episode seed, so lockstep runs stay repeatable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfaceDisturbanceConfig:
    rate_hz: float = 0.0
    """Mean pulse starts per second of simulation (0 = off), 1/s."""
    duration_s: tuple[float, float] = (0.5, 1.5)
    """Each pulse lasts a uniform draw from this range, s."""
    amplitude: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """1-sigma pulse amplitude per axis (aileron, elevator, rudder), stick units."""
    start_after_s: float = 5.0
    """No pulse before this simulation time (let the pilot settle on the track), s."""

    def __post_init__(self) -> None:
        lo, hi = self.duration_s
        if not (math.isfinite(self.rate_hz) and self.rate_hz >= 0):
            raise ValueError(f"surface_disturbance.rate_hz must be >= 0, got {self.rate_hz}")
        if not (0 < lo <= hi <= 60):
            raise ValueError(
                f"surface_disturbance.duration_s must be 0 < lo <= hi <= 60, got {self.duration_s}"
            )
        if len(self.amplitude) != 3 or not all(0 <= a <= 1 for a in self.amplitude):
            raise ValueError(
                f"surface_disturbance.amplitude must be 3 values in [0, 1], got {self.amplitude}"
            )
        if not self.start_after_s >= 0:
            raise ValueError(
                f"surface_disturbance.start_after_s must be >= 0, got {self.start_after_s}"
            )

    @property
    def enabled(self) -> bool:
        return self.rate_hz > 0 and any(a > 0 for a in self.amplitude)


class SurfaceDisturbance:
    """d_t per control frame; ``reset(seed)`` starts an episode."""

    def __init__(self, cfg: SurfaceDisturbanceConfig, period_s: float) -> None:
        self.cfg = cfg
        self.period_s = period_s
        self.reset(0)

    def reset(self, seed: int) -> None:
        self.rng = np.random.default_rng([seed, 0xD1])  # apart from jitter and realism streams
        self.offset = np.zeros(3)
        self._until_s = -1.0
        self.pulses = 0

    def at(self, t_s: float) -> np.ndarray:
        """The disturbance for the frame that starts at ``t_s`` (call once per frame, in order)."""
        c = self.cfg
        if not c.enabled:
            return self.offset
        if t_s >= self._until_s:
            self.offset = np.zeros(3)
            if t_s >= c.start_after_s and self.rng.random() < 1.0 - math.exp(
                -c.rate_hz * self.period_s
            ):
                self._until_s = t_s + self.rng.uniform(*c.duration_s)
                self.offset = self.rng.standard_normal(3) * np.asarray(c.amplitude)
                self.pulses += 1
        return self.offset

    def apply(self, sticks: tuple[float, float, float], t_s: float) -> tuple[float, float, float]:
        """The surfaces: pilot sticks + d_t, clipped to [-1, 1]."""
        if not self.cfg.enabled:
            return sticks
        d = self.at(t_s)
        return tuple(
            min(1.0, max(-1.0, float(u) + float(x))) for u, x in zip(sticks, d, strict=True)
        )
