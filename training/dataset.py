"""``python -m training dataset LOGS... --out DATA.npz``: telemetry logs -> dataset.

Per log: read the vehicle's messages (``logread``: decoded once into columns, cached
beside the tlog as ``<log>.columns.npz``), rebuild the track from the
mission in the log (or ``--track``), rebuild the 10 Hz state and label it
(``samples``); then over all logs: resample and mirror (``preprocess``), and
write the dataset atomically with its metadata (``datafile``).
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import json
import logging
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
from tqdm import tqdm

from common.atomic import atomic_write
from common.config import to_dict
from common.errors import BcpilotError, LinkError, LogFormatError
from common.jsonio import write_json_atomic
from common.mav import items_to_mission
from common.trackfile import load_track
from flightmath.features import feature_spec
from flightmath.geo import GeoOrigin
from flightmath.mission import track_from_mission
from flightmath.sticks import RcCalibration
from flightmath.tracks import Track, TrackError

from .config import DatasetConfig, load_dataset_config
from .datafile import save_dataset
from .logread import VehicleLog, read_vehicle_log, require_telemetry
from .preprocess import mirror_rows, resample_mask
from .samples import SegmentSamples, concat_columns, delay_states, segment_samples

log = logging.getLogger("training.dataset")
DEFAULT_CONFIG = "configs/train/preprocess.yaml"


def track_for_log(vlog: VehicleLog, track_file: str | None) -> tuple[Track, GeoOrigin, dict]:
    """The log's track, its geodetic origin, and a description of where it came from."""
    mission_track = mission_origin = None
    if vlog.mission_items:
        try:
            # The companion's frame: the vehicle's EKF origin, and the d it flew with.
            ekf = vlog.ekf_origin
            mission_track, mission_origin = track_from_mission(
                items_to_mission(vlog.mission_items),
                name=f"mission:{vlog.path.name}",
                frame_origin=GeoOrigin(ekf[0], ekf[1]) if ekf is not None else None,
                leg_m=vlog.leg_m,
            )
        except (LinkError, TrackError) as exc:
            if track_file is None:
                raise LogFormatError(
                    f"{vlog.path}: the mission in the log is unusable: {exc}"
                ) from exc
    if track_file is not None:
        track, origin = load_track(track_file)
        if mission_track is not None and not _same_track(track, mission_track):
            log.warning("%s: --track %s differs from the mission in the log; using --track",
                        vlog.path, track_file)  # fmt: skip
        source = f"track file {track_file}"
    elif mission_track is not None:
        track, origin, source = mission_track, mission_origin, "mission in the log"
    else:
        raise LogFormatError(
            f"{vlog.path}: no complete mission download (MISSION_COUNT + MISSION_ITEM_INT "
            "seq 0..N-1 from the vehicle) in the log, and no --track given"
        )
    info = {
        "name": track.name,
        "source": source,
        "n_waypoints": track.n_waypoints,
        "closed": track.closed,
        "leg_m": track.leg_m,
        "leg_m_source": "track file"
        if track_file is not None
        else ("the companion's BC_LEG_M" if vlog.leg_m is not None else "shortest mission leg"),
        "waypoints_enu_m": track.waypoints_enu.round(3).tolist(),
        "origin": {"lat_deg": origin.lat_deg, "lon_deg": origin.lon_deg},
        "ekf_origin": vlog.ekf_origin,
    }
    return track, origin, info


def _same_track(a: Track, b: Track, tol_m: float = 1.0) -> bool:
    return (
        a.n_waypoints == b.n_waypoints
        and a.closed == b.closed
        and bool(np.all(np.abs(a.waypoints_enu - b.waypoints_enu) < tol_m))
    )


