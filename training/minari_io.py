"""Minari datasets: demonstrations out (``export-minari``), a Minari dataset in (``train``).

    python -m training export-minari DATA.npz --dataset-id bcpilot/task1-expert-v0
    python -m training export-minari demo_*.tlog --dataset-id bcpilot/task1-expert-v0
    python -m training train minari:bcpilot/task1-expert-v0 --out model.pt

Export: tlogs go through the dataset builder (``training.dataset.build_dataset``, the same
StatePipeline as in flight) with mirroring and resampling off, so every row is a real
frame; a built dataset gives its raw rows (``mirrored`` False). Each flight (one
``(log_id, segment_id)``: a vehicle reset starts a new one) becomes one episode of T steps
from its N = T + 1 rows:

==============  ==========  ==============================================================
field           shape       meaning
==============  ==========  ==============================================================
observations    (T+1, 12)   the rows' states x, float32 (``envs.spaces``, the env's table)
actions         (T, 3)      the rows' labels u_0..u_{T-1}; the last row's label is dropped
                            (what it led to is not in the data)
rewards         (T,)        the environment's reward (``envs.reward.WaypointReward``) over
                            the rows' position estimates and waypoint counts
terminations    (T,)        True on the last step if the flight left the altitude band
                            (the environment's rule; the episode is cut at that row)
truncations     (T,)        True on the last step otherwise (the flight ended: its goal,
                            its time limit, a reset)
infos           (T+1, ...)  ``t_s``, ``waypoint_k``, ``lap_id`` (int), ``position_enu_m``
==============  ==========  ==============================================================

On bcpilot's tracks every crash leaves the altitude band first (the floor is 30 m above
ground, the band ends 600 m below the waypoints), so a crashed flight ends terminated.
The dataset's metadata holds ``bcpilot``: the feature spec (``FEATURE_VERSION``), the
aircraft, the tracks, the reward weights and the source files. With a task (``--task``, or
tracks that are one of task1..3) it also names the environment, so
``dataset.recover_environment()`` makes ``bcpilot/Waypoints-v0`` for it.

The dataset is written under a temporary root and moved into ``MINARI_DATASETS_PATH``
(default ~/.minari/datasets) only when complete: an existing dataset of that id is left
alone (or, with ``--overwrite``, replaced whole), never half-written.

Import: a Minari dataset with this observation and action space (any other is refused,
naming both) becomes a dataset in memory, one row per step (x_t, u_t), all rows kept; a
dataset that records another feature version is refused, one that records none is taken
as the paper's state with a warning. Mirroring and resampling are dataset-building steps
(``python -m training dataset``) and are not applied to it.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import hashlib
import json
import logging
import os
import shutil
import sys
import tempfile
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from common.config import to_dict
from common.errors import BcpilotError
from common.trackfile import load_track
from flightmath.features import (
    FEATURE_VERSION,
    feature_spec,
    feature_spec_mismatch,
    uses_previous_stick,
)
from flightmath.tracks import Track

from .config import load_dataset_config
from .datafile import Dataset, DatasetError, load_dataset
from .dataset import DEFAULT_CONFIG, build_dataset
from .samples import concat_columns, empty_columns

log = logging.getLogger("training.minari")
MINARI_PREFIX = "minari:"
#: Control frame of the bridge's telemetry (the state's rate), s.
FRAME_S = 0.1
#: Tracks closer than this to a task's waypoints are that task, m.
SAME_TRACK_M = 5.0


class MinariIOError(DatasetError):
    """A Minari dataset cannot be written or read as bcpilot data (the message says why)."""


def _minari():
    try:
        import minari
    except ModuleNotFoundError as exc:
        raise MinariIOError(f"Minari is not installed ({exc}): pip install -e '.[gym]'") from exc
    return minari


# ---------------------------------------------------------------------------
# Rows -> episodes
# ---------------------------------------------------------------------------


def track_of_source(source: dict) -> Track:
    """The track a dataset source was flown on, from its metadata (dataset.track_for_log)."""
    t = source["track"]
    return Track(name=t["name"], waypoints_enu=np.asarray(t["waypoints_enu_m"], float),
                 closed=bool(t["closed"]), leg_m=float(t["leg_m"]))  # fmt: skip


def episodes_from_rows(
    columns: dict[str, np.ndarray], meta: dict, reward_config=None
) -> list[dict]:
    """One episode per flight of a dataset's raw rows (module docstring), as dicts of
    Minari's EpisodeBuffer fields plus ``source`` (log path), ``segment_id`` and ``track``."""
    from envs.reward import WaypointReward, departure
    from envs.spaces import to_observation

    raw = (
        np.flatnonzero(~columns["mirrored"])
        if "mirrored" in columns
        else np.arange(len(columns["x"]))
    )
    flights: dict[tuple[int, int], list[int]] = {}
    for i in raw.tolist():
        flights.setdefault((int(columns["log_id"][i]), int(columns["segment_id"][i])), []).append(i)
    out = []
    for (log_id, seg_id), idx in flights.items():
        rows = np.asarray(idx)[np.argsort(columns["t_s"][idx], kind="stable")]
        source = meta["sources"][log_id]
        track = track_of_source(source)
        pos, k = columns["position_enu_m"][rows], columns["waypoint_k"][rows]
        end = next((j for j in range(1, len(rows)) if departure(pos[j][2], track)), None)
        if end is not None:
            rows, pos, k = rows[: end + 1], pos[: end + 1], k[: end + 1]
        if len(rows) < 2:
            log.warning(
                "%s segment %d: %d row(s), no step: skipped", source["path"], seg_id, len(rows)
            )
            continue
        reward = WaypointReward(track, reward_config)
        reward.start(pos[0], int(k[0]))
        n_steps = len(rows) - 1
        rewards = np.array([reward.step(pos[j], int(k[j]), ended=end is not None and j == n_steps).reward
                            for j in range(1, len(rows))])  # fmt: skip
        last = np.zeros(n_steps, dtype=bool)
        last[-1] = True
        out.append({
            "observations": to_observation(columns["x"][rows]),  # (T+1, 12)
            "actions": columns["u"][rows[:-1]].astype(np.float32),  # (T, 3)
            "rewards": rewards,  # (T,)
            "terminations": last & (end is not None),
            "truncations": last & (end is None),
            "infos": {
                "t_s": columns["t_s"][rows],
                "waypoint_k": columns["waypoint_k"][rows].astype(np.int64),
                "lap_id": columns["lap_id"][rows].astype(np.int64),
                "position_enu_m": columns["position_enu_m"][rows],
            },
            "source": source["path"],
            "segment_id": seg_id,
            "track": track,
        })  # fmt: skip
    return out


