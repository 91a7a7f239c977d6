"""What a flight's tlog says: one flight's scores (``score_run``), scores over runs
(``aggregate``) and their table (``print_table``); ``evaluate`` flies the runs."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from common import tlogcols
from common.errors import BcpilotError
from common.tasks import DEPARTURE_ALT_BAND_M, REACHED_M
from flightmath.geo import GeoOrigin
from flightmath.metrics import (
    altitude_offset_m,
    bootstrap_std,
    mean_passing_distance,
    trajectory_deviation,
)
from flightmath.sticks import RcCalibration
from flightmath.tracks import Track

from ..config import DatasetConfig
from ..dataset import log_samples
from ..logread import COLUMNS, read_vehicle_log

# ---------------------------------------------------------------------------
# What a flight's tlog says
# ---------------------------------------------------------------------------


def flight_trajectory(
    tlog: str | Path, track: Track, origin: GeoOrigin | None = None
) -> dict[str, np.ndarray]:
    """Per-frame columns of a flight, rebuilt from its tlog by the shared pipeline.
    ``origin``: the track's geodetic origin (needed when the log reports an EKF origin)."""
    cfg = DatasetConfig()
    vlog = read_vehicle_log(tlog)
    offset = vlog.ned_origin_offset(origin) if origin is not None else None
    try:  # as the dataset builder maps the sticks back
        rc_cal = RcCalibration.from_params(vlog.params)
    except ValueError:
        rc_cal = None
    # Scoring, the diagnosis and the report all ask for the same flight: the pipeline runs
    # once, into the samples cache beside the tlog (issue 18: no tlog parsed twice).
    parts = [ss.columns for ss in log_samples(vlog, track, cfg, offset, rc_cal, cache=True)]
    parts = [p for p in parts if len(p["t_s"])]
    if not parts:
        return {"t_s": np.zeros(0), "position_enu_m": np.zeros((0, 3))}
    # An episode is the last segment (earlier ones are frame-0 holds before a reset).
    return parts[-1]


def vehicle_alerts(tlog: str | Path, max_severity: int = 4) -> list[str]:
    """The vehicle's STATUSTEXT messages at WARNING or worse (e.g. why it crashed), from
    the tlog's cached columns (``common.tlogcols``; equal to pymavlink's reading, tested)."""
    cols = tlogcols.tlog_columns(tlog, COLUMNS)
    if "STATUSTEXT" not in cols.tables:
        return []
    rows = cols.rows("STATUSTEXT", ("_src_system", "severity", "text"))
    return [tlogcols.text(t) for src, sev, t in rows if src == 1 and sev <= max_severity]


def score_run(
    record: dict, track: Track, expert_xyz_m: np.ndarray | None, origin: GeoOrigin | None = None
) -> dict:
    """Metrics of one rollout record (see ``rollout.fly_episode``)."""
    summary = record.get("summary") or {}
    passes = summary.get("passes") or []
    dists = np.array([p["min_distance_m"] for p in passes], dtype=float)
    out = {
        "name": record["spec"]["name"],
        "seed": record["spec"]["seed"],
        "exit_code": record["exit_code"],
        "exit_reason": record["exit_reason"],
        "completed": record["exit_code"] == 0,
        "waypoints_passed": len(passes),
        "laps": len(passes) // track.n_waypoints
        if track.closed
        else int(len(passes) >= track.n_waypoints),
        "passing_distances_m": dists.tolist(),
        "d_bar_m": mean_passing_distance(dists),
        "wall_s": record["wall_s"],
        "tlog": record["tlog"],
        # envelope breaches the companion counted (protection is off in lockstep evaluation)
        "envelope_events": (summary.get("envelope") or {}).get("events"),
        "path": record.get("path", "mavlink"),  # which path flew it (rollout.EpisodeSpec.path)
    }
    if "mavlink_check" in record:
        out["mavlink_check"] = record["mavlink_check"]
    missed = len(dists) - count_reached(dists)
    if out["completed"] and missed:
        out["completed"] = False
        out["failure"] = (
            f"missed {missed} of {len(dists)} waypoints (passed more than {REACHED_M:.0f} m away)"
        )
    if not out["completed"] and "failure" not in out:
        alerts = []
        if record.get("tlog") and Path(record["tlog"]).is_file():
            alerts = [a for a in vehicle_alerts(record["tlog"]) if not a.startswith("rejected")]
        sim_s = summary.get("sim_s")
        when = f" at t = {sim_s:.1f} s" if isinstance(sim_s, (int, float)) else ""
        out["failure"] = (alerts[-1] if alerts else record["exit_reason"]) + when
    try:
        traj = flight_trajectory(record["tlog"], track, origin)
    except BcpilotError as exc:
        out["trajectory_error"] = str(exc)
        return out
    pos = traj["position_enu_m"]
    out["sim_s"] = float(traj["t_s"][-1] - traj["t_s"][0]) if len(pos) else 0.0
    if len(pos):
        out["alt_min_m"] = float(pos[:, 2].min())
        out["alt_max_m"] = float(pos[:, 2].max())
        band = np.abs(altitude_offset_m(pos[:, 2], track))
        if band.max() > DEPARTURE_ALT_BAND_M:
            i = int(np.argmax(band > DEPARTURE_ALT_BAND_M))
            out["departure"] = (
                f"left the altitude band (more than {DEPARTURE_ALT_BAND_M:.0f} m from the "
                f"waypoints' altitude) at t = {traj['t_s'][i] - traj['t_s'][0]:.1f} s"
            )
            if out["completed"]:
                out["completed"] = False
                out["failure"] = out["departure"]
    if expert_xyz_m is not None and len(pos):
        out["d_tau_m"] = trajectory_deviation(pos, expert_xyz_m)
    return out


