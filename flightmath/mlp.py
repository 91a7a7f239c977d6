"""Policy network inference in plain numpy (no torch at flight time).

An exported policy is a dict of arrays and metadata (see ``common.policy_file``):

    weights:        list of (out, in) arrays, layer order
    biases:         list of (out,) arrays
    activation:     hidden activation, "tanh" or "relu"
    output:         output bound, "tanh", "clip" or "linear"
    input_mean, input_std: (12,) standardisation applied before layer 0
    input_range:    optional ((12,), (12,)) low/high: x is clipped to it first

forward: h0 = (clip(x) - mean)/std; h_{l+1} = act(W_l h_l + b_l); y = out(W_L h_L + b_L).

An ensemble has weights (members, out, in) and biases (members, out): every member
sees the same clipped, standardised input and the policy is the mean of the members'
bounded outputs, u = mean_m out(net_m(h0)). For speed the members are evaluated as one
wide network (layer 0 stacked, the others block-diagonal), so an ensemble costs about
as many numpy calls as one network.

For speed the standardisation is folded into layer 0 (W0' = W0 / std,
b0' = b0 - W0' mean), which is the same affine map; results agree with the
unfolded form (and with torch) to ~1e-15.
"""

from __future__ import annotations

import numpy as np


def _relu(z: np.ndarray) -> np.ndarray:
    return np.maximum(z, 0.0)


def _clip(z: np.ndarray) -> np.ndarray:
    return z.clip(-1.0, 1.0)


def _linear(z: np.ndarray) -> np.ndarray:
    return z


