"""Clock modes (issue 2 "Clocks"): realtime, speedup:N, lockstep.

The FDM always advances in whole control frames of fixed simulation time;
the clock only decides *when* (wall time) the next frame is taken, so the
flight for a given stick sequence is the same in every mode.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass

from common.errors import ConfigError


@dataclass(frozen=True)
class ClockSpec:
    mode: str
    """"realtime", "speedup" or "lockstep"."""
    speedup: float = 1.0
    """Simulation seconds per wall second (realtime = 1)."""

    def __str__(self) -> str:
        return f"speedup:{self.speedup:g}" if self.mode == "speedup" else self.mode


def parse_clock(text: str) -> ClockSpec:
    """'realtime' | 'lockstep' | 'speedup:N' (N > 0) -> ClockSpec."""
    t = text.strip().lower()
    if t in ("realtime", "lockstep"):
        return ClockSpec(t, 1.0)
    m = re.fullmatch(r"speedup[:=]([0-9]*\.?[0-9]+)", t)
    if m and float(m.group(1)) > 0:
        return ClockSpec("speedup", float(m.group(1)))
    raise ConfigError(f"--clock {text!r}: expected realtime, lockstep or speedup:N with N > 0")


class Pacer:
    """Wall-clock schedule of frames for realtime / speedup."""

    def __init__(self, period_s: float, speedup: float) -> None:
        self.wall_per_frame_s = period_s / speedup
        self.rebase()

    def rebase(self) -> None:
        self._t0 = time.monotonic()
        self._n = 0

    def next_wall_s(self) -> float:
        return self._t0 + (self._n + 1) * self.wall_per_frame_s

    def advanced(self) -> bool:
        """Count one frame; True if we fell more than 1 s behind and re-anchored."""
        self._n += 1
        if time.monotonic() - self.next_wall_s() > 1.0:
            self.rebase()
            return True
        return False
