"""REPORT.md's figures: every PNG, drawn from the run's own files (``report`` writes the text).

Also the transfer targets' records (``transfer_targets``), which the figures and the
report's transfer sections both read.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from common.jsonio import read_json
from common.trackfile import load_track

from . import evaluate, plots, scoring


def _frames_with_passes(cols: dict) -> dict:
    k = cols["waypoint_k"]
    changes = np.flatnonzero(np.diff(k) > 0) + 1
    return {**cols, "pass_t_s": cols["t_s"][changes].tolist()}


def _one_lap(cols: dict, lap: int) -> dict:
    m = cols["lap_id"] == lap
    if not m.any():
        m = cols["lap_id"] == cols["lap_id"].min()
    sub = {k: v[m] for k, v in cols.items() if isinstance(v, np.ndarray) and len(v) == len(m)}
    return _frames_with_passes(sub)


def _dataset_flight(dataset: Path, log_id: int = 0) -> dict:
    with np.load(dataset, allow_pickle=False) as z:
        m = (~z["mirrored"]) & (z["log_id"] == log_id)
        return {
            k: z[k][m]
            for k in (
                "t_s",
                "position_enu_m",
                "attitude_rad",
                "euler_rates_rad_s",
                "waypoint_k",
                "lap_id",
            )
        }


def make_figures(rd, ev: dict, tr: dict | None) -> list[tuple[str, str]]:
    """All PNGs; returns (file, caption) pairs."""
    figs = []
    expert = _dataset_flight(rd.dataset) if rd.dataset.exists() else None
    for task, res in ev["tasks"].items():
        track, origin = load_track(evaluate.task_path(task))
        runs = [r for r in res["runs"] if r.get("tlog")]
        trajs = []
        for r in runs:
            try:
                trajs.append(scoring.flight_trajectory(r["tlog"], track, origin))
            except Exception:  # a failed run may have an unreadable log; it is listed in the table
                continue
        exp_pos = None
        if expert is not None and task in ("task1", "task2"):
            exp_pos = expert["position_enu_m"] * (
                np.array([-1.0, 1.0, 1.0]) if task == "task2" else 1.0
            )
        title = (
            f"{task}: policy ({len(trajs)} runs) vs expert"
            if exp_pos is not None
            else f"{task}: policy ({len(trajs)} runs)"
        )
        p = plots.trajectory_plot(rd.figures / f"fig_trajectory_{task}.png", track, title,
                                  [t["position_enu_m"] for t in trajs if len(t["t_s"])], exp_pos)  # fmt: skip
        figs.append(
            (
                p.name,
                f"Top view, {task}"
                + (" (expert: task-1 demonstrations mirrored)" if task == "task2" else ""),
            )
        )
        if trajs and len(trajs[0]["t_s"]):
            lap = 1 if track.closed else 0
            flights = {"policy": _one_lap(trajs[0], lap)}
            if expert is not None and task == "task1":
                flights["expert"] = _one_lap(expert, lap)
            p = plots.attitude_plot(rd.figures / f"fig_attitude_{task}.png",
                                    f"{task}, {'lap ' + str(lap + 1) if track.closed else 'the pass'}", flights)  # fmt: skip
            figs.append((p.name, f"Attitude and Euler-angle rates, {task}"))
    for name, t in transfer_targets(rd, tr).items():
        suffix = "" if name == (tr or {}).get("aircraft") else f"_{name}"
        p = plots.transfer_plot(rd.figures / f"fig_transfer{suffix}.png", t["curves"],
                                t["max_waypoints"], zero_shot=t["curves"]["A"][0])  # fmt: skip
        figs.append((p.name, f"Transfer to {name}: A (from the F-16 policy) vs B (random init) "
                             "against epochs; zero-shot A as a line"))  # fmt: skip
        p = plots.fdm_plot(rd.figures / f"fig_fdm{suffix}.png", t["fdm_comparison"])
        figs.append((p.name, f"Same stick step on both aircraft ({name})"))
    return figs


def transfer_targets(rd, tr: dict | None) -> dict[str, dict]:
    """Each target aircraft's transfer record (``05_transfer/NAME/transfer.json``; an older
    single-target run: the top-level record itself)."""
    if not tr:
        return {}
    out = {}
    for name, summary in (tr.get("targets") or {}).items():
        path = Path(summary.get("transfer_json", ""))
        if not path.is_file():
            path = rd.transfer / name / "transfer.json"
        if path.is_file():
            out[name] = read_json(path)
    return out or {tr.get("aircraft", "target"): tr}
