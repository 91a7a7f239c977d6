"""bcpilot's synthetic expert as the Stable-Baselines3 policy ``imitation``'s DAgger asks.

    DummyVecEnv of bcpilot/Waypoints-v0 (in process) -> each sub-environment's current
    ``flightmath.pipeline.Frame`` -> ``companion.policies.make_policy("expert")`` -> sticks

The expert (``companion.pilots.expert.ExpertPilot``) decides from the 12-D state, but it is
a person: it acts on what it saw a reaction time ago and moves a lagging, trembling hand,
so it needs every frame of the episode in order, the frame's time and waypoint count
(not in the observation), and the track. This policy therefore reads the frames from the
environments it is asked about (the same process: a ``DummyVecEnv``) and keeps one pilot
per sub-environment, reset with the track and its own generator when that environment
starts an episode, exactly as the companion's ``--shadow expert`` is fed each frame the
flown policy reaches. ``imitation`` calls it once per step for every sub-environment, on
the observation the environment just returned; a call on any other observation is refused.
"""

from __future__ import annotations

import numpy as np
import torch
from stable_baselines3.common.policies import BasePolicy
from stable_baselines3.common.vec_env import DummyVecEnv

from common.errors import BcpilotError
from companion.policies import Policy, make_policy


class ExpertPolicy(BasePolicy):
    """``predict`` = the expert's sticks for every sub-environment's current frame."""

    def __init__(
        self, venv: DummyVecEnv, *, aircraft: str = "f16", expert_config: str | None = None,
        seed: int,
    ) -> None:  # fmt: skip
        """``venv``: a DummyVecEnv of bcpilot/Waypoints-v0; ``seed``: the pilots' generators
        are seeded with (seed, the episode's bridge seed), so a rerun repeats them."""
        if not isinstance(venv, DummyVecEnv):
            raise BcpilotError(f"the expert reads frames in process: it needs a DummyVecEnv, "
                               f"got {type(venv).__name__}")  # fmt: skip
        super().__init__(venv.observation_space, venv.action_space)
        self.envs = [e.unwrapped for e in venv.envs]
        self.seed = seed
        self.pilots: list[Policy] = [
            make_policy("expert", aircraft=aircraft, expert_config=expert_config) for _ in self.envs
        ]
        self._episodes: list[object | None] = [None] * len(self.envs)

    def predict(self, observation, state=None, episode_start=None, deterministic=False):
        obs = np.asarray(observation)
        if obs.shape != (len(self.envs), *self.observation_space.shape):
            raise BcpilotError(f"expert asked about observations of shape {obs.shape}, the "
                               f"environments give ({len(self.envs)}, 12)")  # fmt: skip
        actions = np.zeros((len(self.envs), *self.action_space.shape), np.float32)
        for i, env in enumerate(self.envs):
            episode = env._episode  # the environment's current episode (envs.waypoints)
            if episode is None or episode.frame is None:
                raise BcpilotError(f"environment {i} has no frame yet: reset it first")
            if not np.array_equal(obs[i], episode.observation):
                raise BcpilotError(f"environment {i}: the expert was asked about an "
                                   "observation that is not the environment's current one")  # fmt: skip
            if self._episodes[i] is not episode:  # a new episode: a fresh pilot state
                rng = np.random.default_rng([self.seed, episode.seed])
                self.pilots[i].reset(env.track, rng=rng)
                self._episodes[i] = episode
            actions[i] = self.pilots[i].act(episode.frame)
        return actions, state

    def _predict(self, observation: torch.Tensor, deterministic: bool = False) -> torch.Tensor:
        raise NotImplementedError("ExpertPolicy acts through predict() on numpy observations")
