"""``python -m training finetune BASE.pt DATA.npz --out MODEL.pt`` (transfer, SPEC.md section 7)

Continue training a pretrained policy on new data (e.g. expert flights of
another FDM, or a person's flights through a ground-station joystick). The network
architecture and its input standardisation come from the base checkpoint (its first
layer is tuned to them); the schedule, loss, split and noise come from ``--config``
(the paper's by default; the noise's sigma_k is taken over the new training split).
``--save-every 0,5,10,20,...`` keeps the policy at those epochs (0 = the base policy
unchanged, scored on the new data).

Levers against forgetting what the base policy knew (issue 20; docs/training.md,
"Retrain for a new aircraft"), each a config key under ``finetune:`` and a flag, all
off by default (and then the result is bit for bit what it was without them):

- ``--replay SOURCE.npz --replay-fraction F``: mix rows of the base policy's own
  dataset into every epoch (F of each epoch's rows), standardised with the base
  checkpoint's normalisation like the new data (``--replay base``: the dataset the
  base checkpoint names as its training data). A source dataset whose feature
  layout or statistics do not match the base checkpoint is refused.
- ``--anchor-l2sp ALPHA``: L2-SP, the penalty ALPHA/2 * sum ||w - w_base||^2 over the
  trained weights added to the loss (Li et al., ICML 2018).
- ``--lr-scale S``: every epoch's learning rate times S (``--lr`` sets it outright).
- ``--freeze-all-but-last K``: train only the last K linear layers (K = 1: a linear
  probe).

DAgger rounds on the new aircraft, starting from the base policy with that aircraft's
expert as the shadow, are ``python -m training dagger --base BASE.pt --aircraft NAME``
(docs/training.md).

The adopted recipe (dev seeds, docs/training.md "Transfer levers": F-15 156 m plain,
19 m adopted; heavy F-16 46 m, 13 m): DAgger on the new aircraft with every round's
fine-tune replaying 30 % of the base's rows (``dagger --base BASE.pt --aircraft NAME
--finetune-args '--replay base --replay-fraction 0.3'``); without a shadow expert,
``finetune BASE.pt NEW.npz --replay base --replay-fraction 0.3``. Keep the result only
if it flies better than BASE on the new aircraft (``training eval`` both, same seeds).
"""

from __future__ import annotations

import argparse
import hashlib
import logging
from pathlib import Path

import numpy as np
import torch

from common.config import to_dict
from common.errors import BcpilotError, ConfigError
from common.tlogcols import file_sha256

from .checkpoint import load_checkpoint
from .datafile import Dataset, DatasetError, load_dataset
from .fit import ReplayRows, set_determinism, split_dataset
from .model import PolicyNet
from .train import (
    add_common_arguments,
    check_base_fits,
    config_from_args,
    data_provenance,
    delay_record,
    normalisation_info,
    parse_epochs,
    run_fit,
)

log = logging.getLogger("training.finetune")

#: A replayed feature whose mean lies more than this many of the base's standard deviations
#: from the base's mean, or whose spread differs from the base's by more than this factor,
#: is not the data the base was standardised for (another unit, another layout).
REPLAY_MAX_MEAN_SHIFT = 3.0
REPLAY_MAX_STD_RATIO = 4.0


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = __doc__.split("\n\n", 1)[1]
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("base", help="pretrained checkpoint (MODEL.pt)")
    p.add_argument("data", help="dataset of the new task / FDM")
    add_common_arguments(p)
    p.add_argument("--freeze-all-but-last", type=int, metavar="K",
                   help="train only the last K linear layers (default: all)")  # fmt: skip
    p.add_argument("--replay", metavar="SOURCE.npz",
                   help="replay the base policy's own dataset (its kept rows, standardised "
                        "with the base's normalisation) while fine-tuning; 'base': the dataset "
                        "the base checkpoint was trained on; needs a fraction (config "
                        "finetune.replay.data)")  # fmt: skip
    p.add_argument("--replay-fraction", type=float, metavar="F",
                   help="share of each epoch's training rows drawn from the replayed data, "
                        "0 <= F < 1 (config finetune.replay.fraction; 0: off)")  # fmt: skip
    p.add_argument("--anchor-l2sp", type=float, metavar="ALPHA",
                   help="L2-SP: add ALPHA/2 * sum ||w - w_base||^2 over the trained weights "
                        "to the loss (config finetune.anchor_l2sp; 0: off)")  # fmt: skip
    p.add_argument("--lr-scale", type=float, metavar="S",
                   help="multiply every epoch's learning rate by S, e.g. 0.1 (config "
                        "finetune.lr_scale; default 1)")  # fmt: skip


