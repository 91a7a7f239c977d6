"""bcpilot/Waypoints-v0 on both backends: the Gymnasium API, equal observations, resets,
termination, clean shutdown (real JSBSim; the MAVLink backend a real bridge over UDP)."""

import os
import signal
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import envs
from common.errors import ConfigError, LinkError
from envs.spaces import observation_space

pytestmark = pytest.mark.slow

#: A fixed, gentle stick sequence: a slow roll left and right with a little back pressure.
ACTIONS = np.array(
    [[0.3 * np.sin(k / 8.0), 0.04, 0.02 * np.cos(k / 5.0)] for k in range(60)], dtype=np.float32
)


def fly(env, seed: int, actions=ACTIONS):
    obs, info = env.reset(seed=seed)
    out, rewards, infos = [obs], [], [info]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append(obs)
        rewards.append(r)
        infos.append(info)
        assert not (term or trunc)
    return np.array(out), np.array(rewards), infos


@pytest.mark.parametrize("backend", ["inprocess", "mavlink"])
def test_check_env_passes_without_warnings(backend):
    env = gym.make(envs.ENV_ID, task="task1", aircraft="f16", backend=backend)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped)
    finally:
        env.close()


def test_same_seed_and_sticks_give_the_same_observations_on_both_backends(
    inprocess_env, mavlink_env
):
    obs_a, rew_a, info_a = fly(inprocess_env, seed=1234)
    obs_b, rew_b, info_b = fly(mavlink_env, seed=1234)
    assert obs_a.dtype == np.float32 and obs_a.shape == (len(ACTIONS) + 1, 12)
    np.testing.assert_allclose(obs_a, obs_b, rtol=0, atol=1e-6)
    np.testing.assert_allclose(rew_a, rew_b, rtol=0, atol=1e-9)
    assert info_a[-1]["t_s"] == info_b[-1]["t_s"] == pytest.approx(0.1 * len(ACTIONS))
    assert all(observation_space().contains(o) for o in obs_a)
    # another seed starts elsewhere (the evaluation bridge's start perturbation)
    other, _, _ = fly(inprocess_env, seed=1235, actions=ACTIONS[:1])
    assert not np.allclose(other[0], obs_a[0])


def test_mavlink_reset_is_the_bridges_episode_reset_not_a_restart(mavlink_env):
    pid = mavlink_env.unwrapped.bridge_pid
    first, _, _ = fly(mavlink_env, seed=7, actions=ACTIONS[:20])
    again, _, _ = fly(mavlink_env, seed=7, actions=ACTIONS[:20])
    np.testing.assert_array_equal(first, again)
    assert mavlink_env.unwrapped.bridge_pid == pid and os.path.exists(f"/proc/{pid}")


def test_leaving_the_altitude_band_terminates_with_the_penalty(inprocess_env):
    inprocess_env.reset(seed=0)
    dive = np.array([0.0, -1.0, 0.0], np.float32)
    for _ in range(300):
        obs, r, term, trunc, info = inprocess_env.step(dive)
        if term or trunc:
            break
    assert term and not trunc
    assert "altitude band" in info["crash"]
    assert r < -10.0  # the crash penalty (20) dominates one frame's progress
    with pytest.raises(gym.error.ResetNeeded):
        inprocess_env.step(dive)


def test_truncated_at_the_step_limit_and_out_of_range_sticks_are_clipped():
    env = gym.make(envs.ENV_ID, task="task2", aircraft="f16", max_steps=3)
    try:
        env.reset(seed=0)
        results = [env.step(np.array([2.0, 0.0, np.nan])) for _ in range(3)]
        assert [r[3] for r in results] == [False, False, True]
        assert not any(r[2] for r in results)
        info = results[-1][4]
        assert info["actions_replaced"] == 3 and info["waypoint_k"] == 0
    finally:
        env.close()


def test_close_leaves_no_bridge_behind():
    env = gym.make(envs.ENV_ID, backend="mavlink")
    pid = env.unwrapped.bridge_pid
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert os.path.exists(f"/proc/{pid}")
    env.close()
    assert not os.path.exists(f"/proc/{pid}")
    env.close()  # a second close is harmless


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"task": "task9"}, "unknown task 'task9'"),
        ({"backend": "udp"}, "unknown backend 'udp'"),
        ({"aircraft": "b52"}, "b52"),
        ({"reward": {"pass_bonus": 1.0, "bonus": 2.0}}, "unknown key 'bonus'"),
        ({"laps": 0}, "laps"),
    ],
)
def test_bad_arguments_say_what_is_wrong(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        gym.make(envs.ENV_ID, **kwargs)


def test_a_bridge_that_dies_is_a_clear_link_error():
    env = gym.make(envs.ENV_ID, backend="mavlink")
    try:
        env.reset(seed=0)
        os.kill(env.unwrapped.bridge_pid, signal.SIGKILL)
        with pytest.raises(LinkError, match="the bridge exited with code -9"):
            for _ in range(50):  # frames already in flight may still arrive
                env.step(np.zeros(3, np.float32))
    finally:
        env.close()
