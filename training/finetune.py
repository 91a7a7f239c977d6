"""``python -m training finetune BASE.pt DATA.npz --out MODEL.pt`` (transfer, SPEC.md section 7)

Continue training a pretrained policy on new data (e.g. expert flights of
another FDM). The network architecture and its input standardisation come from
the base checkpoint (its first layer is tuned to them); the schedule, loss,
split and noise come from ``--config`` (the paper's by default; the noise's
sigma_k is taken over the new training split). The whole network trains by
default; ``--freeze-all-but-last K`` trains only the last K linear layers.
``--save-every 0,5,10,20,...`` keeps the policy at those epochs (0 = the base
policy unchanged, scored on the new data).
"""

from __future__ import annotations

import argparse
import hashlib
import logging
from pathlib import Path

import torch

from common.config import to_dict
from common.errors import BcpilotError

from .checkpoint import load_checkpoint
from .datafile import DatasetError, load_dataset
from .fit import set_determinism, split_dataset
from .train import (
    add_common_arguments,
    config_from_args,
    data_provenance,
    normalisation_info,
    parse_epochs,
    run_fit,
)

log = logging.getLogger("training.finetune")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("base", help="pretrained checkpoint (MODEL.pt)")
    p.add_argument("data", help="dataset of the new task / FDM")
    add_common_arguments(p)
    p.add_argument("--freeze-all-but-last", type=int, metavar="K",
                   help="train only the last K linear layers (default: all)")  # fmt: skip


def run(args: argparse.Namespace) -> int:
    extra = {}
    if args.freeze_all_but_last is not None:
        extra["freeze_all_but_last"] = args.freeze_all_but_last
    try:
        cfg = config_from_args(args, extra)
        save_epochs = parse_epochs(args.save_every, cfg.epochs)
        model, base = load_checkpoint(args.base)
        ds = load_dataset(args.data)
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
    log.info("fine-tuning %s (epoch %s) on %d samples, %s", args.base, base.get("epoch"),
             split.info["train"], trained)  # fmt: skip
    info = {
        "kind": "finetune",
        "feature_spec": base["feature_spec"],
        "normalisation": normalisation_info(model, bool(base["normalisation"]["standardize"])),
        "train_config": to_dict(cfg),
        "config_file": args.config,
        "data": data_provenance(args.data, ds, split),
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
            progress=not args.no_progress, plot=not args.no_plot)  # fmt: skip
    return 0