def levers_from_args(args: argparse.Namespace) -> dict:
    """The config overrides of the lever flags given (none: the config's own)."""
    ft: dict = {}
    replay: dict = {}
    if args.replay is not None:
        replay["data"] = args.replay
    if args.replay_fraction is not None:
        replay["fraction"] = args.replay_fraction
    if replay:
        ft["replay"] = replay
    if args.anchor_l2sp is not None:
        ft["anchor_l2sp"] = args.anchor_l2sp
    if args.lr_scale is not None:
        ft["lr_scale"] = args.lr_scale
    return {"finetune": ft} if ft else {}


#: ``--replay base``: the dataset the base checkpoint names as its training data.
REPLAY_BASE = "base"


def replay_source(data: str, base: dict, base_path: str | Path) -> str:
    """The replay dataset's path: ``data`` itself, or for ``base`` the base checkpoint's own
    training dataset (ConfigError when it names none or the file is gone).

    A checkpoint names its dataset as the training command was given it, often relative to
    the folder it ran in. When that is not the same file from here (missing, or another
    content than the recorded sha256), the dataset is looked for beside the checkpoint: at
    every folder above the checkpoint, every tail of the recorded path (longest first), and
    a candidate counts only with the recorded content."""
    if data != REPLAY_BASE:
        return data
    rec = base.get("data") or {}
    named, sha = rec.get("dataset"), rec.get("dataset_sha256")
    if not named:
        raise ConfigError(f"--replay base: {base_path} names no training dataset; give the "
                          "source dataset's path")  # fmt: skip

    def same(p: Path) -> bool:
        return p.is_file() and (sha is None or file_sha256(p) == sha)

    given = Path(named)
    if same(given):
        return str(named)
    parts = given.parts[1:] if given.is_absolute() else given.parts
    tails = [Path(*parts[k:]) for k in range(len(parts))]
    for folder in Path(base_path).resolve().parents:
        for tail in tails:
            if same(folder / tail):
                log.info("--replay base: %s names %s; found it (same sha256) at %s",
                         base_path, named, folder / tail)  # fmt: skip
                return str(folder / tail)
    if given.is_file():
        log.warning("--replay base: %s is not the dataset %s trained on (its sha256 differs); "
                    "replaying it as named", named, base_path)  # fmt: skip
        return str(named)
    raise ConfigError(f"--replay base: {base_path} names its training dataset as {named!r}, "
                      "which is not a file here nor beside the checkpoint; give the source "
                      "dataset's path")  # fmt: skip


def load_replay(path: str | Path, base: dict, model: PolicyNet) -> tuple[ReplayRows, Dataset]:
    """The kept rows of the source dataset at ``path``, checked against the base checkpoint:
    the same feature spec and layout, and statistics that the base's normalisation fits.
    DatasetError naming what does not match."""
    ds = load_dataset(path)  # refuses another feature spec than this runtime's
    spec_d, spec_b = ds.meta.get("feature_spec") or {}, base.get("feature_spec") or {}
    diff = [k for k in sorted(set(spec_d) | set(spec_b)) if spec_d.get(k) != spec_b.get(k)]
    if diff:
        raise DatasetError(f"replay dataset {path}: feature spec differs from the base "
                           f"checkpoint's in {diff}")  # fmt: skip
    rows = ds.kept()
    x, u = np.asarray(rows["x"], float), np.asarray(rows["u"], float)
    args = model.args
    if x.ndim != 2 or x.shape[1] != args.n_inputs or u.ndim != 2 or u.shape[1] != args.n_outputs:
        raise DatasetError(f"replay dataset {path}: rows are x {x.shape[1:]}, u {u.shape[1:]}; "
                           f"the base network takes {args.n_inputs} inputs and gives "
                           f"{args.n_outputs} outputs")  # fmt: skip
    if len(x) == 0:
        raise DatasetError(f"replay dataset {path}: it keeps no rows")
    norm = base.get("normalisation") or {}
    if norm.get("standardize"):
        names = list(spec_b.get("names") or [f"x{i}" for i in range(x.shape[1])])
        mean_b = np.asarray(norm["mean"], float)
        std_b = np.asarray(norm["std"], float)
        std_b = np.where(std_b > 0, std_b, 1.0)
        shift = (x.mean(axis=0) - mean_b) / std_b
        std_r = x.std(axis=0)
        ratio = np.where(std_r > 0, std_r / std_b, np.inf)
        bad = [
            f"{names[i]} (mean {shift[i]:+.1f} base std from the base's, spread x{ratio[i]:.2g})"
            for i in range(len(names))
            if abs(shift[i]) > REPLAY_MAX_MEAN_SHIFT
            or not 1 / REPLAY_MAX_STD_RATIO <= ratio[i] <= REPLAY_MAX_STD_RATIO
        ]
        if bad:
            raise DatasetError(
                f"replay dataset {path} does not match the base checkpoint's normalisation: "
                + "; ".join(bad)
                + ". Replay the data the base policy was trained on (its checkpoint names "
                f"{(base.get('data') or {}).get('dataset')!r})"
            )
    else:
        log.info("the base checkpoint does not standardise its inputs: replayed rows are used "
                 "as they are")  # fmt: skip
    return ReplayRows(x=x, u=u), ds