def build_dataset(
    log_paths: list[str | Path],
    cfg: DatasetConfig,
    *,
    track_file: str | None = None,
    progress: bool = True,
    decoder: str = "columns",
) -> tuple[dict[str, np.ndarray], dict]:
    """(columns, meta) of the dataset built from ``log_paths`` (see module docstring).
    ``decoder``: how each tlog is read (``logread.read_vehicle_log``): "columns", decoded
    once and cached beside the tlog, or "pymavlink", the reference (the same dataset)."""
    if not log_paths:
        raise LogFormatError("no logs given")
    parts, sources = [], []
    bar = progress and sys.stderr.isatty()  # no tqdm at all without a bar (its lock costs)
    for log_id, path in enumerate(tqdm(log_paths, desc="logs", unit="log") if bar else log_paths):
        vlog = read_vehicle_log(
            path,
            vehicle_system=cfg.vehicle_system,
            vehicle_component=cfg.vehicle_component,
            reset_backjump_s=cfg.reset_backjump_s,
            shadow_manual_sysid=cfg.shadow_manual_sysid,
            decoder=decoder,
        )
        require_telemetry(vlog, vehicle_system=cfg.vehicle_system)
        track, origin, track_info = track_for_log(vlog, track_file)
        ned_offset = vlog.ned_origin_offset(origin)
        try:  # labels map back through the RCn_* the vehicle reported (in the tlog)
            rc_cal = RcCalibration.from_params(vlog.params)
        except ValueError as exc:
            raise LogFormatError(f"{path}: the vehicle's RC calibration in the log: {exc}") from exc
        counts = dict(vlog.counts)
        for ss in log_samples(vlog, track, cfg, ned_offset, rc_cal, cache=decoder == "columns"):
            ss.columns["log_id"][:] = log_id
            for k, v in ss.counts.items():
                counts[k] = max(counts.get(k, 0), v) if k == "max_gap_s" else counts.get(k, 0) + v
            cols, dropped = delay_states(ss.columns, cfg.perception_delay_s,
                                         interpolated=cfg.perception_delay_interpolated)  # fmt: skip
            parts.append(cols)
            if cfg.perception_delay_s:
                counts["samples"] -= dropped
                counts["no_delayed_state"] = counts.get("no_delayed_state", 0) + dropped
        counts["segments"] = len(vlog.segments)
        if counts.get("gaps_over_1s"):
            log.warning("%s: %d gaps of more than 1 s between frames (longest %.1f s): "
                        "telemetry was lost", path, counts["gaps_over_1s"], counts["max_gap_s"])  # fmt: skip
        if vlog.counts["bad_frames"] or vlog.counts["unreadable_frames"]:
            log.warning("%s: skipped %d corrupt and %d unreadable frames", path,
                        vlog.counts["bad_frames"], vlog.counts["unreadable_frames"])  # fmt: skip
        log.info("%s: %d segments, %d frames, %d samples", path, counts["segments"],
                 counts.get("frames", 0), counts.get("samples", 0))  # fmt: skip
        sources.append(
            {
                "path": str(path),
                "sha256": vlog.sha256,
                "size_bytes": vlog.size_bytes,
                "track": track_info,
                "counts": counts,
            }
        )
    raw = concat_columns(parts)
    n_raw = len(raw["x"])
    if n_raw == 0:
        raise LogFormatError(
            f"no labelled samples in {len(log_paths)} log(s): "
            + "; ".join(f"{s['path']}: {s['counts']}" for s in sources)
        )

    steps = [{"step": "labelled raw samples", "rows": n_raw}]
    if cfg.resample.enabled:
        rng = np.random.default_rng(cfg.resample.seed)
        kept = resample_mask(
            raw["u"], threshold=cfg.resample.threshold,
            keep_fraction=cfg.resample.keep_fraction, rng=rng,
        )  # fmt: skip
    else:
        kept = np.ones(n_raw, dtype=bool)
    n_kept = int(kept.sum())
    steps.append({"step": "resample", "enabled": cfg.resample.enabled, "rows": n_kept,
                  "above_threshold": int(np.count_nonzero(
                      np.linalg.norm(raw["u"], axis=1) > cfg.resample.threshold))})  # fmt: skip
    raw["mirrored"] = np.zeros(n_raw, dtype=bool)
    raw["kept"] = kept
    raw["twin_of"] = np.full(n_raw, -1, dtype=np.int64)
    if cfg.mirror.enabled:
        rows = np.flatnonzero(kept)
        twin = mirror_rows(raw, rows)
        twin["mirrored"][:] = True
        twin["kept"][:] = True
        twin["twin_of"] = rows.astype(np.int64)
        columns = {k: np.concatenate([raw[k], twin[k]]) for k in raw}
    else:
        columns = raw
    n_train_rows = int(columns["kept"].sum())
    steps.append({"step": "mirror", "enabled": cfg.mirror.enabled, "rows": n_train_rows})

    meta = {
        "created_unix_s": time.time(),
        "feature_spec": feature_spec(cfg.previous_stick),
        "config": to_dict(cfg),
        "sources": sources,
        "steps": steps,
        "counts": {
            "raw_samples": n_raw,
            "after_resample": n_kept,
            "after_mirror": n_train_rows,
            "rows": len(columns["x"]),
        },
    }
    return columns, meta


# ---------------------------------------------------------------------------
# A log's samples, cached beside the tlog
# ---------------------------------------------------------------------------

SAMPLES_SUFFIX = ".samples.npz"
SAMPLES_FORMAT = "bcpilot-log-samples-1"
#: The code a log's samples are made by, besides flightmath/ (all of it).
_SAMPLES_CODE = ("training/samples.py", "training/logread.py", "training/config.py",
                 "common/tlogcols.py")  # fmt: skip


@functools.cache
def _code_digest() -> str:
    """sha256 of the code that turns a log into samples, and of numpy's and filterpy's
    versions: a cache made by other code is never used."""
    from importlib.metadata import version  # importing filterpy costs over a second

    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256(f"{np.__version__} {version('filterpy')}".encode())
    for p in sorted([*(root / "flightmath").rglob("*.py"), *(root / c for c in _SAMPLES_CODE)]):
        h.update(p.relative_to(root).as_posix().encode() + b"\0" + p.read_bytes())
    return h.hexdigest()