def task_of_track(track: Track) -> str | None:
    """task1..3 when ``track`` has that task's waypoints (within SAME_TRACK_M), else None."""
    from envs.tasks import track_file

    from .experiments.evaluate import TASKS

    for task in TASKS:
        ref, _ = load_track(track_file(task))
        if (ref.closed == track.closed and ref.waypoints_enu.shape == track.waypoints_enu.shape
                and np.all(np.abs(ref.waypoints_enu - track.waypoints_enu) <= SAME_TRACK_M)):  # fmt: skip
            return task
    return None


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
# Reading
# ---------------------------------------------------------------------------


def is_minari_source(data: str) -> bool:
    """``minari:ID`` or a Minari dataset's folder (holding data/metadata.json or metadata.json)."""
    p = Path(data)
    return (
        data.startswith(MINARI_PREFIX)
        or (p / "data" / "metadata.json").is_file()
        or (p / "metadata.json").is_file()
    )


def open_minari(data: str):
    """The MinariDataset behind ``minari:ID`` (in MINARI_DATASETS_PATH) or a folder."""
    minari = _minari()
    try:
        if data.startswith(MINARI_PREFIX):
            return minari.load_dataset(data[len(MINARI_PREFIX) :])
        p = Path(data)
        return minari.MinariDataset(p / "data" if (p / "data").is_dir() else p)
    except (FileNotFoundError, ValueError, KeyError, OSError) as exc:
        raise MinariIOError(f"{data}: not a readable Minari dataset: {exc}") from exc


def _folder_sha256(folder: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(p for p in folder.rglob("*") if p.is_file()):
        h.update(f.relative_to(folder).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def minari_to_dataset(data: str) -> Dataset:
    """A Minari dataset as a training dataset in memory (module docstring)."""
    from envs.spaces import space_mismatch

    mds = open_minari(data)
    bad = space_mismatch(mds.observation_space, mds.action_space)
    if bad:
        raise MinariIOError(
            f"{data}: {bad}; bcpilot trains on the 12-D state and 3 sticks (docs/gym.md)"
        )
    ours = mds.storage.metadata.get("bcpilot") or {}
    if ours.get("feature_spec") is not None:
        diff = feature_spec_mismatch(ours["feature_spec"])
        if diff:
            raise MinariIOError(f"{data}: feature spec mismatch: {diff}")
    else:
        log.warning("%s records no bcpilot feature spec: its observations are taken to be %s",
                    data, FEATURE_VERSION)  # fmt: skip
    parts = []
    for i, ep in enumerate(mds.iterate_episodes()):
        x, u = np.asarray(ep.observations, float), np.asarray(ep.actions, float)
        n = len(u)
        if x.shape != (n + 1, 12) or not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
            raise MinariIOError(f"{data}: episode {ep.id}: observations {x.shape} for {n} actions, "
                                "or non-finite values")  # fmt: skip
        if np.any(np.abs(u) > 1.0):
            raise MinariIOError(f"{data}: episode {ep.id}: actions outside [-1, 1] "
                                f"(max |u| {np.abs(u).max():.3f})")  # fmt: skip
        infos = ep.infos or {}
        cols = empty_columns(n)
        cols["x"][:], cols["u"][:] = x[:n], u
        cols["t_s"][:] = np.asarray(infos.get("t_s", np.arange(n + 1) * FRAME_S))[:n]
        cols["label_t_s"][:] = cols["t_s"]
        for key in ("waypoint_k", "lap_id", "position_enu_m"):
            if key in infos:
                cols[key][:] = np.asarray(infos[key])[:n]
        cols["log_id"][:] = i
        parts.append(cols)
    columns = concat_columns(parts)
    n = len(columns["x"])
    if n == 0:
        raise MinariIOError(f"{data}: no steps to train on")
    columns.update(
        mirrored=np.zeros(n, bool), kept=np.ones(n, bool), twin_of=np.full(n, -1, np.int64)
    )
    digest = _folder_sha256(Path(mds.storage.data_path))
    tracks = ", ".join(ours.get("tracks") or []) or "unknown"
    meta = {
        "feature_spec": feature_spec(),
        "minari": {
            "dataset_id": mds.spec.dataset_id,
            "sha256": digest,
            "total_episodes": mds.total_episodes,
            "total_steps": mds.total_steps,
            "bcpilot": ours,
        },  # fmt: skip
        "sources": [{"path": data, "sha256": digest, "track": {"name": tracks}}],
        "counts": {"raw_samples": n, "after_resample": n, "after_mirror": n, "rows": n},
    }
    return Dataset(columns=columns, meta=meta)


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
