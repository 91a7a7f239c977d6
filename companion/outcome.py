"""What a flight is asked to do and what came of it: the exit codes, ``Goal``, ``Outcome``
and the ``--summary`` JSON (``FlightSummary``, the part of ``runner.Companion`` that reports).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flightmath.metrics import mean_passing_distance

#: Exit codes (docs/ARCHITECTURE.md "Companion exit codes").
EXIT_OK, EXIT_ERROR, EXIT_USAGE, EXIT_HEARTBEAT_LOST, EXIT_EMERGENCY, EXIT_MAX_SIM = (
    0,
    1,
    2,
    3,
    4,
    5,
)
EXIT_MODE_CHANGED = 6
EXIT_ENVELOPE = 7


@dataclass(frozen=True)
class Goal:
    """When the flight is complete (at most one of waypoints / duration_s is set)."""

    waypoints: int | None = None
    """Waypoint passes needed (laps x waypoints per lap, or the open track's length)."""
    duration_s: float | None = None
    """Vehicle time to fly, s."""
    max_sim_s: float | None = None
    """Give up (exit 5) after this much vehicle time, s."""

    def describe(self) -> str:
        if self.waypoints is not None:
            return f"{self.waypoints} waypoints"
        if self.duration_s is not None:
            return f"{self.duration_s:g} s"
        return "until stopped"


@dataclass
class Outcome:
    """What happened, for the summary line and ``--summary`` JSON."""

    exit_code: int = EXIT_OK
    reason: str = ""
    passes: list = field(default_factory=list)
    frames: int = 0
    duplicate_frames: int = 0
    frames_without_state: int = 0
    vehicle_resets: int = 0
    sim_s: float = 0.0
    latencies_s: list = field(default_factory=list)


class FlightSummary:
    """``Companion.summary``: the flight's summary (a mixin; reads the Companion's state)."""

    # -- results ------------------------------------------------------------------
    def summary(self) -> dict:
        o = self.outcome
        d = np.array([p.min_distance_m for p in o.passes])
        lat_ms = np.asarray(o.latencies_s) * 1e3
        n = self.track.n_waypoints
        return {
            "exit_code": o.exit_code,
            "exit_reason": o.reason,
            "pilot": self.policy.name,
            "track": self.track.name,
            "goal": {
                "waypoints": self.goal.waypoints,
                "duration_s": self.goal.duration_s,
                "max_sim_s": self.goal.max_sim_s,
            },
            "waypoints_passed": len(o.passes),
            "laps_completed": len(o.passes) // n
            if self.track.closed
            else int(self.pipeline.sequencer.finished),
            "d_bar_m": mean_passing_distance(d) if d.size else None,
            "passes": [
                {
                    "k": p.k,
                    "waypoint_index": p.waypoint_index,
                    "lap": p.k // n,
                    "min_distance_m": round(float(p.min_distance_m), 3),
                    "t_s": round(float(p.t_s), 3),
                    "how": p.how,
                }
                for p in o.passes
            ],
            "sim_s": o.sim_s,
            "shadow": None
            if self.shadow is None
            else {"pilot": self.shadow.name, "labels": self.shadow_labels},
            "frames": o.frames,
            "duplicate_frames": o.duplicate_frames,
            "frames_without_state": o.frames_without_state,
            "vehicle_resets": o.vehicle_resets,
            "commands_sent": self.sender.sent,
            "channels_released": self.sender.released,
            "release": {"sent": self.sender.released, "why_not": self.release_failure},
            "actions": {
                "replaced": self.counters.replaced,
                "replaced_non_finite": self.counters.replaced_non_finite,
                "replaced_bad_shape": self.counters.replaced_bad_shape,
                "replaced_exception": self.counters.replaced_exception,
                "clipped": self.counters.clipped,
            },
            "envelope": {
                "protect": self.protect_envelope,
                "limits": {
                    "max_bank_deg": self.config.envelope.max_bank_deg,
                    "max_pitch_deg": self.config.envelope.max_pitch_deg,
                    "alt_band_m": self.config.envelope.alt_band_m,
                },
                "events": dict(self.envelope.events),
                "first": self.envelope.first,
            },
            "stale_events": self.watchdog.stale_events if hasattr(self, "watchdog") else 0,
            "rates_hz": {k: round(self.rates.rate_hz(k), 2) for k in sorted(self.rates.count)},
            "rate_warnings": self.rate_problems,
            "latency_ms": {
                "n": int(lat_ms.size),
                "p50": float(np.percentile(lat_ms, 50)) if lat_ms.size else None,
                "p99": float(np.percentile(lat_ms, 99)) if lat_ms.size else None,
                "max": float(lat_ms.max()) if lat_ms.size else None,
            },
        }
