"""Gymnasium environments of bcpilot (docs/gym.md).

Importing this package registers ``bcpilot/Waypoints-v0``::

    import gymnasium as gym
    import envs  # noqa: F401  (registers the environment)

    env = gym.make("bcpilot/Waypoints-v0", task="task1", aircraft="f16", backend="inprocess")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

or, without the import, ``gym.make("envs:bcpilot/Waypoints-v0", ...)`` (Gymnasium imports
the module named before the colon). Gymnasium 1.x no longer loads environments from
package entry points, so one of the two is needed.

The package sits above ``sim_bridge`` and ``companion``: it composes the vehicle's parts
in process or starts the bridge as a process, and flies it with the companion's link code.
``envs.spaces`` and ``envs.reward`` import neither (training uses them).
"""

from __future__ import annotations

import gymnasium as gym

ENV_ID = "bcpilot/Waypoints-v0"

if ENV_ID not in gym.registry:
    gym.register(id=ENV_ID, entry_point="envs.waypoints:WaypointsEnv")

__all__ = ["ENV_ID"]
