"""``python -m training train DATA.npz --config configs/train/paper.yaml --out MODEL.pt``

Behaviour cloning from scratch (SPEC.md section 5): a fresh Xavier-initialised
network, inputs standardised with the training split's statistics, the paper's
schedule. Writes MODEL.pt, its numpy export MODEL.policy.npz, the loss history
MODEL.history.json and a loss plot MODEL.loss.png; ``--save-every 5,10,20``
also keeps MODEL.epoch005.pt (+ .policy.npz) etc. at those epochs (0 = the
initial weights).
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import math
from pathlib import Path

import torch

from common.config import to_dict
from common.errors import BcpilotError, ConfigError
from common.jsonio import write_json_atomic

from .checkpoint import policy_path_for, save_checkpoint
from .config import TrainConfig, load_train_config
from .datafile import Dataset, DatasetError, load_dataset
from .fit import SplitData, fit, set_determinism, set_normalisation_from, split_dataset
from .model import ModelArgs, PolicyNet

log = logging.getLogger("training.train")
DEFAULT_CONFIG = "configs/train/paper.yaml"


# ---------------------------------------------------------------------------
# Shared with finetune
# ---------------------------------------------------------------------------


def add_common_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, help="checkpoint to write (MODEL.pt)")
    p.add_argument(
        "--config", default=DEFAULT_CONFIG, help=f"training config (default {DEFAULT_CONFIG})"
    )
    p.add_argument("--save-every", default="",
                   help="comma-separated epochs to keep checkpoints at, e.g. 0,5,10,20,30")  # fmt: skip
    p.add_argument("--epochs", type=int, help="override the config's epochs")
    p.add_argument("--batch-size", type=int, help="override the config's batch size")
    p.add_argument("--lr", type=float, help="override the initial learning rate")
    p.add_argument("--seed", type=int, help="override the config's seed")
    p.add_argument("--split", choices=["random", "lap", "none"], help="override the split mode")
    p.add_argument("--engine", choices=["fast", "autograd"], help="override the optimiser engine")
    p.add_argument("--no-plot", action="store_true", help="do not write MODEL.loss.png")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def config_from_args(args: argparse.Namespace, extra: dict | None = None) -> TrainConfig:
    ov: dict = dict(extra or {})
    if args.epochs is not None:
        ov["epochs"] = args.epochs
    if args.batch_size is not None:
        ov["batch_size"] = args.batch_size
    if args.lr is not None:
        ov["optim"] = {"lr": args.lr}
    if args.seed is not None:
        ov["seed"] = args.seed
    if args.split is not None:
        ov["split"] = {"mode": args.split}
    if args.engine is not None:
        ov["engine"] = args.engine
    path = (
        None if args.config == DEFAULT_CONFIG and not Path(DEFAULT_CONFIG).exists() else args.config
    )
    return load_train_config(path, ov)


def parse_epochs(text: str, max_epoch: int) -> set[int]:
    try:
        epochs = {int(t) for t in text.split(",") if t.strip()}
    except ValueError as exc:
        raise ConfigError(f"--save-every: expected comma-separated integers, got {text!r}") from exc
    bad = sorted(e for e in epochs if not 0 <= e <= max_epoch)
    if bad:
        raise ConfigError(f"--save-every: epochs {bad} are outside 0..{max_epoch}")
    return epochs


def epoch_path(out: Path, epoch: int) -> Path:
    """MODEL.pt -> MODEL.epoch005.pt"""
    return out.with_name(f"{out.stem}.epoch{epoch:03d}{out.suffix or '.pt'}")


def data_provenance(path: str | Path, ds: Dataset, split: SplitData) -> dict:
    return {
        "dataset": str(path),
        "dataset_sha256": ds.meta["minari"]["sha256"]
        if "minari" in ds.meta
        else hashlib.sha256(Path(path).read_bytes()).hexdigest(),
        "dataset_counts": ds.meta.get("counts"),
        "sources": [
            {"path": s["path"], "sha256": s["sha256"], "track": s["track"]["name"]}
            for s in ds.meta.get("sources", [])
        ],
        "split": split.info,
    }


def perception_delay_of(ds: Dataset) -> float:
    """The perception delay a dataset's labels were paired for (``DatasetConfig``), s:
    what the trained policy must fly with (0 for older datasets and Minari ones)."""
    return float((ds.meta.get("config") or {}).get("perception_delay_s", 0.0))


def delay_record(ds: Dataset) -> dict:
    """The checkpoint's perception-delay keys for a dataset: ``perception_delay_s``, and
    ``perception_delay_interpolated: true`` only for a delay between two frames (every other
    checkpoint stays as it was before that existed)."""
    rec = {"perception_delay_s": perception_delay_of(ds)}
    if (ds.meta.get("config") or {}).get("perception_delay_interpolated"):
        rec["perception_delay_interpolated"] = True
    return rec


def check_base_fits(ds: Dataset, base: dict, data_name, base_name) -> None:
    """DatasetError unless the dataset ``ds`` pairs its labels as the checkpoint ``base``
    flies (the same perception delay, whole frames or between two) and has its feature
    spec: what a training that starts from ``base`` (``finetune``, ``train --init``) needs."""
    delay = perception_delay_of(ds)
    if delay != float(base.get("perception_delay_s", 0.0)):
        raise DatasetError(f"{data_name} pairs its labels for a perception delay of "
                           f"{delay} s and {base_name} flies with "
                           f"{float(base.get('perception_delay_s', 0.0))} s: build the "
                           "dataset with the base's perception_delay_s")  # fmt: skip
    interp = bool(delay_record(ds).get("perception_delay_interpolated"))
    if interp != bool(base.get("perception_delay_interpolated")):
        how = ("between two frames", "of whole frames")
        raise DatasetError(f"{data_name} pairs its labels with the state {how[not interp]} "
                           f"and {base_name} flies with the state {how[interp]}: build the "
                           "dataset with the base's perception_delay_interpolated")  # fmt: skip
    if ds.meta.get("feature_spec") != base.get("feature_spec"):
        raise DatasetError(f"{data_name} has feature spec "
                           f"{(ds.meta.get('feature_spec') or {}).get('version')!r} and "
                           f"{base_name} was trained on "
                           f"{(base.get('feature_spec') or {}).get('version')!r}: build the "
                           "dataset as the base's was (previous_stick)")  # fmt: skip


def load_training_data(data: str) -> Dataset:
    """A dataset file, or a Minari dataset: ``minari:ID`` or its folder (training.minari_io)."""
    from .minari_io import is_minari_source, minari_to_dataset

    return minari_to_dataset(data) if is_minari_source(data) else load_dataset(data)


def run_fit(
    model: PolicyNet,
    split: SplitData,
    cfg: TrainConfig,
    info: dict,
    *,
    generator: torch.Generator,
    out: Path,
    save_epochs: set[int],
    progress: bool,
    plot: bool,
    replay=None,
) -> dict:
    """fit() with checkpoints at ``save_epochs`` and at the end; returns the history.
    ``replay``: the source rows of fine-tuning's replay (``fit.ReplayRows``)."""

    def on_epoch(epoch: int, history: dict) -> None:
        if epoch in save_epochs:
            p = epoch_path(out, epoch)
            save_checkpoint(p, model, _ckpt_info(info, epoch, history))
            log.info("epoch %d: saved %s and %s", epoch, p, policy_path_for(p).name)

    history = fit(model, split, cfg, generator=generator, on_epoch=on_epoch, progress=progress,
                  replay=replay)  # fmt: skip
    save_checkpoint(out, model, _ckpt_info(info, cfg.epochs, history))
    write_json_atomic(out.with_name(out.stem + ".history.json"), history)
    if plot:
        plot_history(history, out.with_name(out.stem + ".loss.png"), title=out.stem)
    last = {k: history[k][-1] for k in ("train_loss", "train_clean_loss", "val_loss")}
    log.info("saved %s and %s after %d epochs: %s", out, policy_path_for(out).name, cfg.epochs,
             ", ".join(f"{k} {v:.4f}" for k, v in last.items()))  # fmt: skip
    return history