def run(args: argparse.Namespace) -> int:
    extra = levers_from_args(args)
    if args.freeze_all_but_last is not None:
        extra["freeze_all_but_last"] = args.freeze_all_but_last
    try:
        cfg = config_from_args(args, extra)
        rp = cfg.finetune.replay
        if rp.data is not None and rp.fraction == 0:
            raise ConfigError(f"--replay {rp.data}: give the share of each epoch it fills, "
                              "--replay-fraction F (or finetune.replay.fraction)")  # fmt: skip
        if rp.fraction > 0 and rp.data is None:
            raise ConfigError("finetune.replay.fraction > 0 needs the source dataset: "
                              "--replay SOURCE.npz (or finetune.replay.data)")  # fmt: skip
        save_epochs = parse_epochs(args.save_every, cfg.epochs)
        model, base = load_checkpoint(args.base)
        ds = load_dataset(args.data)
        replay_path = None if rp.data is None else replay_source(rp.data, base, args.base)
        replay, replay_ds = (
            (None, None) if replay_path is None else load_replay(replay_path, base, model)
        )
        check_base_fits(ds, base, args.data, args.base)
        set_determinism(cfg.threads)
        split = split_dataset(ds, cfg)
    except (BcpilotError, DatasetError, ValueError) as exc:
        log.error("%s", exc)
        return 1
    n_layers = model.n_layers
    if cfg.freeze_all_but_last is not None and cfg.freeze_all_but_last > n_layers:
        log.error("--freeze-all-but-last %d: the network has only %d layers",
                  cfg.freeze_all_but_last, n_layers)  # fmt: skip
        return 1
    cfg_model = to_dict(cfg.model)
    if [cfg_model[k] for k in ("hidden", "activation", "output", "members")] != [
        model.args.to_dict()[k] for k in ("hidden", "activation", "output", "members")
    ]:
        log.warning("the config's model section differs from the base network; "
                    "fine-tuning keeps the base architecture %s", model.args.to_dict())  # fmt: skip
    model.train()
    gen = torch.Generator().manual_seed(cfg.seed)
    trained = "all layers" if cfg.freeze_all_but_last is None else (
        f"the last {cfg.freeze_all_but_last} of {n_layers} layers")  # fmt: skip
    levers = cfg.finetune.active
    log.info("fine-tuning %s (epoch %s) on %d samples, %s%s", args.base, base.get("epoch"),
             split.info["train"], trained,
             f"; levers: {', '.join(levers)}" if levers else "")  # fmt: skip
    data = data_provenance(args.data, ds, split)
    if replay is not None:
        data["replay"] = {
            "dataset": str(replay_path),
            "dataset_sha256": hashlib.sha256(Path(replay_path).read_bytes()).hexdigest(),
            "rows": len(replay.x),
            "fraction": rp.fraction,
            "dataset_counts": replay_ds.meta.get("counts"),
        }
    info = {
        "kind": "finetune",
        "feature_spec": base["feature_spec"],
        **delay_record(ds),
        "normalisation": normalisation_info(model, bool(base["normalisation"]["standardize"])),
        "train_config": to_dict(cfg),
        "config_file": args.config,
        "data": data,
        "base": {
            "path": str(args.base),
            "sha256": hashlib.sha256(Path(args.base).read_bytes()).hexdigest(),
            "epoch": base.get("epoch"),
            "kind": base.get("kind"),
            "data": base.get("data"),
            "base": base.get("base"),
        },
    }
    run_fit(model, split, cfg, info, generator=gen, out=Path(args.out), save_epochs=save_epochs,
            progress=not args.no_progress, plot=not args.no_plot, replay=replay)  # fmt: skip
    return 0
