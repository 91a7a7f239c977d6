"""The behaviour-cloning loop shared by ``train`` and ``finetune`` (SPEC.md section 5).

Per epoch e = 1..E: lr = lr0 * decay^(e-1); shuffle the training split (for an
ensemble, once per member); add
the input noise x~_k = x_k + scale * sigma_k * eps (sigma_k over the training
split); one pass of minibatch Adam; then score the deployed policy (bounded
output, no noise) on the training and validation splits. Everything random
comes from one ``torch.Generator`` seeded from the config, and torch runs
deterministically on ``threads`` CPU threads, so a seed gives the same run.

Fine-tuning levers (``cfg.finetune``, all off by default and then without a single
extra op or random draw): replay mixes rows of the source dataset (``replay``,
standardised with the model's own normalisation, i.e. the base checkpoint's) into
each epoch's training rows before the shuffle, at ``finetune.replay.fraction`` of
them, drawn afresh each epoch from the same generator; ``finetune.lr_scale``
multiplies every epoch's learning rate; ``finetune.anchor_l2sp`` is applied by the
engines (``training.engines``) and its penalty recorded per epoch as
``l2sp_penalty``.
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch
from tqdm import tqdm

from .config import OptimConfig, TrainConfig
from .datafile import Dataset
from .engines import l2sp_penalty, make_engine
from .model import PolicyNet
from .preprocess import input_noise_std, lap_groups, split_mask

log = logging.getLogger("training.fit")


def lr_at(epoch: int, optim: OptimConfig) -> float:
    """lr = lr0 * decay^(epoch - 1), epoch counted from 1 (the paper's schedule)."""
    return optim.lr * optim.lr_decay ** (epoch - 1)


def set_determinism(threads: int) -> None:
    torch.set_num_threads(threads)
    # torch.use_deterministic_algorithms(True) also sets Inductor's flag, which imports
    # torch._inductor (~3-6 s a process, nothing here compiles); the kernels read this one.
    set_flag = getattr(torch._C, "_set_deterministic_algorithms", None)
    if set_flag is None:
        torch.use_deterministic_algorithms(True)
    else:
        set_flag(True)


@dataclass(frozen=True)
class SplitData:
    x_train: np.ndarray
    """(Nt, 12) training states."""
    u_train: np.ndarray
    """(Nt, 3) training labels."""
    x_val: np.ndarray
    """(Nv, 12) validation states."""
    u_val: np.ndarray
    """(Nv, 3) validation labels."""
    info: dict
    """Split mode and counts (recorded in the checkpoint)."""


def split_dataset(ds: Dataset, cfg: TrainConfig) -> SplitData:
    """The kept rows of ``ds`` split per ``cfg.split`` (seeded by ``cfg.seed``)."""
    rows = ds.kept()
    n = len(rows["x"])
    if n == 0:
        raise ValueError("the dataset keeps no rows to train on")
    groups = lap_groups(rows["log_id"], rows["segment_id"], rows["lap_id"])
    rng = np.random.default_rng(cfg.seed)
    train = split_mask(
        n, mode=cfg.split.mode, train_fraction=cfg.split.train_fraction, groups=groups, rng=rng
    )
    info = {
        "mode": cfg.split.mode,
        "train_fraction": cfg.split.train_fraction,
        "rows": n,
        "train": int(train.sum()),
        "val": int((~train).sum()),
        "laps": int(len(np.unique(groups))),
        "val_laps": int(len(np.unique(groups[~train]))),
    }
    return SplitData(rows["x"][train], rows["u"][train], rows["x"][~train], rows["u"][~train], info)


@dataclass(frozen=True)
class ReplayRows:
    """Source rows replayed while fine-tuning (``finetune.replay``)."""

    x: np.ndarray
    """(Ns, 12) source states (raw units; fit standardises them with the model)."""
    u: np.ndarray
    """(Ns, 3) their labels."""


def replay_rows_per_epoch(n_new: int, fraction: float) -> int:
    """Source rows in an epoch of ``n_new`` new rows so that they are ``fraction`` of it."""
    return 0 if fraction <= 0 else int(round(n_new * fraction / (1.0 - fraction)))


def policy_loss(model: PolicyNet, x: np.ndarray, u: np.ndarray, loss: str) -> float:
    """The loss of the deployed (bounded) policy on (x, u), by torch; NaN for no rows.
    The reference for ``PolicyScorer``, which scores the epochs."""
    if len(x) == 0:
        return float("nan")
    with torch.no_grad():
        d = model(torch.as_tensor(x, dtype=torch.float32)) - torch.as_tensor(u, dtype=torch.float32)
        return float(d.abs().mean() if loss == "mae" else (d * d).mean())


class PolicyScorer:
    """``policy_loss(model, x, u, loss)`` on fixed rows for the model's current weights: the
    history's ``train_clean_loss`` and ``val_loss`` after every epoch.

    The same function as ``policy_loss`` (clip, standardise, each member's layers, the
    output bound, the mean over members, the loss), with the rows clipped and standardised
    once, the layers' products by torch on its own thread into fixed buffers, numpy's
    float32 tanh in place of torch's, and the loss summed in float64: it agrees with torch
    to float32 rounding, not bit for bit (tests/training/test_training_fit.py), and it never
    touches the weights or the generator, so the trained weights are the same. It costs
    about a third of ``policy_loss`` (torch 2.16's CPU tanh is about 10x slower than
    numpy's; BENCHMARKS.md), which had become a third of a training's time. (numpy's own
    matrix product is not used: OpenBLAS would spin a second thread beside a study's other
    jobs.)
    """

    def __init__(self, model: PolicyNet, x: np.ndarray, u: np.ndarray, loss: str) -> None:
        self.model, self.loss, self.n = model, loss, len(x)
        if self.n == 0:
            return
        with torch.no_grad():
            self.z = model.standardise(model.clip(torch.as_tensor(x, dtype=torch.float32)))
        self.u = np.asarray(u, dtype=np.float32)
        widths = model.args.sizes[1:]
        self.work = [torch.empty((self.n, w), dtype=torch.float32) for w in widths]
        self.acc = np.empty((self.n, widths[-1]), dtype=np.float32)
        self.tanh = model.args.activation == "tanh"
        self.bound = model.args.output

    def __call__(self) -> float:
        if self.n == 0:
            return float("nan")
        members = self.model.member_layers
        with torch.no_grad():
            for m, layers in enumerate(members):
                h = self.z
                for i, layer in enumerate(layers):
                    out = self.work[i]
                    torch.addmm(layer.bias, h, layer.weight.t(), out=out)
                    if i < len(layers) - 1:
                        if self.tanh:
                            np.tanh(out.numpy(), out=out.numpy())
                        else:
                            out.clamp_min_(0.0)
                    h = out
                y = h.numpy()
                if self.bound == "clip":
                    np.clip(y, -1.0, 1.0, out=y)
                elif self.bound == "tanh":
                    np.tanh(y, out=y)
                if m == 0:
                    self.acc[...] = y
                else:
                    self.acc += y
        if len(members) > 1:
            self.acc /= len(members)
        d = np.subtract(self.acc, self.u, out=self.acc)
        per = np.abs(d, out=d) if self.loss == "mae" else np.multiply(d, d, out=d)
        return float(per.mean(dtype=np.float64))


def fit(
    model: PolicyNet,
    data: SplitData,
    cfg: TrainConfig,
    *,
    generator: torch.Generator,
    on_epoch: Callable[[int, dict], None] | None = None,
    progress: bool = True,
    replay: ReplayRows | None = None,
) -> dict:
    """Train ``model`` in place for ``cfg.epochs``; returns the loss history.

    ``on_epoch(epoch, history)`` runs after each epoch (and once for epoch 0,
    before training) with the model's weights current, e.g. to save it.
    ``replay``: the source rows that ``cfg.finetune.replay.fraction`` mixes in.
    """
    ft = cfg.finetune
    n_replay = replay_rows_per_epoch(len(data.x_train), ft.replay.fraction)
    if n_replay and (replay is None or len(replay.x) == 0):
        raise ValueError("finetune.replay.fraction > 0 needs the source rows to replay")
    x_tr = torch.as_tensor(data.x_train, dtype=torch.float32)
    y_tr = torch.as_tensor(data.u_train, dtype=torch.float32)
    with torch.no_grad():
        z_tr = model.standardise(x_tr)  # (Nt, 12) standardised once
    if cfg.noise.enabled and cfg.noise.scale > 0:
        sigma = torch.as_tensor(input_noise_std(data.x_train, cfg.noise.scale), dtype=torch.float32)
        noise_z = sigma / model.input_std  # the same noise, in standardised units
    else:
        noise_z = None
    if n_replay:
        with torch.no_grad():
            z_src = model.standardise(torch.as_tensor(replay.x, dtype=torch.float32))
        y_src = torch.as_tensor(replay.u, dtype=torch.float32)
        log.info("replay: %d of the %d source rows in each epoch (%.0f %% of its %d rows)",
                 n_replay, len(z_src), 100 * ft.replay.fraction, n_replay + len(z_tr))  # fmt: skip
    anchors = [p.detach().clone() for p in model.parameters()] if ft.anchor_l2sp else None
    engine = make_engine(model, cfg)
    history: dict = {k: [] for k in ("epoch", "lr", "train_loss", "train_clean_loss", "val_loss")}
    history["time_s"] = []
    if anchors is not None:
        history["l2sp_penalty"] = []

    score_train = PolicyScorer(model, data.x_train, data.u_train, cfg.loss)
    score_val = PolicyScorer(model, data.x_val, data.u_val, cfg.loss)

    def record(epoch: int, lr: float, train_loss: float, t: float) -> None:
        history["epoch"].append(epoch)
        history["lr"].append(lr)
        history["train_loss"].append(train_loss)
        history["train_clean_loss"].append(score_train())
        history["val_loss"].append(score_val())
        history["time_s"].append(t)
        if anchors is not None:
            with torch.no_grad():
                pen = l2sp_penalty(list(model.parameters()), anchors, ft.anchor_l2sp)
            history["l2sp_penalty"].append(float(pen))
        if on_epoch is not None:
            on_epoch(epoch, history)

    record(0, float("nan"), float("nan"), 0.0)
    n = len(z_tr) + n_replay
    t_start = time.perf_counter()
    # A bar on a terminal; in a log (make demo > demo.log), a line every 10 epochs instead.
    on_tty = progress and sys.stderr.isatty()
    bar = tqdm(range(1, cfg.epochs + 1), desc="epochs", unit="ep", disable=not on_tty)
    members = model.args.members
    for epoch in bar:
        lr = lr_at(epoch, cfg.optim)
        if ft.lr_scale != 1.0:
            lr *= ft.lr_scale
        z_ep, y_ep = z_tr, y_tr
        if n_replay:  # this epoch's source rows, then one shuffle of new and source together
            if n_replay <= len(z_src):
                pick = torch.randperm(len(z_src), generator=generator)[:n_replay]
            else:
                pick = torch.randint(len(z_src), (n_replay,), generator=generator)
            z_ep, y_ep = torch.cat([z_tr, z_src[pick]]), torch.cat([y_tr, y_src[pick]])
        if members == 1:
            perm = torch.randperm(n, generator=generator)
        else:  # each member its own batch order (and below its own noise)
            perm = torch.stack([torch.randperm(n, generator=generator) for _ in range(members)])
        z, y = z_ep[perm], y_ep[perm]  # ([M,] Nt, 12), ([M,] Nt, 3) in this epoch's order
        if noise_z is not None:
            z = z + torch.randn(z.shape, generator=generator) * noise_z
        train_loss = engine.train_epoch(z, y, lr)
        engine.sync_to_model()
        record(epoch, lr, train_loss, time.perf_counter() - t_start)
        bar.set_postfix(train=f"{train_loss:.4f}", val=f"{history['val_loss'][-1]:.4f}")
        lines = progress and not on_tty and (epoch % 10 == 0 or epoch == cfg.epochs)
        log.log(logging.INFO if lines else logging.DEBUG, "epoch %d/%d lr %.5f train %.5f val %.5f",
                epoch, cfg.epochs, lr, train_loss, history["val_loss"][-1])  # fmt: skip
    return history


def set_normalisation_from(model: PolicyNet, x_train: np.ndarray, standardize: bool) -> None:
    """Input statistics of the training split (or the identity when not standardising),
    and its per-feature range when the model clips its inputs."""
    if model.args.clip_inputs:
        model.set_input_range(x_train.min(axis=0), x_train.max(axis=0))
    if standardize:
        model.set_normalisation(x_train.mean(axis=0), x_train.std(axis=0))
    else:
        model.set_normalisation(np.zeros(x_train.shape[1]), np.ones(x_train.shape[1]))