def aggregate(runs: list[dict], *, seed: int = 0) -> dict:
    """Over runs: d-bar over all passes (bootstrap 1-sigma), per-run spread, failures."""
    rng = np.random.default_rng(seed)
    dists = (
        np.concatenate([np.asarray(r["passing_distances_m"], float) for r in runs])
        if runs
        else np.zeros(0)
    )
    per_run = np.array([_num(r["d_bar_m"]) for r in runs])
    per_run = per_run[np.isfinite(per_run)]
    taus = np.array([r["d_tau_m"] for r in runs if "d_tau_m" in r])
    agg = {
        "runs": len(runs),
        "completed_runs": sum(r["completed"] for r in runs),
        "waypoints_passed": int(sum(r["waypoints_passed"] for r in runs)),
        "waypoints_reached": count_reached(dists),
        "laps": int(sum(r["laps"] for r in runs)),
        "d_bar_m": mean_passing_distance(dists),
        "d_bar_bootstrap_std_m": bootstrap_std(dists, rng=rng),
        "d_bar_per_run_mean_m": float(per_run.mean()) if per_run.size else float("nan"),
        "d_bar_per_run_std_m": float(per_run.std(ddof=1)) if per_run.size > 1 else float("nan"),
        "failures": [
            {"name": r["name"], "seed": r["seed"], "reason": r.get("failure", "")}
            for r in runs
            if not r["completed"]
        ],
    }
    if taus.size:
        agg["d_tau_m"] = float(taus.mean())
        agg["d_tau_std_m"] = float(taus.std(ddof=1)) if taus.size > 1 else float("nan")
    alts = [(r["alt_min_m"], r["alt_max_m"]) for r in runs if "alt_min_m" in r]
    if alts:
        agg["alt_min_m"] = float(min(a[0] for a in alts))
        agg["alt_max_m"] = float(max(a[1] for a in alts))
    return agg


def print_table(title: str, agg: dict, runs: list[dict], file=sys.stdout) -> None:
    print(f"\n{title}", file=file)
    print(
        f"{'run':>8} {'seed':>6} {'wp':>4} {'laps':>4} {'d_bar m':>9} {'d_tau m':>9} {'alt m':>13}  result",
        file=file,
    )
    for r in runs:
        alt = f"{r.get('alt_min_m', float('nan')):.0f}-{r.get('alt_max_m', float('nan')):.0f}"
        print(
            f"{r['name']:>8} {r['seed']:>6} {r['waypoints_passed']:>4} {r['laps']:>4} "
            f"{_num(r['d_bar_m']):>9.1f} {_num(r.get('d_tau_m')):>9.1f} {alt:>13}  "
            f"{r['exit_reason'] if r['completed'] else r.get('failure', r['exit_reason'])}",
            file=file,
        )
    line = (
        f"  all: {agg['completed_runs']}/{agg['runs']} completed, {agg['waypoints_passed']} waypoints "
        f"passed ({agg['waypoints_reached']} within {REACHED_M:.0f} m), "
        f"d_bar = {agg['d_bar_m']:.1f} +- {agg['d_bar_bootstrap_std_m']:.1f} m (bootstrap 1 sigma)"
    )
    if "d_tau_m" in agg:
        line += f", d_tau* = {agg['d_tau_m']:.1f} m"
    print(line, file=file)


def count_reached(passing_distances_m) -> int:
    """Passes within ``REACHED_M`` of their waypoint."""
    d = np.asarray([_num(v) for v in passing_distances_m], dtype=float)
    return int(np.count_nonzero(d <= REACHED_M))


def _num(v) -> float:
    return float("nan") if v is None else float(v)
