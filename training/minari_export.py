"""``python -m training export-minari``: demonstrations written as a Minari dataset.

The episodes and the dataset's layout are ``training.minari_io``'s (its docstring); the
dataset is written under a temporary root and moved into place only when complete.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import shutil
import sys
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path

from common.config import to_dict
from common.errors import BcpilotError
from flightmath.features import FEATURE_VERSION, feature_spec, uses_previous_stick

from .config import load_dataset_config
from .datafile import load_dataset
from .dataset import DEFAULT_CONFIG, build_dataset
from .minari_io import FRAME_S, MinariIOError, _minari, episodes_from_rows, log, task_of_track

# ---------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------


@contextlib.contextmanager
def _datasets_root(path: Path) -> Iterator[None]:
    """Minari reads MINARI_DATASETS_PATH at each call: point it at ``path`` meanwhile."""
    old = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = old


def write_minari_dataset(
    dataset_id: str,
    episodes: list[dict],
    *,
    bcpilot_meta: dict,
    task: str | None,
    aircraft: str,
    overwrite: bool = False,
    algorithm_name: str | None = None,
    author: str | None = None,
    description: str | None = None,
) -> Path:
    """Write ``episodes`` as Minari dataset ``dataset_id`` (module docstring); its folder."""
    minari = _minari()
    import gymnasium as gym
    from minari.data_collector import EpisodeBuffer
    from minari.dataset.minari_dataset import parse_dataset_id
    from minari.namespace import create_namespace, list_local_namespaces
    from minari.storage import get_dataset_path

    import envs
    from envs.spaces import action_space, observation_space

    if not episodes:
        raise MinariIOError(
            f"{dataset_id}: no episode to write (every flight had fewer than 2 rows)"
        )
    try:
        namespace = parse_dataset_id(dataset_id)[0]
    except Exception as exc:  # minari raises ValueError / re.error on a malformed id
        raise MinariIOError(f"dataset id {dataset_id!r}: {exc}") from exc
    final = get_dataset_path(dataset_id)
    if final.exists() and not overwrite:
        raise MinariIOError(
            f"Minari dataset {dataset_id} exists at {final}: pass --overwrite to replace it"
        )
    env_spec = None
    if task is not None:
        env_spec = dataclasses.replace(
            gym.spec(envs.ENV_ID), kwargs={"task": task, "aircraft": aircraft}
        )
    buffers = [EpisodeBuffer(id=i, observations=e["observations"], actions=e["actions"],
                             rewards=e["rewards"], terminations=e["terminations"],
                             truncations=e["truncations"], infos=e["infos"])
               for i, e in enumerate(episodes)]  # fmt: skip
    root = get_dataset_path()
    tmp_root = Path(tempfile.mkdtemp(prefix=".bcpilot-minari-", dir=root.parent))
    try:
        with _datasets_root(tmp_root), warnings.catch_warnings():
            # minari's advice to name a permalink, an author and an email: metadata we lack
            warnings.filterwarnings("ignore", message=".* is set to None", category=UserWarning)
            warnings.filterwarnings("ignore", message="env_spec is None", category=UserWarning)
            # env=None: minari would make the environment (a JSBSim vehicle) only to read its
            # spaces; the spec goes into the metadata below, for recover_environment()
            try:
                ds = minari.create_dataset_from_buffers(
                    dataset_id, buffers, env=None, observation_space=observation_space(),
                    action_space=action_space(), algorithm_name=algorithm_name,
                    author=author, description=description, requirements=["bcpilot[gym]"],
                )  # fmt: skip
            except (ValueError, AssertionError) as exc:  # minari checks by assert, too
                raise MinariIOError(f"Minari refused dataset {dataset_id}: {exc}") from exc
            extra = {"bcpilot": bcpilot_meta}
            if env_spec is not None:
                extra["env_spec"] = env_spec.to_json()
            ds.storage.update_metadata(extra)
        if namespace is not None and namespace not in list_local_namespaces():
            create_namespace(namespace)
        final.parent.mkdir(parents=True, exist_ok=True)
        old = final.with_name(f".{final.name}.replaced-{os.getpid()}") if final.exists() else None
        if old is not None:
            os.replace(final, old)
        try:
            os.replace(tmp_root / dataset_id, final)
        except BaseException:
            if old is not None:
                os.replace(old, final)  # the previous dataset back in place
            raise
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        shutil.rmtree(tmp_root, ignore_errors=True)
    return final


def export(
    inputs: list[str],
    dataset_id: str,
    *,
    aircraft: str = "f16",
    task: str | None = None,
    track_file: str | None = None,
    config: str | None = None,
    labels: str | None = None,
    overwrite: bool = False,
    algorithm_name: str | None = None,
    author: str | None = None,
    description: str | None = None,
    progress: bool = True,
) -> dict:
    """A built dataset (one ``.npz``) or tlogs -> Minari dataset ``dataset_id``; a summary."""
    from envs.reward import RewardConfig

    if len(inputs) == 1 and inputs[0].endswith(".npz"):
        ds = load_dataset(inputs[0])
        columns, meta = ds.columns, ds.meta
    elif any(p.endswith(".npz") for p in inputs):
        raise MinariIOError(f"give one dataset file (.npz) or telemetry logs, not both: {inputs}")
    else:
        overrides = {"mirror": {"enabled": False}, "resample": {"enabled": False}}
        if labels:
            overrides["labels"] = labels
        cfg = load_dataset_config(config, overrides)
        columns, meta = build_dataset(inputs, cfg, track_file=track_file, progress=progress)
    if uses_previous_stick(meta.get("feature_spec") or {}):
        raise MinariIOError("a dataset built with previous_stick (15 inputs) has no place in "
                            "the Gymnasium observation space (the 12-D state): export one "
                            "built without it")  # fmt: skip
    episodes = episodes_from_rows(columns, meta, RewardConfig())
    tracks = {e["track"].name: e["track"] for e in episodes}
    if task is None:
        found = {task_of_track(t) for t in tracks.values()}
        task = found.pop() if len(found) == 1 else None
    bcpilot_meta = {
        "feature_spec": feature_spec(),
        "feature_version": FEATURE_VERSION,
        "aircraft": aircraft,
        "task": task,
        "tracks": sorted(tracks),
        "frame_s": FRAME_S,
        "reward": to_dict(RewardConfig()),
        "inputs": [str(p) for p in inputs],
        "sources": [
            {"path": s["path"], "sha256": s["sha256"], "track": s["track"]["name"]}
            for s in meta.get("sources", [])
        ],  # fmt: skip
        "episodes": [
            {
                "source": e["source"],
                "segment_id": e["segment_id"],
                "track": e["track"].name,
                "steps": len(e["rewards"]),
                "terminated": bool(e["terminations"][-1]),
            }
            for e in episodes
        ],  # fmt: skip
    }
    path = write_minari_dataset(dataset_id, episodes, bcpilot_meta=bcpilot_meta, task=task,
                                aircraft=aircraft, overwrite=overwrite,
                                algorithm_name=algorithm_name, author=author,
                                description=description)  # fmt: skip
    return {"dataset_id": dataset_id, "path": str(path), "episodes": len(episodes),
            "steps": int(sum(len(e["rewards"]) for e in episodes)), "task": task,
            "tracks": sorted(tracks)}  # fmt: skip


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Write demonstrations (telemetry logs, or a dataset built from them) as a Minari "
        "dataset: one episode per flight, with the environment's reward (docs/gym.md). "
        "It goes to MINARI_DATASETS_PATH (default ~/.minari/datasets)."
    )
    p.add_argument("inputs", nargs="+", help="one dataset file (.npz) or telemetry logs (.tlog)")
    p.add_argument("--dataset-id", required=True,
                   help="Minari id NAMESPACE/NAME-vN, e.g. bcpilot/task1-expert-v0")  # fmt: skip
    p.add_argument(
        "--aircraft",
        default="f16",
        help="aircraft the flights were flown on (metadata; default f16)",
    )
    p.add_argument("--task", help="task1..3 or a track file: the environment recorded for "
                   "recover_environment() (default: the flights' track, if it is a task)")  # fmt: skip
    p.add_argument("--track", help="logs only: track file instead of the logs' mission")
    p.add_argument("--config", default=DEFAULT_CONFIG,
                   help=f"logs only: dataset config (default {DEFAULT_CONFIG}; mirroring and "
                   "resampling are always off)")  # fmt: skip
    p.add_argument("--labels", choices=["rc", "shadow", "auto"], help="logs only: label source")
    p.add_argument("--algorithm-name", help="Minari metadata: who or what flew (e.g. expert)")
    p.add_argument("--author", help="Minari metadata: author")
    p.add_argument("--description", help="Minari metadata: free text")
    p.add_argument(
        "--overwrite", action="store_true", help="replace an existing dataset of this id"
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    config = (
        None if args.config == DEFAULT_CONFIG and not Path(DEFAULT_CONFIG).exists() else args.config
    )
    try:
        summary = export(
            args.inputs, args.dataset_id, aircraft=args.aircraft, task=args.task,
            track_file=args.track, config=config, labels=args.labels, overwrite=args.overwrite,
            algorithm_name=args.algorithm_name, author=args.author,
            description=args.description, progress=not args.no_progress,
        )  # fmt: skip
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    log.info("wrote Minari dataset %s: %d episodes, %d steps, at %s", summary["dataset_id"],
             summary["episodes"], summary["steps"], summary["path"])  # fmt: skip
    json.dump(summary, sys.stdout)
    sys.stdout.write("\n")
    return 0