_ACTIVATIONS = {"tanh": np.tanh, "relu": _relu}
_OUTPUTS = {"tanh": np.tanh, "clip": _clip, "linear": _linear}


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
        input_range: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> None:
        if activation not in _ACTIVATIONS:
            raise ValueError(f"unknown activation {activation!r}; known: {sorted(_ACTIVATIONS)}")
        if output not in _OUTPUTS:
            raise ValueError(f"unknown output bound {output!r}; known: {sorted(_OUTPUTS)}")
        if len(weights) != len(biases) or not weights:
            raise ValueError(f"{len(weights)} weight matrices but {len(biases)} bias vectors")
        self.weights = [np.ascontiguousarray(w, dtype=np.float64) for w in weights]
        self.biases = [np.ascontiguousarray(b, dtype=np.float64) for b in biases]
        ndim = self.weights[0].ndim
        if ndim not in (2, 3):
            raise ValueError(f"layer 0: weight has shape {self.weights[0].shape}: expected "
                             "(out, in), or (members, out, in) for an ensemble")  # fmt: skip
        self.members = 1 if ndim == 2 else self.weights[0].shape[0]
        for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
            lead = w.shape[:-2]
            if (
                w.ndim != ndim
                or b.shape != (*lead, w.shape[-2])
                or lead != self.weights[0].shape[:-2]
            ):
                raise ValueError(f"layer {i}: weight {w.shape} and bias {b.shape} do not match")
            if i and w.shape[-1] != self.weights[i - 1].shape[-2]:
                raise ValueError(
                    f"layer {i}: expects {w.shape[-1]} inputs, layer {i - 1} gives "
                    f"{self.weights[i - 1].shape[-2]}"
                )
            if not (np.all(np.isfinite(w)) and np.all(np.isfinite(b))):
                raise ValueError(f"layer {i}: non-finite weights or biases")
        self._act = _ACTIVATIONS[activation]
        self._out = _OUTPUTS[output]
        self.activation = activation
        self.output = output
        self.input_mean = np.asarray(input_mean, dtype=np.float64)
        std = np.asarray(input_std, dtype=np.float64)
        if self.input_mean.shape != (self.n_inputs,) or std.shape != (self.n_inputs,):
            raise ValueError(
                f"normalisation has shape {self.input_mean.shape}/{std.shape}, "
                f"network expects ({self.n_inputs},)"
            )
        if not (np.all(np.isfinite(self.input_mean)) and np.all(np.isfinite(std))):
            raise ValueError("normalisation statistics are not finite")
        self.input_range = None
        if input_range is not None:
            low, high = (np.asarray(a, dtype=np.float64) for a in input_range)
            if low.shape != (self.n_inputs,) or high.shape != (self.n_inputs,):
                raise ValueError(
                    f"input range has shape {low.shape}/{high.shape}, network expects "
                    f"({self.n_inputs},)"
                )
            if np.any(np.isnan(low)) or np.any(np.isnan(high)) or np.any(low > high):
                raise ValueError("input range must be ordered (low <= high) and not NaN")
            self.input_range = (low, high)
        # A zero std (a constant feature) leaves that feature unscaled.
        self.input_inv_std = 1.0 / np.where(std > 0, std, 1.0)
        if self.members == 1:
            w0 = self.weights[0] * self.input_inv_std  # scales columns: W0 diag(1/std)
            self._folded = [(w0, self.biases[0] - w0 @ self.input_mean)]
            self._folded += list(zip(self.weights[1:], self.biases[1:], strict=True))
        else:  # one wide network: layer 0 stacked, the others block-diagonal
            w0 = (self.weights[0] * self.input_inv_std).reshape(-1, self.n_inputs)
            self._folded = [(w0, self.biases[0].reshape(-1) - w0 @ self.input_mean)]
            self._folded += [
                (_block_diag(w), b.reshape(-1))
                for w, b in zip(self.weights[1:], self.biases[1:], strict=True)
            ]
            # (n_outputs, members * n_outputs): the mean over members of the bounded outputs
            self._average = np.tile(np.eye(self.n_outputs), self.members) / self.members

    @property
    def n_inputs(self) -> int:
        return self.weights[0].shape[-1]

    @property
    def n_outputs(self) -> int:
        return self.weights[-1].shape[-2]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """x: (n_inputs,) or (N, n_inputs) -> (n_outputs,) or (N, n_outputs)."""
        h = np.asarray(x, dtype=np.float64)
        if h.shape[-1:] != (self.n_inputs,):
            raise ValueError(f"input has shape {h.shape}, network expects (..., {self.n_inputs})")
        if self.input_range is not None:
            h = np.minimum(np.maximum(h, self.input_range[0]), self.input_range[1])
        layers = self._folded
        act = self._act
        if h.ndim == 1:  # ndarray.dot: less per-call overhead than @ for these sizes
            for w, b in layers[:-1]:
                h = act(w.dot(h) + b)
            w, b = layers[-1]
            y = self._out(w.dot(h) + b)
            return y if self.members == 1 else self._average.dot(y)
        for w, b in layers[:-1]:
            h = act(h @ w.T + b)
        w, b = layers[-1]
        y = self._out(h @ w.T + b)
        return y if self.members == 1 else y @ self._average.T

    def reference(self, x: np.ndarray) -> np.ndarray:
        """The forward pass exactly as written in the module docstring (for tests)."""
        h = np.asarray(x, dtype=np.float64)
        if self.input_range is not None:
            h = h.clip(*self.input_range)
        h0 = (h - self.input_mean) * self.input_inv_std
        last = len(self.weights) - 1
        outs = []
        for m in range(self.members):
            h = h0
            for i, (w, b) in enumerate(zip(self.weights, self.biases, strict=True)):
                if self.members > 1:
                    w, b = w[m], b[m]
                h = h @ w.T + b
                h = self._out(h) if i == last else self._act(h)
            outs.append(h)
        return outs[0] if self.members == 1 else np.mean(outs, axis=0)


def _block_diag(w: np.ndarray) -> np.ndarray:
    """(M, out, in) -> the (M*out, M*in) block-diagonal matrix of the M blocks."""
    m, n_out, n_in = w.shape
    out = np.zeros((m * n_out, m * n_in))
    for k in range(m):
        out[k * n_out : (k + 1) * n_out, k * n_in : (k + 1) * n_in] = w[k]
    return out
