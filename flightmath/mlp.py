"""Policy network inference in plain numpy (no torch at flight time).

An exported policy is a dict of arrays and metadata (see ``training`` export):

    weights:        list of (out, in) arrays, layer order
    biases:         list of (out,) arrays
    activation:     hidden activation, "tanh" or "relu"
    output:         output bound, "tanh", "clip" or "linear"
    input_mean, input_std: (12,) standardisation applied before layer 0

forward: h0 = (x - mean)/std; h_{l+1} = act(W_l h_l + b_l); y = out(W_L h_L + b_L).
"""

from __future__ import annotations

import numpy as np

_ACTIVATIONS = {"tanh": np.tanh, "relu": lambda z: np.maximum(z, 0.0)}
_OUTPUTS = {
    "tanh": np.tanh,
    "clip": lambda z: np.clip(z, -1.0, 1.0),
    "linear": lambda z: z,
}


class NumpyMLP:
    """A feed-forward network evaluated with numpy, float64."""

    def __init__(
        self,
        weights: list[np.ndarray],
        biases: list[np.ndarray],
        *,
        activation: str,
        output: str,
        input_mean: np.ndarray,
        input_std: np.ndarray,
    ) -> None:
        if activation not in _ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; known: {sorted(_ACTIVATIONS)}")
        if output not in _OUTPUTS:
            raise ValueError(f"unknown output bound {output!r}; known: {sorted(_OUTPUTS)}")
        if len(weights) != len(biases) or not weights:
            raise ValueError(f"{len(weights)} weight matrices but {len(biases)} bias vectors")
        self.weights = [np.ascontiguousarray(w, dtype=np.float64) for w in weights]
        self.biases = [np.ascontiguousarray(b, dtype=np.float64) for b in biases]
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            if w.ndim != 2 or b.shape != (w.shape[0],):
                raise ValueError(f"layer {i}: weight {w.shape} and bias {b.shape} do not match")
            if i and w.shape[1] != self.weights[i - 1].shape[0]:
                raise ValueError(
                    f"layer {i}: expects {w.shape[1]} inputs, layer {i - 1} gives "
                    f"{self.weights[i - 1].shape[0]}"
                )
        self._act = _ACTIVATIONS[activation]
        self._out = _OUTPUTS[output]
        self.activation = activation
        self.output = output
        self.input_mean = np.asarray(input_mean, dtype=np.float64)
        std = np.asarray(input_std, dtype=np.float64)
        self.input_inv_std = 1.0 / np.where(std > 0, std, 1.0)
        if self.input_mean.shape != (self.n_inputs,) or std.shape != (self.n_inputs,):
            raise ValueError(
                f"normalisation has shape {self.input_mean.shape}/{std.shape}, "
                f"network expects ({self.n_inputs},)"
            )

    @property
    def n_inputs(self) -> int:
        return self.weights[0].shape[1]

    @property
    def n_outputs(self) -> int:
        return self.weights[-1].shape[0]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """x: (12,) or (N, 12) -> (3,) or (N, 3)."""
        h = (np.asarray(x, dtype=np.float64) - self.input_mean) * self.input_inv_std
        last = len(self.weights) - 1
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            h = h @ w.T + b
            h = self._out(h) if i == last else self._act(h)
        return h
