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
alone (or, with ``--overwrite``, replaced whole), never half-written
(``training.minari_export``: the writing and the command).

Import: a Minari dataset with this observation and action space (any other is refused,
naming both) becomes a dataset in memory, one row per step (x_t, u_t), all rows kept; a
dataset that records another feature version is refused, one that records none is taken
as the paper's state with a warning. Mirroring and resampling are dataset-building steps
(``python -m training dataset``) and are not applied to it.
"""

from __future__ import annotations

import hashlib
import logging
from pathlib import Path

import numpy as np

from common.trackfile import load_track
from flightmath.features import FEATURE_VERSION, feature_spec, feature_spec_mismatch
from flightmath.tracks import Track

from .datafile import Dataset, DatasetError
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
