"""The synthetic, human-like expert pilot (SPEC.md sections 4 and 8).

It stands in for the paper's human demonstrations, so it must fly like a
person rather than a perfect controller -- and, like the paper's human, what
it does must be learnable by a memoryless policy from the 12-D state x_t
(eq. 11). So the pilot *decides from x_t only* (``companion.pilots.perception``:
roll, pitch, their rates, and the bearing / elevation of waypoints i and i+1
off the horizon, with the distance to i), and is human in how it acts on it:

- it acts on what it saw a reaction delay ago (0.2-0.3 s, drawn per decision);
- its hand moves the stick with a first-order lag and a zero-mean tremor;
- it turns by rolling in hard towards a bank set by the bearing of the
  waypoint (a big, deliberate aileron input), neutralising as the bank
  builds, pulling as the bank builds (roll-then-pull), and rolling out as the
  bearing comes round; the reaction delay makes it overshoot and correct;
- it starts the turn for waypoint i+1 before reaching i: its aim slides from i
  to i+1 as i comes close, over a distance it judges afresh at each waypoint
  (with jitter); a bigger turn ahead therefore starts harder;
- it holds the waypoints' altitude by putting the nose at a pitch attitude
  on the horizon, raised or lowered by the elevation of the waypoint (it aims
  at the waypoint in 3-D; no hidden trim integrator).

The control law (the pilot's rule of thumb, all inputs from x_t):

    aim        w = exp(-||Delta'_i|| / lead): bearing = (1-w) bearing_i + w bearing_i+1
               (and the same for the elevation); lead judged per waypoint, with jitter
    bank       phi* = max_bank tanh(bearing / bank_bearing)
    aileron    da = k_bank (phi* - phi) - k_roll_damp phi_dot
    pitch      theta* = pitch_trim + clip(pitch_per_elevation elevation, +-max_pitch_offset)
    elevator   de = pull_per_g (1/cos(phi) - 1) + k_pitch (theta* - theta) - k_pitch_damp theta_dot
    rudder     dr = rudder_per_aileron da

What it answers (``output``, for shadow labels; docs/likeness.md): ``act``, the stick
its hand puts in (all of the above; the default, and what it flies), ``no-tremor``, the
same path without the tremor (the action it would have taken, delay and lag included:
what can be learnt; the tremor is still drawn, so the other draws are those of ``act``
and the answer is ``act``'s minus the tremor), or ``decision``, the noise-free stick it
wants for the frame itself (no delay, hand or tremor).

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
from flightmath.hand import lag_alpha
from flightmath.pipeline import Frame
from flightmath.tracks import Track

from .perception import Perceived, perceive

#: configs/companion, next to this package.
CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs" / "companion"


@dataclass(frozen=True)
class HumanConfig:
    """How the pilot is human: delay, hand and judgement."""

    reaction_delay_s: tuple[float, float] = (0.2, 0.3)
    """Range of the perception-to-action delay, s (drawn uniformly per decision)."""
    hand_lag_s: float = 0.05
    """Time constant of the hand moving the stick towards the wanted value, s."""
    tremor: tuple[float, float, float] = (0.06, 0.03, 0.005)
    """Standard deviation of the zero-mean stick tremor per axis (aileron, elevator,
    rudder), stick units."""
    tremor_tau_s: float = 0.0
    """Correlation time of the tremor (Ornstein-Uhlenbeck), s; 0 = independent per frame."""
    lead_jitter: float = 0.15
    """Spread of the turn lead the pilot judges at each waypoint: lead * exp(jitter * N(0, 1))
    (some turns start early and cut the corner, some late and overshoot)."""

    def __post_init__(self) -> None:
        lo, hi = self.reaction_delay_s
        if not 0.0 <= lo <= hi <= 2.0:
            raise ValueError(f"reaction_delay_s must satisfy 0 <= lo <= hi <= 2, got {lo}, {hi}")
        if self.hand_lag_s < 0 or self.tremor_tau_s < 0:
            raise ValueError("hand_lag_s and tremor_tau_s must be >= 0")
        if any(s < 0 for s in self.tremor) or not 0 <= self.lead_jitter <= 2:
            raise ValueError("tremor must be >= 0 and lead_jitter in [0, 2]")


@dataclass(frozen=True)
class ExpertConfig:
    """The expert's "practice" on one aircraft: its gains and limits."""

    aircraft: str
    """Aircraft these gains were practised on (informational)."""
    human: HumanConfig = field(default_factory=HumanConfig)
    """Reaction delay, hand lag, tremor, judgement of the turn lead."""
    max_bank_deg: float = 60.0
    """Largest bank the pilot uses in a turn, degrees."""
    bank_bearing_deg: float = 10.0
    """Bearing scale of the wanted bank: phi* = max_bank tanh(bearing / this), degrees."""
    k_bank: float = 1.0
    """Aileron per rad of bank error (stick units / rad)."""
    k_roll_damp: float = 0.32
    """Aileron against the roll rate (stick units per rad/s)."""
    pull_per_g: float = 0.08
    """Elevator the pilot adds per g of the load factor a level turn needs (stick units / g)."""
    pitch_trim_deg: float = 0.0
    """Pitch attitude the pilot holds for level flight, degrees."""
    pitch_per_elevation: float = 3.0
    """Pitch wanted per rad of elevation of the waypoint above the horizon (aim at it)."""
    max_pitch_offset_deg: float = 5.0
    """Largest pitch the pilot adds or takes off to regain the waypoint's altitude, degrees."""
    k_pitch: float = 2.0
    """Elevator per rad of pitch error (stick units / rad)."""
    k_pitch_damp: float = 0.5
    """Elevator against the pitch rate (stick units per rad/s)."""
    rudder_per_aileron: float = 0.0
    """Rudder mixed with aileron for coordination (stick units per unit aileron)."""
    turn_lead_m: float = 280.0
    """Distance scale over which the pilot's aim moves from waypoint i to i+1: the aim is
    the bearing of i and of i+1 weighted exp(-||Delta'_i|| / lead) (e^-1 at lead), m."""
    max_stick: float = 1.0
    """Largest stick deflection the pilot uses, stick units."""

    def __post_init__(self) -> None:
        if not 5.0 <= self.max_bank_deg <= 85.0:
            raise ValueError(f"max_bank_deg must be in [5, 85], got {self.max_bank_deg}")
        if not 0.0 < self.max_stick <= 1.0:
            raise ValueError(f"max_stick must be in (0, 1], got {self.max_stick}")
        for name in ("bank_bearing_deg", "k_bank", "k_pitch"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("k_roll_damp", "k_pitch_damp", "pull_per_g", "pitch_per_elevation",
                     "max_pitch_offset_deg", "turn_lead_m"):  # fmt: skip
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")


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
    #: What ``act`` answers (module docstring).
    OUTPUTS = ("act", "no-tremor", "decision")

    def __init__(self, config: ExpertConfig, *, output: str = "act") -> None:
        if output not in self.OUTPUTS:
            raise ValueError(f"output must be one of {self.OUTPUTS}, got {output!r}")
        self.config = config
        self.output = output
        if output != "act":
            self.name = f"expert:{output}"
        self._track: Track | None = None
        self._rng = np.random.default_rng(0)
        # Enough frames for the longest delay at 10 Hz telemetry, with margin.
        self._seen: deque[Frame] = deque(maxlen=int(config.human.reaction_delay_s[1] / 0.1) + 4)
        self._stick = np.zeros(3)
        self._tremor = np.zeros(3)
        self._t_last: float | None = None
        self._lead_for_k = -1
        self._lead_scale = 1.0

    def reset(self, track: Track, *, rng: np.random.Generator) -> None:
        self._track = track
        self._rng = rng
        self._seen.clear()
        self._stick = np.zeros(3)
        self._tremor = np.zeros(3)
        self._t_last = None
        self._lead_for_k = -1
        self._lead_scale = 1.0

    # -- the loop: perceive (delayed), decide, move the hand -------------------
    def act(self, frame: Frame) -> np.ndarray:
        if self._track is None:
            raise RuntimeError("ExpertPilot.act before reset(track, rng=...)")
        self._seen.append(frame)
        h = self.config.human
        delay_s = self._rng.uniform(*h.reaction_delay_s)
        if self.output == "decision":
            return self.decide(frame)
        perceived = min(self._seen, key=lambda f: abs(f.t_s - (frame.t_s - delay_s)))
        wanted = self.decide(perceived)
        dt = 0.1 if self._t_last is None else max(0.0, frame.t_s - self._t_last)
        self._t_last = frame.t_s
        self._stick = self._stick + lag_alpha(dt, h.hand_lag_s) * (wanted - self._stick)
        sigma = np.asarray(h.tremor)
        if h.tremor_tau_s == 0:
            self._tremor = sigma * self._rng.normal(size=3)
        else:  # Ornstein-Uhlenbeck with stationary std sigma
            rho = math.exp(-dt / h.tremor_tau_s)
            noise = self._rng.normal(size=3)
            self._tremor = rho * self._tremor + sigma * math.sqrt(1 - rho * rho) * noise
        if self.output == "no-tremor":
            return np.clip(self._stick, -1.0, 1.0)
        return np.clip(self._stick + self._tremor, -1.0, 1.0)

    def decide(self, f: Frame) -> np.ndarray:
        """The stick the pilot wants for what it perceives (no delay, hand or tremor)."""
        c = self.config
        s = perceive(f.x)
        w = self._next_weight(f.waypoint_k, s)
        bearing = (1.0 - w) * s.bearing_i_rad + w * s.bearing_next_rad
        elevation = (1.0 - w) * s.elevation_i_rad + w * s.elevation_next_rad
        max_bank = math.radians(c.max_bank_deg)
        bank_wanted = max_bank * math.tanh(bearing / math.radians(c.bank_bearing_deg))
        aileron = c.k_bank * (bank_wanted - s.roll_rad) - c.k_roll_damp * s.roll_rate_rad_s

        offset = math.radians(c.max_pitch_offset_deg)
        pitch_wanted = math.radians(c.pitch_trim_deg) + min(
            offset, max(-offset, c.pitch_per_elevation * elevation)
        )
        cos_roll = max(0.35, math.cos(s.roll_rad))  # past ~70 deg bank, do not pull harder
        elevator = (
            c.pull_per_g * (1.0 / cos_roll - 1.0)
            + c.k_pitch * (pitch_wanted - s.pitch_rad)
            - c.k_pitch_damp * s.pitch_rate_rad_s
        )
        rudder = c.rudder_per_aileron * aileron
        return np.clip(np.array([aileron, elevator, rudder]), -c.max_stick, c.max_stick)

    def _next_weight(self, k: int, s: Perceived) -> float:
        """How far the pilot's aim has moved from waypoint i to i+1: exp(-dist_i / lead),
        lead judged once per waypoint (with jitter). Continuous across a waypoint pass:
        just before it the aim is (almost) i+1, just after it i+1 is the current one."""
        track = self._track
        assert track is not None
        if not track.closed and k >= track.n_waypoints - 1:
            return 0.0  # the last waypoint of an open track: nothing to turn for
        if self._lead_for_k != k:  # judge this waypoint's lead once
            eps = float(self._rng.standard_normal())
            self._lead_scale = math.exp(self.config.human.lead_jitter * eps)  # log-normal
            self._lead_for_k = k
        lead_m = max(1.0, self._lead_scale * self.config.turn_lead_m)
        return math.exp(-s.dist_i_n * track.leg_m / lead_m)