def _ckpt_info(info: dict, epoch: int, history: dict) -> dict:
    n = history["epoch"].index(epoch) + 1
    hist = {k: v[:n] for k, v in history.items()}
    loss = {k: _finite(hist[k][-1]) for k in ("train_loss", "train_clean_loss", "val_loss")}
    return dict(info, epoch=epoch, history=hist, loss=loss)


def _finite(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def plot_history(history: dict, path: Path, *, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    ep = history["epoch"][1:]
    for key, label in (("train_loss", "train (noisy, batches)"), ("train_clean_loss", "train"),
                       ("val_loss", "validation")):  # fmt: skip
        ax.plot(ep, history[key][1:], label=label)
    ax.set_xlabel("epoch")
    ax.set_ylabel("loss")
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp.png")
    fig.savefig(tmp, dpi=100)
    plt.close(fig)
    tmp.replace(path)


# ---------------------------------------------------------------------------
# train
# ---------------------------------------------------------------------------


def new_model(cfg: TrainConfig, split: SplitData, generator: torch.Generator) -> PolicyNet:
    m = cfg.model
    model = PolicyNet(
        ModelArgs(
            n_inputs=split.x_train.shape[1],  # 12, or 15 with the previous stick
            hidden=tuple(m.hidden),
            activation=m.activation,
            output=m.output,
            clip_inputs=m.clip_inputs,
            members=m.members,
        )
    )
    model.init_weights(kind=m.init, gain=m.init_gain, generator=generator)
    set_normalisation_from(model, split.x_train, m.standardize)
    return model


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("data", help="dataset file from `python -m training dataset`, or a Minari "
                   "dataset: minari:ID (in MINARI_DATASETS_PATH) or its folder")  # fmt: skip
    add_common_arguments(p)
    p.add_argument("--init", metavar="CKPT.pt",
                   help="warm start: begin from this checkpoint's weights instead of Xavier's "
                        "(the same architecture, feature spec and perception delay). The "
                        "inputs are standardised and clipped with this training split's "
                        "statistics, as from scratch, and the first layer is rewritten for "
                        "them, so the network starts as the checkpoint's function (inside both "
                        "input ranges); the schedule is the config's (--lr sets where it "
                        "starts). DAgger's warm-started rounds (dagger.warm_start_epochs)")  # fmt: skip


def warm_start(model: PolicyNet, init: str, ds: Dataset, data_name: str) -> dict:
    """``--init``: ``model`` (built for this split) takes the checkpoint's weights for its own
    input statistics (``PolicyNet.load_weights_restandardised``); the checkpoint's record."""
    from .checkpoint import load_checkpoint

    base_model, base = load_checkpoint(init)
    check_base_fits(ds, base, data_name, init)
    try:
        model.load_weights_restandardised(base_model)
    except ValueError as exc:
        raise ConfigError(f"--init {init}: {exc}: give a checkpoint of this config's "
                          "network") from exc  # fmt: skip
    return {
        "path": str(init),
        "sha256": hashlib.sha256(Path(init).read_bytes()).hexdigest(),
        "epoch": base.get("epoch"),
        "kind": base.get("kind"),
        "data": base.get("data"),
    }


def run(args: argparse.Namespace) -> int:
    try:
        cfg = config_from_args(args)
        if cfg.finetune.active:
            raise ConfigError(f"{args.config}: {', '.join(cfg.finetune.active)} set: these "
                              "levers apply to `python -m training finetune`, not to training "
                              "from scratch")  # fmt: skip
        save_epochs = parse_epochs(args.save_every, cfg.epochs)
        ds = load_training_data(args.data)
        set_determinism(cfg.threads)
        split = split_dataset(ds, cfg)
        gen = torch.Generator().manual_seed(cfg.seed)
        model = new_model(cfg, split, gen)
        init = None if args.init is None else warm_start(model, args.init, ds, args.data)
    except (BcpilotError, DatasetError, ValueError) as exc:
        log.error("%s", exc)
        return 1
    if init is not None:
        log.info("warm start from %s (epoch %s)", args.init, init["epoch"])
    log.info("training on %d samples, validating on %d (%s split)", split.info["train"],
             split.info["val"], split.info["mode"])  # fmt: skip
    info = {
        "kind": "train",
        "feature_spec": ds.meta["feature_spec"],
        **delay_record(ds),
        "normalisation": normalisation_info(model, cfg.model.standardize),
        "train_config": to_dict(cfg),
        "config_file": args.config,
        "data": data_provenance(args.data, ds, split),
        "base": None,
        **({} if init is None else {"init": init}),
    }
    run_fit(model, split, cfg, info, generator=gen, out=Path(args.out), save_epochs=save_epochs,
            progress=not args.no_progress, plot=not args.no_plot)  # fmt: skip
    return 0


def normalisation_info(model: PolicyNet, standardize: bool) -> dict:
    return {
        "standardize": standardize,
        "mean": model.input_mean.double().tolist(),
        "std": model.input_std.double().tolist(),
    }
