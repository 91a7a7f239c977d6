"""A Stable-Baselines3 MLP policy's deterministic action as bcpilot's policy file.

``imitation``'s BC and DAgger learn an SB3 ``ActorCriticPolicy`` (by default imitation's
``FeedForward32Policy``): a flatten feature extractor, an MLP ``policy_net`` (32, 32, tanh)
and a linear ``action_net`` giving the mean of a diagonal Gaussian. Its deterministic
action, ``policy.predict(obs, deterministic=True)``, is that mean clipped to the action
space, [-1, 1]:

    u = clip(W2 tanh(W1 tanh(W0 x + b0) + b1) + b2, -1, 1)

which is ``flightmath.mlp.NumpyMLP`` with activation ``tanh``, output ``clip``, mean 0,
std 1 (SB3 does not standardise a Box observation). Inputs are clipped to the observation
space first (``input_range``), as ``bcpilot/Waypoints-v0`` clips what the policy saw while
it learned. The value head and the Gaussian's std are not part of the flown policy.
Anything else (another extractor, activation, distribution, squashing) is refused with
a message naming it, rather than exported wrongly.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.torch_layers import FlattenExtractor
from torch import nn

from common.errors import CheckpointError
from common.policy_file import save_policy_file
from envs.spaces import action_space, observation_space
from flightmath.features import feature_spec

_ACTIVATIONS = {nn.Tanh: "tanh", nn.ReLU: "relu"}


def policy_layers(policy: ActorCriticPolicy) -> tuple[list[np.ndarray], list[np.ndarray], str]:
    """(weights, biases, activation) of the deterministic action path; CheckpointError
    for a policy that is not a plain MLP with a diagonal Gaussian head."""
    name = type(policy).__name__
    if not isinstance(policy, ActorCriticPolicy):
        raise CheckpointError(f"{name} is not a stable-baselines3 ActorCriticPolicy")
    if type(policy.pi_features_extractor) is not FlattenExtractor:
        raise CheckpointError(f"{name}: feature extractor "
                              f"{type(policy.pi_features_extractor).__name__} is not FlattenExtractor")  # fmt: skip
    if not isinstance(policy.action_dist, DiagGaussianDistribution) or policy.squash_output:
        raise CheckpointError(f"{name}: action distribution {type(policy.action_dist).__name__} "
                              f"(squash_output={policy.squash_output}); only an unsquashed "
                              "diagonal Gaussian exports as a clipped mean")  # fmt: skip
    layers = list(policy.mlp_extractor.policy_net)
    linear, acts = layers[0::2], [type(a) for a in layers[1::2]]
    if (
        len(linear) != len(acts)
        or not all(isinstance(m, nn.Linear) for m in linear)
        or len(set(acts)) > 1
        or any(a not in _ACTIVATIONS for a in acts)
    ):
        raise CheckpointError(f"{name}: policy_net {layers} is not Linear, activation, Linear, "
                              f"activation, ... with one of {sorted(_ACTIVATIONS.values())}")  # fmt: skip
    weights = [m.weight.detach().double().cpu().numpy() for m in linear]
    biases = [m.bias.detach().double().cpu().numpy() for m in linear]
    head = policy.action_net
    weights.append(head.weight.detach().double().cpu().numpy())
    biases.append(head.bias.detach().double().cpu().numpy())
    return weights, biases, _ACTIVATIONS[acts[0]] if acts else "tanh"


def export_policy(policy: ActorCriticPolicy, out: str | Path, *, meta: dict) -> Path:
    """Write ``policy``'s deterministic action as a bcpilot policy file (atomically)."""
    obs, act = observation_space(), action_space()
    if policy.observation_space.shape != obs.shape or policy.action_space.shape != act.shape:
        raise CheckpointError(f"policy maps {policy.observation_space.shape} -> "
                              f"{policy.action_space.shape}, bcpilot flies {obs.shape} -> {act.shape}")  # fmt: skip
    low, high = policy.action_space.low, policy.action_space.high
    if not (np.all(low == -1.0) and np.all(high == 1.0)):
        raise CheckpointError(f"policy's action space is [{low}, {high}], not [-1, 1]: its "
                              "clipped mean is not bcpilot's clipped output")  # fmt: skip
    weights, biases, activation = policy_layers(policy)
    n = obs.shape[0]
    return save_policy_file(
        out,
        weights=weights,
        biases=biases,
        activation=activation,
        output="clip",
        input_mean=np.zeros(n),
        input_std=np.ones(n),
        input_range=(
            policy.observation_space.low.astype(float),
            policy.observation_space.high.astype(float),
        ),  # fmt: skip
        meta={"feature_spec": feature_spec(), **meta},
    )
