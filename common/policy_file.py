"""The exported policy file the companion flies (numpy only, no torch needed).

Format: a ``.npz`` with arrays ``W0, b0, W1, b1, ...`` (an ensemble of M networks:
``W_i`` (M, out, in) and ``b_i`` (M, out), averaged after the output bound), ``input_mean``,
``input_std``, optionally ``input_low`` / ``input_high`` (inputs clipped to the
training range first) and ``meta`` (a JSON string) holding at least::

    {"format": "bcpilot-policy-v1", "activation": "tanh", "output": "clip",
     "feature_spec": flightmath.features.feature_spec(), ...provenance...}

Training writes it (``training export`` / alongside every checkpoint);
``load_policy_file`` refuses a file whose feature spec differs from this
runtime's, naming the difference.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flightmath.mlp import NumpyMLP

from .atomic import atomic_write
from .errors import CheckpointError
from .npzmeta import load_npz_with_meta

POLICY_FORMAT = "bcpilot-policy-v1"


def save_policy_file(
    path: str | Path,
    *,
    weights: list[np.ndarray],
    biases: list[np.ndarray],
    activation: str,
    output: str,
    input_mean: np.ndarray,
    input_std: np.ndarray,
    meta: dict,
    input_range: tuple[np.ndarray, np.ndarray] | None = None,
) -> Path:
    """Write atomically (temp file + rename): a crash never leaves a partial policy."""
    path = Path(path)
    meta = dict(meta, format=POLICY_FORMAT, activation=activation, output=output)
    if "feature_spec" not in meta:
        raise CheckpointError("policy meta must include feature_spec")
    arrays = {f"W{i}": np.asarray(w) for i, w in enumerate(weights)}
    arrays.update({f"b{i}": np.asarray(b) for i, b in enumerate(biases)})
    arrays["input_mean"] = np.asarray(input_mean)
    arrays["input_std"] = np.asarray(input_std)
    if input_range is not None:
        arrays["input_low"], arrays["input_high"] = (np.asarray(a) for a in input_range)
    arrays["meta"] = np.array(json.dumps(meta))
    with atomic_write(path) as fh:
        np.savez(fh, **arrays)
    return path


def load_policy_file(path: str | Path) -> tuple[NumpyMLP, dict]:
    """(network, meta) from an exported policy; CheckpointError on any mismatch."""
    path = Path(path)
    arrays, meta = load_npz_with_meta(
        path, fmt=POLICY_FORMAT, what="policy file", error=CheckpointError
    )
    n = sum(1 for k in arrays if k.startswith("W"))
    try:
        net = NumpyMLP(
            [arrays[f"W{i}"] for i in range(n)],
            [arrays[f"b{i}"] for i in range(n)],
            activation=meta["activation"],
            output=meta["output"],
            input_mean=arrays["input_mean"],
            input_std=arrays["input_std"],
            input_range=(
                (arrays["input_low"], arrays["input_high"]) if "input_low" in arrays else None
            ),
        )
    except (KeyError, ValueError) as exc:
        raise CheckpointError(f"{path}: inconsistent policy file: {exc}") from exc
    return net, meta
