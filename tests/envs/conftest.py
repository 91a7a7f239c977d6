"""Environments for the tests: one in-process and one over MAVLink per module, closed after."""

import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent.parent
for p in (TESTS.parent, TESTS):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

import gymnasium as gym  # noqa: E402

import envs  # noqa: E402, F401  (registers bcpilot/Waypoints-v0)


@pytest.fixture(scope="module")
def inprocess_env():
    env = gym.make(envs.ENV_ID, task="task1", aircraft="f16", backend="inprocess")
    yield env
    env.close()


@pytest.fixture(scope="module")
def mavlink_env():
    env = gym.make(envs.ENV_ID, task="task1", aircraft="f16", backend="mavlink")
    yield env
    env.close()