def _samples_key(vlog: VehicleLog, track: Track, cfg, ned_offset, rc_cal) -> str:
    """Everything a log's samples depend on: its bytes, the track, the config, the NED
    origin, the RC calibration and the code."""

    def arr(a) -> str | None:
        return None if a is None else np.asarray(a, dtype=float).tobytes().hex()

    # the delay re-pairs the cached samples afterwards (build_dataset): not part of them
    config = {k: v for k, v in to_dict(cfg).items()
              if k not in ("perception_delay_s", "perception_delay_interpolated")}  # fmt: skip
    parts = [vlog.sha256, config, track.name, arr(track.waypoints_enu), track.closed,
             repr(track.leg_m), arr(track.start_enu), arr(ned_offset), repr(rc_cal),
             _code_digest()]  # fmt: skip
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def log_samples(vlog, track, cfg, ned_offset, rc_cal, *, cache: bool) -> list[SegmentSamples]:
    """``segment_samples`` of each of the log's segments (log_id 0), from
    ``<log>.samples.npz`` when it was made from the same inputs (``_samples_key``)."""
    path = vlog.path.with_name(vlog.path.name + SAMPLES_SUFFIX)
    key = _samples_key(vlog, track, cfg, ned_offset, rc_cal) if cache else None
    if key is not None and path.is_file():
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                if meta.get("format") == SAMPLES_FORMAT and meta.get("key") == key:
                    ends = np.cumsum([0, *meta["rows"]])
                    cols = {k: z[f"col_{k}"] for k in meta["columns"]}
                    return [SegmentSamples({k: v[a:b].copy() for k, v in cols.items()}, c)
                            for a, b, c in zip(ends[:-1], ends[1:], meta["counts"], strict=True)]  # fmt: skip
        except (OSError, ValueError, KeyError, EOFError, TypeError, zipfile.BadZipFile) as exc:
            log.warning("%s: unreadable samples cache, rebuilding it: %s", path, exc)
    out = [
        segment_samples(
            seg, track, cfg, log_id=0, segment_id=i, ned_origin_enu_m=ned_offset, rc_cal=rc_cal
        )  # fmt: skip
        for i, seg in enumerate(vlog.segments)
    ]
    if key is not None and out:
        names = list(out[0].columns)
        meta = {"format": SAMPLES_FORMAT, "key": key, "columns": names,
                "rows": [len(ss.columns["t_s"]) for ss in out], "counts": [ss.counts for ss in out]}  # fmt: skip
        arrays = {f"col_{k}": np.concatenate([ss.columns[k] for ss in out]) for k in names}
        try:
            with atomic_write(path) as fh:
                np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
        except OSError as exc:  # a read-only folder: the samples are still returned
            log.warning("%s: cannot write the samples cache: %s", path, exc)
    return out


# ---------------------------------------------------------------------------
# Command line
# ---------------------------------------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("logs", nargs="+", help="telemetry logs (.tlog) to read")
    p.add_argument("--out", required=True, help="dataset file to write (.npz)")
    p.add_argument(
        "--track", help="track file (configs/tracks/*.yaml) instead of the logs' mission"
    )
    p.add_argument("--config", default=DEFAULT_CONFIG,
                   help=f"dataset/preprocessing config (default {DEFAULT_CONFIG})")  # fmt: skip
    p.add_argument("--labels", choices=["rc", "shadow", "auto"], default=None,
                   help="labels from RC_CHANNELS (the pilot who flew), from a shadow pilot's "
                   "DEBUG_VECT SHADOW, or auto (shadow where a log has them); default: config")  # fmt: skip
    p.add_argument("--no-mirror", action="store_true", help="skip mirror augmentation")
    p.add_argument("--no-resample", action="store_true", help="skip resampling")
    p.add_argument("--summary", help="also write the metadata as JSON to this file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    overrides: dict = {}
    if args.labels:
        overrides["labels"] = args.labels
    if args.no_mirror:
        overrides["mirror"] = {"enabled": False}
    if args.no_resample:
        overrides["resample"] = {"enabled": False}
    # Outside the repository the default config file is absent: use the built-in defaults.
    config_path = (
        None if args.config == DEFAULT_CONFIG and not Path(DEFAULT_CONFIG).exists() else args.config
    )
    try:
        cfg = load_dataset_config(config_path, overrides)
        columns, meta = build_dataset(
            args.logs, cfg, track_file=args.track, progress=not args.no_progress
        )
        meta["config_file"] = config_path
        save_dataset(args.out, columns, meta)
    except BcpilotError as exc:
        log.error("%s", exc)
        return 1
    if args.summary:
        write_json_atomic(args.summary, meta)
    c = meta["counts"]
    log.info("wrote %s: %d raw samples -> %d after resampling -> %d after mirroring",
             args.out, c["raw_samples"], c["after_resample"], c["after_mirror"])  # fmt: skip
    json.dump({"out": str(args.out), "counts": c, "steps": meta["steps"]}, sys.stdout)
    sys.stdout.write("\n")
    return 0
