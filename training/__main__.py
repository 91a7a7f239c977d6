"""``python -m training SUBCOMMAND ...``: the training-side processes.

Each subcommand lives in its own module exposing ``add_arguments(parser)`` and
``run(args) -> int``; modules are imported only when their subcommand runs, so
``--help`` and unrelated subcommands never pay for (or break on) the others.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys

#: subcommand -> (module, one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "record": ("training.record", "record any MAVLink stream to a tlog (crash-safe)"),
    "dataset": ("training.dataset", "telemetry logs -> state/action dataset (.npz)"),
    "train": ("training.train", "behaviour-clone a policy from a dataset"),
    "finetune": ("training.finetune", "continue training a policy on new data (transfer)"),
    "export": ("training.export", "checkpoint -> numpy policy file the companion flies"),
    "export-minari": (
        "training.minari_export",
        "logs or a dataset -> a Minari dataset (docs/gym.md)",
    ),
    "eval": ("training.experiments.evaluate", "fly a policy on the bridge and score it"),
    "dagger": ("training.experiments.dagger", "DAgger: fly, relabel by a shadow expert, retrain"),
    "study": ("training.experiments.study", "reliability over demonstration sets and seeds"),
    "demo": ("training.experiments.demo", "the end-to-end demonstration"),
    "likeness-calibrate": (
        "training.experiments.calibrate",
        "the likeness figures on known pilots: the expert against its variants",
    ),
    "likeness-curve": (
        "training.experiments.tradeoff",
        "a lever's trade-off curve: completion and likeness figures of study rows per setting",
    ),
}


def _load(name: str):
    module_name = SUBCOMMANDS[name][0]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name != module_name:
            raise  # a dependency is missing: show the real error
        return None
    return module


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(
        prog="python -m training",
        description="bcpilot training: record logs, build datasets, train and export policies.",
    )
    parser.add_argument("-v", "--verbose", action="store_true", help="debug logging")
    sub = parser.add_subparsers(dest="command", metavar="SUBCOMMAND")
    sub.required = True
    # Only the chosen subcommand's module is imported; the others get a stub parser.
    chosen = next((a for a in argv if not a.startswith("-")), None)
    module = None
    for name, (module_name, help_) in SUBCOMMANDS.items():
        sp = sub.add_parser(name, help=help_, description=help_)
        if name != chosen:
            continue
        module = _load(name)
        if module is None:
            print(
                f"python -m training: error: subcommand {name!r} is not available in this "
                f"build: its module {module_name} does not exist yet",
                file=sys.stderr,
            )
            return 1
        module.add_arguments(sp)
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.DEBUG if args.verbose else logging.INFO,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    return int(module.run(args))


if __name__ == "__main__":
    sys.exit(main())
