"""Are two flights the same flight? Frame by frame, from their tlogs.

The study flies in process (``inprocess.fly_inprocess``) and re-flies a fixed sample
over MAVLink (``rollout.fly_episode`` with ``path: checked``); this module says
whether the two tlogs hold the same flight. A frame is one vehicle time stamp
(ATTITUDE ``time_boot_ms``); per frame it takes what the vehicle sent (the first
ATTITUDE, LOCAL_POSITION_NED, GLOBAL_POSITION_INT and RC_CHANNELS of that stamp: the
sticks it applied) and what the pilot answered (the first RC_CHANNELS_OVERRIDE after
that ATTITUDE, and a DAgger shadow label when there is one). Every value is compared
exactly: these are the fields as pymavlink decodes them, so one changed bit differs.

What is not compared is what only the wall clock decides: record time stamps, how
often a held frame 0 was re-published before the first command, wall heartbeats,
SYSTEM_TIME.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from common.tlogcols import tlog_columns

_FIELDS = {
    "ATTITUDE": ("roll", "pitch", "yaw", "rollspeed", "pitchspeed", "yawspeed"),
    "LOCAL_POSITION_NED": ("x", "y", "z", "vx", "vy", "vz"),
    "GLOBAL_POSITION_INT": ("lat", "lon", "alt", "relative_alt", "vx", "vy", "vz", "hdg"),
    "RC_CHANNELS": ("chan1_raw", "chan2_raw", "chan3_raw", "chan4_raw"),
}
_ANSWERS = {
    "RC_CHANNELS_OVERRIDE": ("chan1_raw", "chan2_raw", "chan3_raw", "chan4_raw"),
    "DEBUG_VECT": ("time_usec", "x", "y", "z"),
}
_TYPES = (*_FIELDS, *_ANSWERS)
_TIMEOUTS = re.compile(r"lockstep_timeout=(\d+)")


def flight_frames(tlog: str | Path) -> dict[str, np.ndarray]:
    """Per frame (unique ATTITUDE stamp, in order): ``ms``, each vehicle table's fields
    at that stamp (NaN where the vehicle sent none) and the answers after it."""
    cols = tlog_columns(tlog, _TYPES, cache=False)  # a check leaves no files behind
    att = cols.tables["ATTITUDE"]
    ms_all = att["time_boot_ms"].astype(np.int64)
    ms, first = np.unique(ms_all, return_index=True)
    first.sort()
    ms = ms_all[first]  # stamps in file order (a reset would go back: keep the order)
    out: dict[str, np.ndarray] = {"ms": ms}
    for mtype, fields in _FIELDS.items():
        if mtype == "ATTITUDE":
            t = att[first]
        else:
            t = _at_stamps(cols.tables[mtype], ms)
        for f in fields:
            out[f"{mtype}.{f}"] = t[f] if t is not None else np.full(ms.size, np.nan)
    # the answers: the first of each type after a frame's first ATTITUDE, before the next
    order_kind, order_row = cols.kind, cols.row
    att_kind = cols.types.index("ATTITUDE")
    frame_of = np.full(order_kind.size, -1, np.int64)
    pos = np.flatnonzero(order_kind == att_kind)
    is_first = np.zeros(pos.size, bool)
    is_first[np.isin(order_row[pos], first)] = True
    starts = pos[is_first]
    idx = np.searchsorted(starts, np.arange(order_kind.size), side="right") - 1
    frame_of[:] = idx
    for mtype, fields in _ANSWERS.items():
        k = cols.types.index(mtype)
        where = np.flatnonzero((order_kind == k) & (frame_of >= 0))
        table = cols.tables[mtype]
        rows = order_row[where]
        if mtype == "DEBUG_VECT":
            keep = np.array([n.rstrip(b"\0") == b"SHADOW" for n in table["name"][rows]], bool)
            where, rows = where[keep], rows[keep]
        frames = frame_of[where]
        frames, uniq = np.unique(frames, return_index=True)
        for f in fields:
            col = np.full(ms.size, np.nan)
            col[frames] = table[f][rows[uniq]]
            out[f"{mtype}.{f}"] = col
    return out


def _at_stamps(table: np.ndarray, ms: np.ndarray):
    if table.size == 0:
        return None
    t_ms = table["time_boot_ms"].astype(np.int64)
    u, first = np.unique(t_ms, return_index=True)
    hit = np.searchsorted(u, ms)
    hit = np.clip(hit, 0, max(u.size - 1, 0))
    ok = u[hit] == ms
    rows = table[first[hit]]
    out = np.empty(ms.size, dtype=[(n, "f8") for n in table.dtype.names if not n.startswith("_")
                                   and table.dtype[n].kind in "fiu"])  # fmt: skip
    for n in out.dtype.names:
        out[n] = np.where(ok, rows[n].astype(float), np.nan)
    return out


def compare_flights(a: str | Path, b: str | Path, *, limit: int = 10) -> dict:
    """``{"identical": bool, "frames": [n_a, n_b], "differences": [...]}`` of two tlogs
    (at most ``limit`` differences listed, the first frame and field of each column)."""
    fa, fb = flight_frames(a), flight_frames(b)
    diffs: list[str] = []
    n_a, n_b = fa["ms"].size, fb["ms"].size
    if n_a != n_b:
        diffs.append(f"{n_a} frames against {n_b}")
    n = min(n_a, n_b)
    for key in fa:
        x, y = fa[key][:n], fb[key][:n]
        same = (x == y) | (np.isnan(x) & np.isnan(y)) if x.dtype.kind == "f" else x == y
        if not np.all(same):
            i = int(np.flatnonzero(~same)[0])
            diffs.append(f"{key} differs from frame {i} (t = {fa['ms'][i]} ms): {x[i]!r} against "
                         f"{y[i]!r}, {int((~same).sum())} frames in all")  # fmt: skip
            if len(diffs) >= limit:
                break
    return {"identical": not diffs, "frames": [n_a, n_b], "differences": diffs}


def lockstep_timeouts(bridge_log: str | Path) -> int:
    """Frames a MAVLink flight's bridge advanced without the pilot's command (its stop
    line's ``lockstep_timeout=N``): a loaded machine, not the frame code; such a flight
    is not comparable."""
    try:
        text = Path(bridge_log).read_text(errors="replace")
    except OSError:
        return 0
    found = _TIMEOUTS.findall(text)
    return int(found[-1]) if found else 0


def paths_summary(flights) -> dict:
    """Which path flew these results, and what their MAVLink checks found."""
    by_path: dict[str, int] = {}
    for f in flights:
        by_path[f.get("path", "mavlink")] = by_path.get(f.get("path", "mavlink"), 0) + 1
    checks = [f["mavlink_check"] for f in flights if "mavlink_check" in f]
    return {
        "flights_by_path": by_path,
        "mavlink_checks": len(checks),
        "identical": sum(1 for c in checks if c.get("comparable") and c.get("identical")),
        "not_comparable": sum(1 for c in checks if not c.get("comparable")),
        "different": sum(1 for c in checks if c.get("comparable") and not c.get("identical")),
    }


def paths_line(summary: dict | None) -> str:
    """One sentence for a report: which path flew the figures, and the check."""
    if not summary:
        return "Flights: over MAVLink (bridge and companion processes, UDP on 127.0.0.1)."
    by = summary["flights_by_path"]
    parts = []
    if by.get("inprocess"):
        parts.append(f"{by['inprocess']} in process (the bridge's and the companion's own code "
                     "in one process, no sockets: `training/experiments/inprocess.py`)")  # fmt: skip
    if by.get("mavlink"):
        parts.append(f"{by['mavlink']} over MAVLink (two processes, UDP on 127.0.0.1)")
    text = "Flights: " + "; ".join(parts) + "."
    n = summary["mavlink_checks"]
    if n:
        text += (f" {n} of them flew again over MAVLink: {summary['identical']} identical frame "
                 f"by frame, {summary['different']} different, {summary['not_comparable']} not "
                 "comparable (a MAVLink flight that lost its link or timed out).")  # fmt: skip
    return text
