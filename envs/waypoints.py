"""``bcpilot/Waypoints-v0``: fly a JSBSim fighter along a waypoint track (docs/gym.md).

    action (3 sticks) -> sanitise -> PWM -> backend (one 0.1 s lockstep frame) ->
    LOCAL_POSITION_NED, ATTITUDE -> StatePipeline -> observation (the paper's 12-D state),
    WaypointReward -> reward; crash / altitude band -> terminated; track end / step limit -> truncated

Observation and action: ``envs.spaces`` (the table of every observation component).
Reward, termination: ``envs.reward``. Backends: ``"inprocess"`` (``envs.inprocess``:
the bridge's frame composed in this process, fast) and ``"mavlink"`` (``envs.mavlink``:
a real lockstep bridge process over loopback UDP, the companion's link code). The same
seed and stick sequence give the same observations on both.

Episode seeds: ``reset(seed=s)`` flies the bridge's episode seed ``s % 2**24`` (the seed of
``python -m sim_bridge --seed`` and of evaluation runs; MAV_CMD_USER_1 carries it as a
float32); ``reset()`` draws the next one from the environment's ``np_random``. With the
default bridge config (``configs/bridge/eval.yaml``) seeds differ by the evaluation's
start perturbation.

``info``: ``seed``, ``t_s`` (vehicle time, s), ``waypoint_k`` (waypoints passed),
``waypoint_index`` (index of the current waypoint in the track), ``passing_distances_m``
(the minimum distance of every pass so far, m: eq. 12's terms), ``altitude_m`` (the
pipeline's estimate, m MSL), ``crash`` (why the episode was terminated, else None),
``reward_progress_km`` and ``actions_clipped`` / ``actions_replaced`` (the companion's
sanitiser: out-of-range sticks are clipped, non-finite ones replaced by neutral).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from common.config import from_dict
from common.errors import ConfigError
from common.plane_modes import MODE_MANUAL
from common.tasks import EVAL_BRIDGE_CONFIG
from common.trackfile import load_track
from companion.config import load_companion_config
from companion.safety import ActionCounters, action_to_pwm, sanitize_action
from flightmath.pipeline import Frame, StatePipeline
from sim_bridge.aircraft import load_aircraft

from .backend import Backend, Telemetry, bridge_config_data, load_bridge_config
from .reward import RewardConfig, WaypointReward, departure
from .spaces import action_space, observation_space, to_observation
from .tasks import REPO, repo_path, track_file

BACKENDS = ("inprocess", "mavlink")
#: Episode seeds the bridge's reset command carries exactly (a float32 param).
SEED_MODULUS = 2**24
DEFAULT_MAX_STEPS = 10_000


class WaypointsEnv(gym.Env):
    """A fighter on a waypoint track, flown by three sticks at 10 Hz (module docstring)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        task: str = "task1",
        aircraft: str = "f16",
        backend: str = "inprocess",
        *,
        bridge_config: str | None = EVAL_BRIDGE_CONFIG,
        laps: int = 1,
        max_steps: int | None = DEFAULT_MAX_STEPS,
        reward: RewardConfig | dict | None = None,
        render_mode: str | None = None,
    ) -> None:
        """``task``: task1..3 or a track file; ``aircraft``: a configs/aircraft name or file;
        ``bridge_config``: a configs/bridge file (None: the bridge's defaults, every seed the
        same start); ``laps``: laps of a closed track before truncation (an open track ends
        at its last waypoint); ``max_steps``: truncation after this many steps (None: none);
        ``reward``: ``RewardConfig`` or a mapping of its fields."""
        if backend not in BACKENDS:
            raise ConfigError(f"unknown backend {backend!r}: use one of {list(BACKENDS)}")
        if render_mode is not None:
            raise ConfigError(f"render_mode {render_mode!r}: this environment does not render")
        if not (isinstance(laps, int) and laps >= 1):
            raise ConfigError(f"laps must be an integer >= 1, got {laps!r}")
        if max_steps is not None and not (isinstance(max_steps, int) and max_steps >= 1):
            raise ConfigError(f"max_steps must be an integer >= 1 or None, got {max_steps!r}")
        if isinstance(reward, dict):
            reward = from_dict(RewardConfig, reward, source="reward")
        self.render_mode = None
        self.task, self.aircraft, self.backend_name = task, aircraft, backend
        self.track_file = track_file(task)
        self.track, origin = load_track(self.track_file)
        bridge_file = repo_path(bridge_config)
        cfg = load_bridge_config(bridge_file)  # both backends: validated, file and key named
        if cfg.initial_mode != MODE_MANUAL:
            raise ConfigError(f"{bridge_file}: initial_mode {cfg.initial_mode}: the environment "
                              "flies the vehicle in MANUAL (0) only")  # fmt: skip
        self.laps, self.max_steps = laps, max_steps
        self.reward_config = reward or RewardConfig()
        self.estimator = load_companion_config(None).estimator  # the companion's filter
        self.observation_space = observation_space()
        self.action_space = action_space()
        aircraft_cfg = load_aircraft(aircraft)  # fails here, before a bridge starts
        self.backend: Backend
        if backend == "inprocess":
            from .inprocess import InProcessBackend

            self.backend = InProcessBackend(cfg, aircraft_cfg, self.track, origin)
        else:
            from .mavlink import MavlinkBackend

            self.backend = MavlinkBackend(
                aircraft=str(Path(aircraft).resolve()) if Path(aircraft).is_file() else aircraft,
                track_file=self.track_file.resolve(),
                bridge_config=bridge_config_data(bridge_file), period_s=cfg.control_period_s,
                cwd=REPO,
            )  # fmt: skip
        self._episode: _Episode | None = None

    @property
    def bridge_pid(self) -> int | None:
        """The MAVLink backend's bridge process id (None in process)."""
        return getattr(self.backend, "pid", None)

    # -- the API --------------------------------------------------------------
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        if options:
            raise ConfigError(f"reset options {sorted(options)}: this environment takes none")
        episode_seed = (
            int(seed) % SEED_MODULUS
            if seed is not None
            else int(self.np_random.integers(SEED_MODULUS))
        )
        ep = _Episode(self, episode_seed)
        self._episode = ep
        frame = ep.feed(self.backend.reset(episode_seed))
        if frame is None:
            raise ConfigError(f"episode seed {episode_seed}: the vehicle's first frame has no "
                              "state (non-finite telemetry at the start)")  # fmt: skip
        ep.reward.start(frame.position_enu, frame.waypoint_k)
        return ep.observation.copy(), ep.info(None, 0.0)

    def step(self, action) -> tuple[np.ndarray, float, bool, bool, dict]:
        ep = self._episode
        if ep is None or ep.over:
            raise gym.error.ResetNeeded("call reset() before step() (and after an episode ends)")
        u, _why = sanitize_action(action, ep.actions)
        tel = self.backend.step(action_to_pwm(u))
        ep.steps += 1
        frame = ep.feed(tel)
        crash = tel.crashed or (
            departure(frame.position_enu[2], self.track) if frame is not None else None
        )
        if frame is None and crash is None:
            crash = "no state: non-finite telemetry"
        terms = ep.reward.step(
            frame.position_enu if frame is not None else np.full(3, np.nan),
            frame.waypoint_k if frame is not None else ep.waypoint_k,
            ended=crash is not None,
        )
        terminated = crash is not None
        truncated = not terminated and (
            ep.track_done() or (self.max_steps is not None and ep.steps >= self.max_steps)
        )
        ep.over = terminated or truncated
        return (
            ep.observation.copy(),
            terms.reward,
            terminated,
            truncated,
            ep.info(crash, terms.progress_km),
        )

    def close(self) -> None:
        backend = getattr(self, "backend", None)
        if backend is not None:
            backend.close()
        super().close()


