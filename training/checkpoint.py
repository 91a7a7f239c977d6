"""Self-describing checkpoints, their loader, and the export the companion flies.

A checkpoint (``torch.save`` of plain data, loadable with ``weights_only``):

    format        "bcpilot-checkpoint-v1"
    model_args    ModelArgs as a dict: rebuilds the network without training code
                  (``members`` > 1: an ensemble; absent in older checkpoints: 1)
    state_dict    weights, biases and the input_mean / input_std buffers
    feature_spec  flightmath.features.feature_spec() of the data it learned from
    normalisation {"standardize", "mean", "std"} (also in the buffers)
    output_bound  how outputs are bounded at inference (= model_args.output)
    train_config  the full TrainConfig
    data          provenance: dataset path, sha256, its metadata summary, split counts
    history       per-epoch lr, train loss, clean train loss, val loss
    epoch         epochs trained (0 = the initial weights)
    base          for fine-tuned policies, the checkpoint they started from
    init          for warm-started trainings (``train --init``), the checkpoint whose
                  weights they began from (absent otherwise)

Every checkpoint gets its numpy export next to it: MODEL.pt -> MODEL.policy.npz.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import torch

from common.errors import CheckpointError
from common.policy_file import save_policy_file
from flightmath.features import feature_spec_mismatch

from .model import ModelArgs, PolicyNet

CHECKPOINT_FORMAT = "bcpilot-checkpoint-v1"


def policy_path_for(checkpoint_path: str | Path) -> Path:
    """MODEL.pt -> MODEL.policy.npz"""
    p = Path(checkpoint_path)
    return p.with_name(p.stem + ".policy.npz")


def save_checkpoint(path: str | Path, model: PolicyNet, info: dict, *, export: bool = True) -> Path:
    """Write ``info`` + the model atomically; also export the numpy policy next to it."""
    path = Path(path)
    ckpt = dict(info)
    ckpt.update(
        format=CHECKPOINT_FORMAT,
        model_args=model.args.to_dict(),
        state_dict={k: v.detach().clone() for k, v in model.state_dict().items()},
        output_bound=model.args.output,
        torch_version=str(torch.__version__),
    )
    if "feature_spec" not in ckpt:
        raise CheckpointError("checkpoint info must include feature_spec")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        torch.save(ckpt, tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    if export:
        export_policy(model, ckpt, policy_path_for(path), checkpoint_path=path)
    return path


def load_checkpoint(path: str | Path, *, check_features: bool = True) -> tuple[PolicyNet, dict]:
    """(network in eval mode, checkpoint dict); CheckpointError on any problem,
    including a feature spec that differs from this runtime's."""
    path = Path(path)
    try:
        ckpt = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError as exc:
        raise CheckpointError(f"{path}: no such checkpoint") from exc
    except Exception as exc:  # torch raises many types for a bad file
        raise CheckpointError(f"{path}: not a readable checkpoint: {exc}") from exc
    if not isinstance(ckpt, dict) or ckpt.get("format") != CHECKPOINT_FORMAT:
        got = ckpt.get("format") if isinstance(ckpt, dict) else type(ckpt).__name__
        raise CheckpointError(f"{path}: format {got!r}, this runtime reads {CHECKPOINT_FORMAT!r}")
    if check_features:
        diff = feature_spec_mismatch(ckpt.get("feature_spec") or {})
        if diff:
            raise CheckpointError(f"{path}: feature spec mismatch: {diff}")
    try:
        model = PolicyNet(ModelArgs.from_dict(ckpt["model_args"]))
        model.load_state_dict(ckpt["state_dict"])
    except (KeyError, TypeError, ValueError, RuntimeError) as exc:
        raise CheckpointError(f"{path}: checkpoint does not rebuild its network: {exc}") from exc
    model.eval()
    return model, ckpt


def export_policy(
    model: PolicyNet, ckpt: dict, out: str | Path, *, checkpoint_path: str | Path | None = None
) -> Path:
    """The numpy policy file (``common.policy_file``) for a model and its checkpoint info."""
    ws, bs = model.numpy_layers()
    meta = {
        "feature_spec": ckpt["feature_spec"],
        "model_args": model.args.to_dict(),
        "epoch": ckpt.get("epoch"),
        "normalisation": ckpt.get("normalisation"),
        "data": _json_safe(ckpt.get("data")),
        "loss": ckpt.get("loss"),
        "kind": ckpt.get("kind"),
    }
    delay = float(ckpt.get("perception_delay_s", 0.0))
    if delay:  # only then: every other file stays as it was before the delay existed
        meta["perception_delay_s"] = delay
    if ckpt.get("perception_delay_interpolated"):  # likewise
        meta["perception_delay_interpolated"] = True
    if checkpoint_path is not None:
        meta["checkpoint"] = {"path": str(checkpoint_path), "sha256": _sha256(checkpoint_path)}
    return save_policy_file(
        out,
        weights=ws,
        biases=bs,
        activation=model.args.activation,
        output=model.args.output,
        input_mean=model.input_mean.double().numpy(),
        input_std=model.input_std.double().numpy(),
        input_range=(
            (model.input_low.double().numpy(), model.input_high.double().numpy())
            if model.args.clip_inputs
            else None
        ),
        meta=meta,
    )


def _sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _json_safe(obj):
    if isinstance(obj, dict):
        return {str(k): _json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_json_safe(v) for v in obj]
    if isinstance(obj, (str, int, float, bool)) or obj is None:
        return obj
    return str(obj)
