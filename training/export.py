"""``python -m training export MODEL.pt [--out MODEL.policy.npz] [sampling options]``

Writes the numpy policy file (``common.policy_file``) the companion flies with
``--pilot bc:PATH``. Training already writes one next to every checkpoint;
this re-exports, e.g. after copying a checkpoint or to another path.

Sampling (issue 19, docs/likeness.md; default off: the file flies the deterministic mean):

- ``--stick-noise DATA.npz``: fit an AR(1) process per axis (``flightmath.behaviour.fit_ar1``)
  to the residuals of the exported policy on that dataset's demonstrations (the labels
  minus the policy's answer on the same states, original rows in frame order, mirrored
  twins left out) and store it in the file; ``--noise-scale S`` (or one S per axis) multiplies its sigma;
  ``--noise-state`` sizes the noise by the state (kind ``ar1_state``: a log variance linear in
  the inputs' absolute values, fitted by likelihood to the same residuals;
  ``flightmath.noise_scale``);
  ``--noise-offset`` also stores the policy's mean residual over the dataset's training rows
  (kept originals with their mirrored twins, so a turn's bias and its mirror's cancel and what is left is
  the bias no mirroring explains, e.g. a constant rudder), added to every frame;
- ``--member-per-segment``: the companion follows one ensemble member per segment
  (drawn at every waypoint switch) instead of their mean.
- ``--delay-range LO HI``: the companion feeds the network, at every frame, the state of a
  delay drawn afresh in [LO, HI] s (the frame nearest t - delay, the synthetic expert's own
  rule; ``flightmath.delay.JitteredDelayLine``) instead of its trained perception delay every
  frame. The range must contain the delay the network was trained with.
- ``--hand-lag S``: the companion flies the network's answer through a first-order lag of
  S seconds (``flightmath.hand``, the synthetic expert's hand rule), before the noise.

The file then carries ``meta["sampling"]`` (``companion.policies``: version, member mode,
noise with rho, sigma, scale and what it was fitted on, the delay range, the hand), and the
companion draws from its own seed. ``attach_sampling`` does the same to an existing policy file.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import logging
import os
from pathlib import Path

import numpy as np

from common.atomic import atomic_write
from common.errors import BcpilotError, CheckpointError
from common.policy_file import POLICY_FORMAT, load_policy_file
from flightmath.behaviour import consecutive, fit_ar1
from flightmath.delay import check_delay_range
from flightmath.hand import check_lag
from flightmath.mlp import NumpyMLP
from flightmath.noise_scale import fit_log_variance

from .checkpoint import export_policy, load_checkpoint, policy_path_for
from .datafile import load_dataset

log = logging.getLogger("training.export")
#: companion.policies.SAMPLING_VERSION (training never imports the companion).
SAMPLING_VERSION = 1


def residual_noise(
    net: NumpyMLP,
    data_path: str | Path,
    *,
    scale=1.0,
    offset: bool = False,
    state: bool = False,
) -> dict:
    """The AR(1) noise record of ``net``'s residuals on a dataset's demonstrations: rows not
    mirrored, grouped by (log, segment) and ordered by time; only consecutive frames
    (``behaviour.consecutive``) pair up for rho. ``offset``: also the mean residual over
    the training rows, twins included (module docstring). ``state``: kind ``ar1_state``, a
    size that follows the state (``flightmath.noise_scale.fit_log_variance`` on the centred
    residual and the states it was taken at), rho then fitted to the residual over that
    size; ``sigma`` stays the residual's own standard deviation (what the size averages to)."""
    per_axis = np.ndim(scale) == 1
    values = np.atleast_1d(np.asarray(scale, dtype=float))
    if values.shape not in ((1,), (3,)) or not np.all(values >= 0):
        raise BcpilotError(f"--noise-scale must be one value or three, each >= 0, got {scale}")
    ds = load_dataset(data_path)
    c = ds.columns
    rows = np.flatnonzero(~c["mirrored"].astype(bool))
    group = c["log_id"][rows].astype(np.int64) * 1_000_000 + c["segment_id"][rows]
    rows = rows[np.lexsort((c["t_s"][rows], group))]
    group = c["log_id"][rows].astype(np.int64) * 1_000_000 + c["segment_id"][rows]
    residual = c["u"][rows] - net(c["x"][rows])
    follows = consecutive(c["t_s"][rows], group)
    extra = {}
    try:
        fit = fit_ar1(residual, follows)
        if state:
            centred = residual - np.asarray(fit["mean"])
            model = fit_log_variance(centred, c["x"][rows])
            unit = fit_ar1(centred / model.sigma(c["x"][rows]), follows)
            extra = {"state": model.to_record(), "unit_sigma": unit["sigma"]}
            fit = {**fit, "rho": unit["rho"]}
    except ValueError as exc:
        raise BcpilotError(f"{data_path}: {exc}") from exc
    sha = hashlib.sha256(Path(data_path).read_bytes()).hexdigest()
    if offset:
        kept = c["kept"].astype(bool)  # the training rows: each kept original with its twin
        extra["offset"] = (c["u"][kept] - net(c["x"][kept])).mean(axis=0).tolist()
    fitted_extra = {"unit_sigma": extra.pop("unit_sigma")} if state else {}
    return {
        "kind": "ar1_state" if state else "ar1",
        "rho": fit["rho"],
        "sigma": fit["sigma"],
        "scale": values.tolist() if per_axis else float(values[0]),
        "fitted_on": {
            "dataset": str(data_path),
            "dataset_sha256": sha,
            "rows": fit["rows"],
            "pairs": fit["pairs"],
            "residual_mean": fit["mean"],
            **fitted_extra,
        },  # fmt: skip
        **extra,
    }


