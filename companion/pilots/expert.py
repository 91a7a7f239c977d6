"""The synthetic, human-like expert pilot (SPEC.md sections 4 and 8).

It stands in for the paper's human demonstrations, so it must fly like a
person rather than a perfect controller:

- it perceives the same ``Frame`` the companion builds from telemetry, but
  acts on what it saw a reaction delay ago (0.2-0.3 s, drawn per decision);
- its hand moves the stick with a first-order lag and a correlated tremor;
- it aims at the current waypoint, and starts its turn for the next one a
  little before reaching it (a lead time it estimates afresh, with jitter, at
  each waypoint);
- it turns by rolling to a bank angle, pulling as the bank builds
  (roll-then-pull), and rolling out as the heading comes round -- a little late,
  so the heading overshoots and is corrected;
- it holds the track's altitude (1524 m on the tasks) with the elevator.

The control law is a pilot's rule of thumb, not an optimal controller:

    course error   e = wrap(bearing to target - course over ground)
    turn rate      w* = k_course e + n_pronav lambda_dot   (lambda: line of sight)
    bank wanted    phi* = clip(atan(w* V / g), +-max_bank)
    aileron        da = k_bank (phi* - phi) - k_roll_damp phi_dot
    vertical       vs* = clip(k_alt (h* - h), +-max_vs);  a* = k_vs (vs* - vs)
    elevator       de = elevator_per_g ((1 + a*/g)/cos(phi) - 1) + trim
    trim           d(trim)/dt = k_trim (h* - h)      (the pilot trims out a steady error)
    rudder         dr = rudder_per_aileron da

"Practice" for a new aircraft is a YAML file of these gains
(``configs/companion/expert_<aircraft>.yaml``). Every random draw comes from
the generator passed to ``reset``: the same seed gives the same flight.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from common.config import load_config
from common.errors import ConfigError
from flightmath.frames import wrap_pi
from flightmath.pipeline import Frame
from flightmath.tracks import Track

#: configs/companion, next to this package.
CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs" / "companion"
G_M_S2 = 9.80665


@dataclass(frozen=True)
class HumanConfig:
    """How the pilot is human: delay, hand and attention."""

    reaction_delay_s: tuple[float, float] = (0.2, 0.3)
    """Range of the perception-to-action delay, s (drawn uniformly per decision)."""
    hand_lag_s: float = 0.1
    """Time constant of the hand moving the stick towards the wanted value, s."""
    tremor: tuple[float, float, float] = (0.015, 0.008, 0.005)
    """Standard deviation of the stick tremor per axis (aileron, elevator, rudder), stick units."""
    tremor_tau_s: float = 0.4
    """Correlation time of the tremor (Ornstein-Uhlenbeck), s."""
    lead_jitter: float = 0.15
    """Relative spread of the turn lead time the pilot judges at each waypoint (1 sigma)."""
    rollout_late_s: float = 0.6
    """How much later than needed the pilot rolls out of a turn, s: it keeps the bank it
    wanted this long ago while the wanted bank shrinks, so the heading overshoots."""
    aim_error_m: float = 30.0
    """Error of the pilot's judgement of where a waypoint is, m (1 sigma per horizontal
    axis, drawn afresh for each waypoint): nobody flies exactly over a point."""

    def __post_init__(self) -> None:
        lo, hi = self.reaction_delay_s
        if not 0.0 <= lo <= hi <= 2.0:
            raise ValueError(f"reaction_delay_s must satisfy 0 <= lo <= hi <= 2, got {lo}, {hi}")
        if self.hand_lag_s < 0 or self.tremor_tau_s <= 0:
            raise ValueError("hand_lag_s must be >= 0 and tremor_tau_s > 0")
        if any(s < 0 for s in self.tremor) or not 0 <= self.lead_jitter < 1:
            raise ValueError("tremor must be >= 0 and lead_jitter in [0, 1)")
        if self.rollout_late_s < 0:
            raise ValueError(f"rollout_late_s must be >= 0, got {self.rollout_late_s}")
        if self.aim_error_m < 0:
            raise ValueError(f"aim_error_m must be >= 0, got {self.aim_error_m}")


@dataclass(frozen=True)
class ExpertConfig:
    """The expert's "practice" on one aircraft: its gains and limits."""

    aircraft: str
    """Aircraft these gains were practised on (informational)."""
    human: HumanConfig = field(default_factory=HumanConfig)
    """Reaction delay, hand lag, tremor."""
    max_bank_deg: float = 60.0
    """Largest bank the pilot uses in a turn, degrees."""
    k_course: float = 0.1
    """Turn rate wanted per rad of course error to the target, 1/s."""
    n_pronav: float = 3.0
    """Turn rate wanted per rad/s of line-of-sight rotation (proportional navigation)."""
    rollout_lead_deg: float = 4.0
    """Course error at which the pilot leaves its turn bank and rolls out, degrees."""
    k_bank: float = 0.5
    """Aileron per rad of bank error (stick units / rad)."""
    k_roll_damp: float = 0.05
    """Aileron against the roll rate (stick units per rad/s)."""
    k_alt: float = 0.1
    """Vertical speed wanted per metre of altitude error, 1/s."""
    max_vs_m_s: float = 20.0
    """Largest vertical speed the pilot asks for to regain altitude, m/s."""
    k_vs: float = 0.5
    """Vertical acceleration wanted per m/s of vertical-speed error, 1/s."""
    max_vertical_accel_m_s2: float = 10.0
    """Clip on that vertical acceleration, m/s^2."""
    elevator_per_g: float = 0.08
    """Elevator needed per g of extra load factor (stick units / g)."""
    k_trim: float = 1e-4
    """Elevator trim rate per metre of altitude error, stick units / (m s)."""
    max_trim: float = 0.2
    """Largest elevator trim, stick units."""
    rudder_per_aileron: float = 0.0
    """Rudder mixed with aileron for coordination (stick units per unit aileron)."""
    turn_lead_s: float = 1.5
    """Time to go at which a 72-degree turn is started; scaled by the turn's size, s."""
    min_lead_s: float = 0.3
    """Lead used even for the smallest turns, s."""
    altitude_m: float | None = None
    """Altitude to hold, m MSL; null = the current waypoint's altitude."""
    max_stick: float = 1.0
    """Largest stick deflection the pilot uses, stick units."""

    def __post_init__(self) -> None:
        if not 5.0 <= self.max_bank_deg <= 85.0:
            raise ValueError(f"max_bank_deg must be in [5, 85], got {self.max_bank_deg}")
        if not 0.0 < self.max_stick <= 1.0:
            raise ValueError(f"max_stick must be in (0, 1], got {self.max_stick}")
        for name in ("k_course", "k_bank", "k_alt", "k_vs", "elevator_per_g", "max_vs_m_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        if self.turn_lead_s < 0 or self.min_lead_s < 0:
            raise ValueError("turn_lead_s and min_lead_s must be >= 0")


def load_expert_config(name_or_path: str | Path) -> ExpertConfig:
    """The practice file for an aircraft name (configs/companion/expert_NAME.yaml) or a path."""
    p = Path(name_or_path)
    if p.suffix not in (".yaml", ".yml"):
        p = CONFIG_DIR / f"expert_{name_or_path}.yaml"
        if not p.exists():
            known = sorted(x.stem.removeprefix("expert_") for x in CONFIG_DIR.glob("expert_*.yaml"))
            raise ConfigError(
                f"no expert practice for aircraft {str(name_or_path)!r} "
                f"(known: {', '.join(known)}); write {p} or pass a YAML path"
            )
    return load_config(ExpertConfig, p)


class ExpertPilot:
    """The human-like synthetic pilot; satisfies ``companion.policies.Policy``."""

    name = "expert"

    def __init__(self, config: ExpertConfig) -> None:
        self.config = config
        self._track: Track | None = None
        self._rng = np.random.default_rng(0)
        # Enough frames for the longest delay at 10 Hz telemetry, with margin.
        self._seen: deque[Frame] = deque(maxlen=int(config.human.reaction_delay_s[1] / 0.1) + 4)
        self._stick = np.zeros(3)
        self._tremor = np.zeros(3)
        self._t_last: float | None = None
        self._lead_for_k = -1
        self._lead_s = 0.0
        self._turning_for_k = -1
        self._aim: dict[int, np.ndarray] = {}
        self._trim = 0.0
        self._t_decided: float | None = None
        self._bank_wanted: deque[tuple[float, float]] = deque()

    def reset(self, track: Track, *, rng: np.random.Generator) -> None:
        self._track = track
        self._rng = rng
        self._seen.clear()
        self._stick = np.zeros(3)
        self._tremor = np.zeros(3)
        self._t_last = None
        self._lead_for_k = -1
        self._turning_for_k = -1
        self._aim = {}
        self._trim = 0.0
        self._t_decided = None
        self._bank_wanted.clear()

    # -- the loop: perceive (delayed), decide, move the hand -------------------
    def act(self, frame: Frame) -> np.ndarray:
        if self._track is None:
            raise RuntimeError("ExpertPilot.act before reset(track, rng=...)")
        self._seen.append(frame)
        h = self.config.human
        delay_s = self._rng.uniform(*h.reaction_delay_s)
        perceived = min(self._seen, key=lambda f: abs(f.t_s - (frame.t_s - delay_s)))
        wanted = self.decide(perceived)
        dt = 0.1 if self._t_last is None else max(0.0, frame.t_s - self._t_last)
        self._t_last = frame.t_s
        alpha = 1.0 if h.hand_lag_s == 0 else 1.0 - math.exp(-dt / h.hand_lag_s)
        self._stick = self._stick + alpha * (wanted - self._stick)
        # Ornstein-Uhlenbeck tremor with stationary std h.tremor.
        rho = math.exp(-dt / h.tremor_tau_s)
        sigma = np.asarray(h.tremor)
        self._tremor = rho * self._tremor + sigma * math.sqrt(1 - rho * rho) * self._rng.normal(
            size=3
        )
        return np.clip(self._stick + self._tremor, -1.0, 1.0)

    def decide(self, f: Frame) -> np.ndarray:
        """The stick the pilot wants for what it perceives (no delay, hand or tremor)."""
        c = self.config
        track = self._track
        assert track is not None
        roll, _pitch, _yaw = f.attitude_rad
        roll_rate = float(f.euler_rates_rad_s[0])
        pos, vel = f.position_enu, f.velocity_enu
        ground_speed = max(1.0, math.hypot(vel[0], vel[1]))
        course = math.atan2(vel[0], vel[1])

        k = f.waypoint_k
        target = self._target_index(f, k, course, ground_speed)
        wp = track.waypoint(target) + self._aim_offset(target)
        r_e, r_n = wp[0] - pos[0], wp[1] - pos[1]
        err = float(wrap_pi(math.atan2(r_e, r_n) - course))
        los_rate = (r_e * vel[1] - r_n * vel[0]) / max(r_e * r_e + r_n * r_n, 1e4)
        turn_rate = c.k_course * err + c.n_pronav * los_rate
        max_bank = math.radians(c.max_bank_deg)
        if abs(err) > math.radians(c.rollout_lead_deg):
            bank = math.copysign(max_bank, err)
        else:
            bank = math.atan(turn_rate * ground_speed / G_M_S2)
        bank_wanted = self._late_rollout(f.t_s, min(max_bank, max(-max_bank, bank)))
        aileron = c.k_bank * (bank_wanted - roll) - c.k_roll_damp * roll_rate

        alt_wanted = c.altitude_m if c.altitude_m is not None else float(wp[2])
        vs_wanted = min(c.max_vs_m_s, max(-c.max_vs_m_s, c.k_alt * (alt_wanted - pos[2])))
        a_lim = c.max_vertical_accel_m_s2
        accel = min(a_lim, max(-a_lim, c.k_vs * (vs_wanted - vel[2])))
        cos_roll = max(0.35, math.cos(roll))  # past ~70 deg bank, do not pull harder
        extra_g = (1.0 + accel / G_M_S2) / cos_roll - 1.0
        dt = 0.0 if self._t_decided is None else max(0.0, f.t_s - self._t_decided)
        self._t_decided = f.t_s
        self._trim = min(
            c.max_trim, max(-c.max_trim, self._trim + c.k_trim * (alt_wanted - pos[2]) * dt)
        )
        elevator = c.elevator_per_g * extra_g + self._trim
        rudder = c.rudder_per_aileron * aileron
        return np.clip(np.array([aileron, elevator, rudder]), -c.max_stick, c.max_stick)

    def _late_rollout(self, t_s: float, bank: float) -> float:
        """While the wanted bank shrinks, keep the one wanted ``rollout_late_s`` ago."""
        late = self.config.human.rollout_late_s
        hist = self._bank_wanted
        hist.append((t_s, bank))
        while len(hist) > 1 and hist[1][0] <= t_s - late:
            hist.popleft()
        _, old = hist[0]
        if old * bank >= 0 and abs(old) > abs(bank):
            return old
        return bank

    def _aim_offset(self, k: int) -> np.ndarray:
        """Where the pilot thinks waypoint k is, relative to where it is (fixed per waypoint)."""
        if k not in self._aim:
            sigma = self.config.human.aim_error_m
            self._aim = {j: v for j, v in self._aim.items() if j >= k - 1}
            self._aim[k] = np.array([*(sigma * self._rng.standard_normal(2)), 0.0])
        return self._aim[k]

    def _target_index(self, f: Frame, k: int, course: float, ground_speed: float) -> int:
        """Waypoint the pilot is flying to: the current one, or the next once the turn began."""
        track = self._track
        assert track is not None
        if not track.closed and k >= track.n_waypoints - 1:
            return k  # the last waypoint of an open track: nothing to turn for
        if self._turning_for_k == k:
            return k + 1
        if self._lead_for_k != k:
            # Judge the lead for this waypoint once: bigger turns start earlier.
            leg_in = track.waypoint(k) - (track.waypoint(k - 1) if k else track.start_enu)
            leg_out = track.waypoint(k + 1) - track.waypoint(k)
            turn = abs(
                float(
                    wrap_pi(math.atan2(leg_out[0], leg_out[1]) - math.atan2(leg_in[0], leg_in[1]))
                )
            )
            c = self.config
            nominal = max(c.min_lead_s, c.turn_lead_s * turn / math.radians(72.0))
            jitter = 1.0 + c.human.lead_jitter * float(self._rng.standard_normal())
            self._lead_s = nominal * max(0.3, jitter)
            self._lead_for_k = k
        wp = track.waypoint(k)
        along_m = (wp[0] - f.position_enu[0]) * math.sin(course) + (
            wp[1] - f.position_enu[1]
        ) * math.cos(course)
        if along_m / ground_speed < self._lead_s:
            self._turning_for_k = k
            return k + 1
        return k