class _Episode:
    """One episode's pipeline, reward, counters and the last frame."""

    def __init__(self, env: WaypointsEnv, seed: int) -> None:
        self.env, self.seed = env, seed
        self.pipeline = StatePipeline(env.track, env.estimator)
        self.reward = WaypointReward(env.track, env.reward_config)
        self.actions = ActionCounters()
        self.passes: list[float] = []
        self.steps = 0
        self.over = False
        self.frame: Frame | None = None
        self.observation = np.zeros(12, np.float32)

    @property
    def waypoint_k(self) -> int:
        return self.pipeline.sequencer.k

    def feed(self, tel: Telemetry) -> Frame | None:
        """The frame's telemetry into the pipeline, as the companion feeds it."""
        self.pipeline.on_local_position_ned(tel.time_boot_ms, *tel.local_position_ned)
        frame = self.pipeline.on_attitude_ms(tel.time_boot_ms, *tel.attitude)
        if frame is not None:
            self.frame = frame
            self.observation = to_observation(frame.x)
            if frame.passed is not None:
                self.passes.append(float(frame.passed.min_distance_m))
        return frame

    def track_done(self) -> bool:
        seq = self.pipeline.sequencer
        if self.env.track.closed:
            return seq.k >= self.env.laps * self.env.track.n_waypoints
        return seq.finished

    def info(self, crash: str | None, progress_km: float) -> dict:
        f = self.frame
        return {
            "seed": self.seed,
            "t_s": f.t_s if f is not None else math.nan,
            "waypoint_k": self.waypoint_k,
            "waypoint_index": self.waypoint_k % self.env.track.n_waypoints,
            "passing_distances_m": list(self.passes),
            "altitude_m": float(f.position_enu[2]) if f is not None else math.nan,
            "crash": crash,
            "reward_progress_km": progress_km,
            "actions_clipped": self.actions.clipped,
            "actions_replaced": self.actions.replaced,
        }
