"""The policy network (SPEC.md section 5): an MLP 12 -> 20 x 4 -> 3, tanh, Xavier.

``ModelArgs`` fully describes the network, so a checkpoint rebuilds it without
any training code. ``PolicyNet.forward`` is the deployed policy: standardise the
input with the stored statistics, run the layers, bound the output
(``output``: clip to [-1, 1], tanh, or linear). With ``clip_inputs`` each input is first clipped to the range of
the training split (also stored). ``raw`` is the network before
the output bound, which is what the loss sees for ``clip`` (a clipped output
has no gradient outside [-1, 1]).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import nn

from flightmath.features import N_ACTIONS, N_FEATURES


@dataclass(frozen=True)
class ModelArgs:
    n_inputs: int = N_FEATURES
    """State size (eq. 11)."""
    hidden: tuple[int, ...] = (20, 20, 20, 20)
    """Hidden layer widths."""
    n_outputs: int = N_ACTIONS
    """Action size: aileron, elevator, rudder."""
    activation: str = "tanh"
    """Hidden activation: tanh or relu."""
    output: str = "clip"
    """Output bound: clip, tanh or linear."""
    clip_inputs: bool = False
    """Clip each input to the range of the training split before the network (buffers
    ``input_low`` / ``input_high``): a state beyond anything demonstrated is read as the
    nearest demonstrated value instead of being extrapolated."""

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ModelArgs:
        return cls(**{**d, "hidden": tuple(d["hidden"])})

    @property
    def sizes(self) -> list[int]:
        return [self.n_inputs, *self.hidden, self.n_outputs]


_ACT = {"tanh": torch.tanh, "relu": torch.relu}
_OUT = {"clip": lambda z: z.clamp(-1.0, 1.0), "tanh": torch.tanh, "linear": lambda z: z}


class PolicyNet(nn.Module):
    """x (N, 12) -> u (N, 3). Normalisation statistics are buffers (saved with it)."""

    def __init__(self, args: ModelArgs) -> None:
        super().__init__()
        if args.activation not in _ACT:
            raise ValueError(f"unknown activation {args.activation!r}; known: {sorted(_ACT)}")
        if args.output not in _OUT:
            raise ValueError(f"unknown output bound {args.output!r}; known: {sorted(_OUT)}")
        self.args = args
        sizes = args.sizes
        self.layers = nn.ModuleList(
            nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:], strict=False)
        )
        self.register_buffer("input_mean", torch.zeros(args.n_inputs))
        self.register_buffer("input_std", torch.ones(args.n_inputs))
        if args.clip_inputs:
            self.register_buffer("input_low", torch.full((args.n_inputs,), -torch.inf))
            self.register_buffer("input_high", torch.full((args.n_inputs,), torch.inf))
        self._act = _ACT[args.activation]
        self._out = _OUT[args.output]

    def init_weights(self, *, kind: str, gain: float, generator: torch.Generator) -> None:
        """Xavier weights, zero biases (the paper's "Xavier initialization")."""
        init = {"xavier_uniform": nn.init.xavier_uniform_, "xavier_normal": nn.init.xavier_normal_}
        if kind not in init:
            raise ValueError(f"unknown init {kind!r}; known: {sorted(init)}")
        with torch.no_grad():
            for layer in self.layers:
                init[kind](layer.weight, gain=gain, generator=generator)
                layer.bias.zero_()

    def set_normalisation(self, mean: np.ndarray, std: np.ndarray) -> None:
        """Store input statistics; a zero std leaves that feature unscaled."""
        std = np.where(np.asarray(std) > 0, std, 1.0)
        self.input_mean.copy_(torch.as_tensor(mean, dtype=self.input_mean.dtype))
        self.input_std.copy_(torch.as_tensor(std, dtype=self.input_std.dtype))

    def set_input_range(self, low: np.ndarray, high: np.ndarray) -> None:
        """The training split's per-feature range (only with ``clip_inputs``)."""
        if not self.args.clip_inputs:
            raise ValueError("set_input_range needs a model built with clip_inputs=True")
        self.input_low.copy_(torch.as_tensor(low, dtype=self.input_low.dtype))
        self.input_high.copy_(torch.as_tensor(high, dtype=self.input_high.dtype))

    def clip(self, x: torch.Tensor) -> torch.Tensor:
        """x clipped to the training range (identity without ``clip_inputs``)."""
        if not self.args.clip_inputs:
            return x
        return torch.minimum(torch.maximum(x, self.input_low), self.input_high)

    def standardise(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.input_mean) / self.input_std

    def raw_from_standardised(self, z: torch.Tensor) -> torch.Tensor:
        """Network output before the bound, from standardised input (N, 12) -> (N, 3)."""
        h = z
        for layer in self.layers[:-1]:
            h = self._act(layer(h))
        return self.layers[-1](h)

    def bound(self, y: torch.Tensor) -> torch.Tensor:
        return self._out(y)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """The deployed policy: u = bound(net((clip(x) - mean) / std))."""
        return self.bound(self.raw_from_standardised(self.standardise(self.clip(x))))

    def numpy_layers(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Weights (out, in) and biases as float64 arrays, layer order."""
        ws = [layer.weight.detach().double().cpu().numpy().copy() for layer in self.layers]
        bs = [layer.bias.detach().double().cpu().numpy().copy() for layer in self.layers]
        return ws, bs