def attach_sampling(
    path: str | Path,
    *,
    noise: dict | None = None,
    member: str = "mean",
    delay: dict | None = None,
    hand: dict | None = None,
) -> Path:
    """Rewrite a policy file with a sampling record (atomically; arrays unchanged). No noise,
    the mean member mode, no delay range and no hand remove the record: the file flies the
    mean again."""
    path = Path(path)
    load_policy_file(path)  # refuse a file the companion would refuse
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(str(arrays["meta"]))
    if meta.get("format") != POLICY_FORMAT:
        raise CheckpointError(f"{path}: not a {POLICY_FORMAT} file")
    if noise is None and member == "mean" and delay is None and hand is None:
        meta.pop("sampling", None)
    else:
        meta["sampling"] = {"version": SAMPLING_VERSION, "member": member, "noise": noise}
        if delay is not None:
            meta["sampling"]["delay"] = delay
        if hand is not None:
            meta["sampling"]["hand"] = hand
    arrays["meta"] = np.array(json.dumps(meta))
    with atomic_write(path) as fh:
        np.savez(fh, **arrays)
    return path


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("checkpoint", help="checkpoint from train/finetune (MODEL.pt)")
    p.add_argument("--out", help="policy file to write (default: MODEL.policy.npz beside it)")
    p.add_argument("--stick-noise", metavar="DATA.npz",
                   help="carry AR(1) stick noise fitted to the policy's residuals on this "
                   "dataset's demonstrations (a sampling policy; default: none)")  # fmt: skip
    p.add_argument("--noise-scale", type=float, nargs="+", default=[1.0], metavar="S",
                   help="multiply the fitted noise's sigma: one value, or three (aileron, "
                   "elevator, rudder; default 1)")  # fmt: skip
    p.add_argument("--noise-offset", action="store_true",
                   help="with --stick-noise: add the policy's mean residual (training rows, twins "
                   "included) to every frame")  # fmt: skip
    p.add_argument("--noise-state", action="store_true",
                   help="with --stick-noise: size the noise by the state, as fitted by likelihood "
                   "to the same residuals (kind ar1_state; default: one size per axis)")  # fmt: skip
    p.add_argument("--member-per-segment", action="store_true",
                   help="fly one ensemble member per segment, drawn at each waypoint switch")  # fmt: skip
    p.add_argument("--delay-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="feed the network the state of a delay drawn every frame in [LO, HI] s "
                   "(must contain its trained perception delay; default: the trained delay)")  # fmt: skip
    p.add_argument("--hand-lag", type=float, metavar="S",
                   help="fly the network's answer through a first-order lag of S seconds, the "
                   "expert's hand rule, before the noise (default: none)")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    out = Path(args.out or policy_path_for(args.checkpoint))
    # The file is built beside --out and moved into place only when it is complete: a
    # failed noise fit or a refused option leaves whatever was at --out as it was.
    tmp = out.with_name(f".{out.stem}.{os.getpid()}.partial.npz")
    try:
        if len(args.noise_scale) not in (1, 3):  # before anything is written
            raise BcpilotError(f"--noise-scale takes one value or three (aileron, elevator, "
                               f"rudder), got {len(args.noise_scale)}")  # fmt: skip
        for flag in ("noise_offset", "noise_state"):
            if getattr(args, flag) and not args.stick_noise:
                raise BcpilotError(f"--{flag.replace('_', '-')} needs --stick-noise DATA.npz")
        hand = None
        if args.hand_lag is not None:
            try:
                hand = {"kind": "first_order", "lag_s": check_lag(args.hand_lag)}
            except ValueError as exc:
                raise BcpilotError(f"--hand-lag: {exc}") from exc
        model, ckpt = load_checkpoint(args.checkpoint)
        out.parent.mkdir(parents=True, exist_ok=True)
        export_policy(model, ckpt, tmp, checkpoint_path=args.checkpoint)
        net, _ = load_policy_file(tmp)  # the companion's loader must accept it
        noise = None
        if args.stick_noise:
            scale = args.noise_scale[0] if len(args.noise_scale) == 1 else args.noise_scale
            noise = residual_noise(net, args.stick_noise, scale=scale, offset=args.noise_offset,
                                   state=args.noise_state)  # fmt: skip
            log.info("stick noise (%s) from %s: rho %s, sigma %s (x %s)", noise["kind"],
                     args.stick_noise, np.round(noise["rho"], 3).tolist(),
                     np.round(noise["sigma"], 3).tolist(), noise["scale"])  # fmt: skip
            if args.noise_state:
                lv = np.asarray(noise["state"]["log_var_range"])
                log.info("its size follows the state: sigma from %s to %s per axis",
                         np.round(np.exp(0.5 * lv[:, 0]), 3).tolist(),
                         np.round(np.exp(0.5 * lv[:, 1]), 3).tolist())  # fmt: skip
        member = "per_segment" if args.member_per_segment else "mean"
        if member != "mean" and net.members < 2:
            raise CheckpointError(f"{args.checkpoint}: --member-per-segment needs an ensemble")
        delay = None
        if args.delay_range is not None:
            _, meta = load_policy_file(tmp)
            trained = float(meta.get("perception_delay_s", 0.0))
            if meta.get("perception_delay_interpolated"):
                raise CheckpointError(f"{args.checkpoint}: --delay-range: this network sees "
                                      "the state between two frames; a drawn delay is not "
                                      "flown with it")  # fmt: skip
            try:
                lo, hi = check_delay_range(args.delay_range, trained)
            except ValueError as exc:
                raise CheckpointError(f"{args.checkpoint}: --delay-range: {exc}") from exc
            delay = {"kind": "uniform", "range_s": [lo, hi]}
        if noise is not None or member != "mean" or delay is not None or hand is not None:
            attach_sampling(tmp, noise=noise, member=member, delay=delay, hand=hand)
            load_policy_file(tmp)
        os.replace(tmp, out)
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    finally:
        tmp.unlink(missing_ok=True)
    log.info("exported %s (epoch %s) to %s", args.checkpoint, ckpt.get("epoch"), out)
    return 0
