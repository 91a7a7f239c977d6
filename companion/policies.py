"""One Policy protocol and the simple policies (STYLE.md item 4).

A policy sees one ``flightmath.pipeline.Frame`` per telemetry frame (10 Hz)
and returns u = [aileron, elevator, rudder] in [-1, 1] (SPEC.md section 2).
The companion never trusts the output: ``companion.safety`` replaces a bad
action by neutral and counts it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from common.errors import CheckpointError, ConfigError
from common.policy_file import load_policy_file
from flightmath.features import N_ACTIONS, N_FEATURES
from flightmath.pipeline import Frame
from flightmath.tracks import Track

NEUTRAL = np.zeros(N_ACTIONS)


@runtime_checkable
class Policy(Protocol):
    """act(frame) -> u. ``reset`` starts an episode on ``track`` with an explicit generator."""

    name: str

    def reset(self, track: Track, *, rng: np.random.Generator) -> None: ...

    def act(self, frame: Frame) -> np.ndarray: ...


class NeutralPolicy:
    """Centred sticks. Also the failsafe."""

    name = "neutral"

    def reset(self, track: Track, *, rng: np.random.Generator) -> None:
        pass

    def act(self, frame: Frame) -> np.ndarray:
        return NEUTRAL.copy()


class BCPolicy:
    """A behaviour-cloned network exported by training, run in plain numpy.

    Refuses a file whose feature spec differs from this runtime's (the error
    names the difference) or whose network does not map 12 -> 3.
    """

    name = "bc"

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.net, self.meta = load_policy_file(self.path)
        if self.net.n_inputs != N_FEATURES or self.net.n_outputs != N_ACTIONS:
            raise CheckpointError(
                f"{self.path}: network maps {self.net.n_inputs} -> {self.net.n_outputs}, "
                f"the companion needs {N_FEATURES} -> {N_ACTIONS}"
            )

    def reset(self, track: Track, *, rng: np.random.Generator) -> None:
        pass

    def act(self, frame: Frame) -> np.ndarray:
        return self.net(frame.x)


def policy_file_for(path: str) -> Path:
    """A policy file, or a training checkpoint MODEL.pt read as the export training wrote
    beside it (MODEL.policy.npz); a checkpoint without one is a clear error."""
    p = Path(path)
    if p.suffix != ".pt":
        return p
    export = p.with_name(p.stem + ".policy.npz")
    if not export.is_file():
        raise CheckpointError(
            f"{p} is a training checkpoint and {export.name} (its numpy export, which the "
            f"companion flies) is not beside it: run `python -m training export {p}`"
        )
    return export


def make_policy(spec: str, *, aircraft: str = "f16", expert_config: str | None = None) -> Policy:
    """``neutral``, ``expert`` or ``bc:PATH`` -> a Policy (ConfigError/CheckpointError otherwise)."""
    if spec == "neutral":
        return NeutralPolicy()
    if spec == "expert":
        from .pilots.expert import ExpertPilot, load_expert_config

        return ExpertPilot(load_expert_config(expert_config or aircraft))
    if spec.startswith("bc:"):
        path = spec[3:]
        if not path:
            raise ConfigError("--pilot bc:PATH needs a policy file path after 'bc:'")
        return BCPolicy(policy_file_for(path))
    raise ConfigError(f"unknown pilot {spec!r}: use expert, neutral or bc:PATH")
