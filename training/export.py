"""``python -m training export MODEL.pt [--out MODEL.policy.npz]``

Writes the numpy policy file (``common.policy_file``) the companion flies with
``--pilot bc:PATH``. Training already writes one next to every checkpoint;
this re-exports, e.g. after copying a checkpoint or to another path.
"""

from __future__ import annotations

import argparse
import logging

from common.errors import BcpilotError
from common.policy_file import load_policy_file

from .checkpoint import export_policy, load_checkpoint, policy_path_for

log = logging.getLogger("training.export")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("checkpoint", help="checkpoint from train/finetune (MODEL.pt)")
    p.add_argument("--out", help="policy file to write (default: MODEL.policy.npz beside it)")


def run(args: argparse.Namespace) -> int:
    out = args.out or policy_path_for(args.checkpoint)
    try:
        model, ckpt = load_checkpoint(args.checkpoint)
        export_policy(model, ckpt, out, checkpoint_path=args.checkpoint)
        load_policy_file(out)  # the companion's loader must accept it
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    log.info("exported %s (epoch %s) to %s", args.checkpoint, ckpt.get("epoch"), out)
    return 0
