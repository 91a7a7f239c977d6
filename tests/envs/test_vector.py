"""bcpilot/Waypoints-v0 in Gymnasium's AsyncVectorEnv (worker processes), both backends."""

import os
import time

import gymnasium as gym
import numpy as np
import pytest

import envs

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("backend", ["inprocess", "mavlink"])
def test_async_vector_env_steps_and_closes_cleanly(backend):
    vec = gym.vector.AsyncVectorEnv(
        [lambda: gym.make(envs.ENV_ID, task="task1", backend=backend) for _ in range(2)]
    )
    try:
        obs, info = vec.reset(seed=[5, 5])
        assert obs.shape == (2, 12) and obs.dtype == np.float32
        np.testing.assert_array_equal(obs[0], obs[1])  # the same seed in both workers
        sticks = np.array([[0.2, 0.05, 0.0], [-0.2, 0.05, 0.0]], np.float32)
        for _ in range(5):
            obs, reward, terminated, truncated, info = vec.step(sticks)
        assert reward.shape == (2,) and not terminated.any() and not truncated.any()
        assert obs[0, 1] > 0 > obs[1, 1]  # rolled right / left: roll_n
        np.testing.assert_allclose(info["t_s"], [0.5, 0.5])
        pids = vec.get_attr("bridge_pid")
    finally:
        vec.close()
    if backend == "mavlink":
        assert all(isinstance(p, int) for p in pids)
        deadline = time.monotonic() + 10.0  # the workers' bridges are gone with them
        while any(os.path.exists(f"/proc/{p}") for p in pids) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not any(os.path.exists(f"/proc/{p}") for p in pids)
