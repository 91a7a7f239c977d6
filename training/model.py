"""The policy network (SPEC.md section 5): an MLP 12 -> 20 x 4 -> 3, tanh, Xavier.

``ModelArgs`` fully describes the network, so a checkpoint rebuilds it without
any training code. ``PolicyNet.forward`` is the deployed policy: standardise the
input with the stored statistics, run the layers, bound the output
(``output``: clip to [-1, 1], tanh, or linear). With ``clip_inputs`` each input is first clipped to the range of
the training split (also stored). ``raw`` is the network before
the output bound, which is what the loss sees for ``clip`` (a clipped output
has no gradient outside [-1, 1]).

With ``members`` > 1 the policy is an ensemble: that many networks of the same
shape, initialised one after another from the training generator, trained on the
same split (so they share the normalisation statistics and the input range) with
their own batch order and input noise, and averaged after each one's output
bound. ``raw_from_standardised`` then returns (members, N, 3).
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
    members: int = 1
    """Networks in the ensemble, averaged at inference (1: a single network, the paper)."""

    def __post_init__(self) -> None:
        if self.members < 1:
            raise ValueError(f"members must be >= 1, got {self.members}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["hidden"] = list(self.hidden)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> ModelArgs:
        return cls(**{"members": 1, **d, "hidden": tuple(d["hidden"])})

    @property
    def sizes(self) -> list[int]:
        return [self.n_inputs, *self.hidden, self.n_outputs]


_ACT = {"tanh": torch.tanh, "relu": torch.relu}
_OUT = {"clip": lambda z: z.clamp(-1.0, 1.0), "tanh": torch.tanh, "linear": lambda z: z}


class PolicyNet(nn.Module):
    """x (N, 12) -> u (N, 3). Normalisation statistics are buffers (saved with it).

    One network keeps its layers in ``layers`` (state_dict keys ``layers.i.*``); an
    ensemble keeps member m's in ``members[m]`` (``members.m.i.*``).
    ``member_layers`` lists them either way.
    """

    def __init__(self, args: ModelArgs) -> None:
        super().__init__()
        if args.activation not in _ACT:
            raise ValueError(f"unknown activation {args.activation!r}; known: {sorted(_ACT)}")
        if args.output not in _OUT:
            raise ValueError(f"unknown output bound {args.output!r}; known: {sorted(_OUT)}")
        self.args = args
        sizes = args.sizes

        def stack() -> nn.ModuleList:
            return nn.ModuleList(
                nn.Linear(a, b) for a, b in zip(sizes[:-1], sizes[1:], strict=False)
            )

        if args.members == 1:
            self.layers = stack()
        else:
            self.members = nn.ModuleList(stack() for _ in range(args.members))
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
            for layers in self.member_layers:
                for layer in layers:
                    init[kind](layer.weight, gain=gain, generator=generator)
                    layer.bias.zero_()

    @property
    def member_layers(self) -> list[nn.ModuleList]:
        """Each member's linear layers (one entry for a single network)."""
        return [self.layers] if self.args.members == 1 else list(self.members)

    @property
    def n_layers(self) -> int:
        """Linear layers per member."""
        return len(self.args.sizes) - 1

    def set_normalisation(self, mean: np.ndarray, std: np.ndarray) -> None:
        """Store input statistics; a zero std leaves that feature unscaled."""
        std = np.where(np.asarray(std) > 0, std, 1.0)
        self.input_mean.copy_(torch.as_tensor(mean, dtype=self.input_mean.dtype))
        self.input_std.copy_(torch.as_tensor(std, dtype=self.input_std.dtype))

    def load_weights_restandardised(self, base: PolicyNet) -> None:
        """Take ``base``'s weights, rewritten for this network's input statistics so that
        the network computes what ``base`` computes: with z = (x - m) / s for ``base`` and
        z' = (x - m') / s' here, W z + b = (W diag(s'/s)) z' + (b + W (m' - m) / s) in the
        first layer; every other layer is copied. The same function wherever neither
        network clips its inputs (inside both input ranges); a warm start's first step
        (``training train --init``). ValueError when the architectures differ."""
        if base.args.to_dict() != self.args.to_dict():
            raise ValueError(f"the initial network is {base.args.to_dict()}, this training "
                             f"builds {self.args.to_dict()}")  # fmt: skip
        scale = (self.input_std.double() / base.input_std.double())[None, :]
        shift = (self.input_mean.double() - base.input_mean.double()) / base.input_std.double()
        with torch.no_grad():
            for mine, theirs in zip(self.member_layers, base.member_layers, strict=True):
                for i, (a, b) in enumerate(zip(mine, theirs, strict=True)):
                    w, bias = b.weight.double(), b.bias.double()
                    if i == 0:
                        bias = bias + w @ shift
                        w = w * scale
                    a.weight.copy_(w.to(a.weight.dtype))
                    a.bias.copy_(bias.to(a.bias.dtype))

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
        """Network output before the bound, from standardised input: (N, 12) -> (N, 3) for
        one network; for an ensemble (N, 12) or per-member (M, N, 12) -> (M, N, 3)."""
        if self.args.members == 1:
            return _mlp(self.layers, z, self._act)
        zs = z if z.dim() == 3 else z.expand(self.args.members, *z.shape)
        return torch.stack(
            [_mlp(layers, zm, self._act) for layers, zm in zip(self.member_layers, zs, strict=True)]
        )

    def bound(self, y: torch.Tensor) -> torch.Tensor:
        return self._out(y)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """The deployed policy: u = bound(net((clip(x) - mean) / std)), for an ensemble
        the mean over members of each one's bounded output."""
        u = self.bound(self.raw_from_standardised(self.standardise(self.clip(x))))
        return u if self.args.members == 1 else u.mean(dim=0)

    def numpy_layers(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Weights (out, in) and biases as float64 arrays, layer order; for an ensemble
        (members, out, in) and (members, out)."""

        def arr(t: torch.Tensor) -> np.ndarray:
            return t.detach().double().cpu().numpy().copy()

        if self.args.members == 1:
            return [arr(la.weight) for la in self.layers], [arr(la.bias) for la in self.layers]
        per = self.member_layers
        ws = [np.stack([arr(m[i].weight) for m in per]) for i in range(self.n_layers)]
        bs = [np.stack([arr(m[i].bias) for m in per]) for i in range(self.n_layers)]
        return ws, bs


def _mlp(layers: nn.ModuleList, z: torch.Tensor, act) -> torch.Tensor:
    h = z
    for layer in layers[:-1]:
        h = act(layer(h))
    return layers[-1](h)
