"""Vehicle telemetry -> labelled samples (x_k, u_k), one per control frame.

The state is rebuilt by ``flightmath.pipeline.StatePipeline`` only: every
LOCAL_POSITION_NED goes to ``on_local_position_ned`` and every new ATTITUDE to
``on_attitude_ms``, in arrival order, exactly as the companion feeds them live.
With ``labels: shadow`` (or ``auto`` on a segment that has them) the label of x_k
is the shadow pilot's DEBUG_VECT SHADOW for that very frame (DAgger); otherwise
the label of x_k is the stick the vehicle reported in RC_CHANNELS:
``label_lag_frames = n >= 1`` takes the n-th RC_CHANNELS with time_boot_ms > t_k
(the bridge reports u_{k-1} at frame k, so n = 1 gives u_k), n = 0 the last
one at or before t_k. PWM -> stick through the vehicle's RC calibration as recorded in
the log (``flightmath.sticks.RcCalibration``; 1000/1500/2000 when the log has none).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightmath.delay import delayed_rows, interpolate_states, interpolated_rows
from flightmath.features import FEATURE_NAMES, N_ACTIONS, N_FEATURES, with_previous_stick
from flightmath.pipeline import StatePipeline
from flightmath.sticks import RcCalibration
from flightmath.tracks import Track

from .config import DatasetConfig
from .logread import ATTITUDE, Segment

#: Per-sample columns of a dataset, with their trailing shape and dtype.
COLUMNS: dict[str, tuple[tuple[int, ...], type]] = {
    "x": ((N_FEATURES,), np.float64),
    "u": ((3,), np.float64),
    "t_s": ((), np.float64),
    "label_t_s": ((), np.float64),
    "log_id": ((), np.int32),
    "segment_id": ((), np.int32),
    "lap_id": ((), np.int32),
    "waypoint_k": ((), np.int32),
    "position_enu_m": ((3,), np.float64),
    "velocity_enu_m_s": ((3,), np.float64),
    "attitude_rad": ((3,), np.float64),
    "euler_rates_rad_s": ((3,), np.float64),
}


@dataclass(frozen=True)
class SegmentSamples:
    columns: dict[str, np.ndarray]
    """COLUMNS for each labelled frame."""
    counts: dict[str, int]
    """frames, gaps_over_1s / max_gap_s (lost telemetry between frames), duplicate_frames,
    no_frame (before the first position), no_label, invalid_label, samples,
    samples_shadow_labelled (samples whose label is a shadow pilot's)."""


def empty_columns(n: int = 0, *, previous_stick: bool = False) -> dict[str, np.ndarray]:
    """Zeroed COLUMNS for ``n`` samples (``previous_stick``: x has the 15 inputs)."""
    cols = {k: np.zeros((n, *shape), dtype=dt) for k, (shape, dt) in COLUMNS.items()}
    if previous_stick:
        cols["x"] = np.zeros((n, N_FEATURES + N_ACTIONS))
    return cols


def segment_samples(
    segment: Segment,
    track: Track,
    cfg: DatasetConfig,
    *,
    log_id: int,
    segment_id: int,
    ned_origin_enu_m: np.ndarray | None = None,
    rc_cal: RcCalibration | None = None,
) -> SegmentSamples:
    """Run one segment through a fresh pipeline and label its frames (``ned_origin_enu_m``:
    see ``VehicleLog.ned_origin_offset``)."""
    pipe = StatePipeline(track, cfg.estimator, ned_origin_enu_m=ned_origin_enu_m)
    on_pos, on_att = pipe.on_local_position_ned, pipe.frame_values
    frames, frame_ms = [], []  # FrameValues: the frame's numbers, no arrays per frame
    duplicates = no_frame = 0
    last_att_ms = None
    for ev in segment.events:
        if ev[0] == ATTITUDE:
            ms = ev[1]
            if ms == last_att_ms:
                duplicates += 1  # the bridge re-publishes frame 0 until the first command
                continue
            last_att_ms = ms
            # ATTITUDE fields as sent, as ``StatePipeline.on_attitude_ms`` takes them
            frame = on_att(ms / 1000.0, *ev[2:])
            if frame is None:
                no_frame += 1
            else:
                frames.append(frame)
                frame_ms.append(ms)
        else:
            on_pos(*ev[1:])

    n_wp = track.n_waypoints
    frame_ms = np.array(frame_ms, dtype=np.int64)
    shadow = cfg.labels == "shadow" or (cfg.labels == "auto" and len(segment.shadow_time_boot_ms))
    labeller = _shadow_labels if shadow else _rc_labels
    u_all, label_ms, labelled, valid = labeller(segment, frame_ms, cfg, rc_cal or RcCalibration())
    use = labelled & valid
    no_prev = 0
    if cfg.previous_stick:
        u_prev, have_prev = _previous_sticks(segment, frame_ms, cfg, rc_cal or RcCalibration())
        no_prev = int(np.count_nonzero(use & ~have_prev))
        use &= have_prev

    sel = np.flatnonzero(use)
    cols = empty_columns(len(sel), previous_stick=cfg.previous_stick)
    if len(sel):
        # FrameValues -> columns in one conversion each (the same float64 values)
        picked = [frames[i] for i in sel.tolist()]
        t_s, x, pos, vel, att, rates, _rows, k, _passed, _yaw, _age = zip(*picked, strict=True)
        x = np.array(x, dtype=np.float64)
        cols["x"][:] = with_previous_stick(x, u_prev[sel]) if cfg.previous_stick else x
        cols["position_enu_m"][:] = pos
        cols["velocity_enu_m_s"][:] = vel
        cols["attitude_rad"][:] = att
        cols["euler_rates_rad_s"][:] = rates
        k = np.array(k, dtype=np.int64)
        cols["waypoint_k"][:] = k
        cols["lap_id"][:] = k // n_wp
        cols["t_s"][:] = t_s
    cols["u"][:] = u_all[sel]
    cols["label_t_s"][:] = label_ms[sel] / 1000.0
    cols["log_id"][:] = log_id
    cols["segment_id"][:] = segment_id
    gaps_ms = np.diff(frame_ms)
    counts = {
        "frames": len(frames),
        "gaps_over_1s": int(np.count_nonzero(gaps_ms > 1000)),
        "max_gap_s": float(gaps_ms.max() / 1000.0) if len(gaps_ms) else 0.0,
        "duplicate_frames": duplicates,
        "no_frame": no_frame,
        "no_label": int(np.count_nonzero(~labelled)),
        "invalid_label": int(np.count_nonzero(labelled & ~valid)),
        "samples": len(sel),
        "samples_shadow_labelled": len(sel) if shadow else 0,
    }
    if cfg.previous_stick:
        counts["no_previous_stick"] = no_prev
    return SegmentSamples(columns=cols, counts=counts)


def _dedupe_last(ms: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted by stamp, keeping the last report of each stamp (the frame-0 hold repeats)."""
    order = np.argsort(ms, kind="stable")
    ms, values = ms[order], values[order]
    if len(ms):
        keep = np.append(ms[1:] != ms[:-1], True)
        ms, values = ms[keep], values[keep]
    return ms, values


def _shadow_labels(segment: Segment, frame_ms: np.ndarray, cfg: DatasetConfig, _cal=None):
    """(u, label stamp ms, labelled, valid) per frame from the shadow pilot's answers."""
    sh_ms, sh_u = _dedupe_last(
        np.asarray(segment.shadow_time_boot_ms, dtype=np.int64),
        np.asarray(segment.shadow_u, dtype=np.float64).reshape(-1, 3),
    )
    idx = np.clip(np.searchsorted(sh_ms, frame_ms, side="left"), 0, max(len(sh_ms) - 1, 0))
    if not len(sh_ms):
        none = np.zeros(len(frame_ms), dtype=bool)
        return np.zeros((len(frame_ms), 3)), frame_ms, none, none
    labelled = sh_ms[idx] == frame_ms
    u = sh_u[idx]
    valid = np.all(np.isfinite(u) & (np.abs(u) <= 1.0), axis=1)
    return np.where(valid[:, None], u, 0.0), frame_ms, labelled, valid


def _rc_labels(segment: Segment, frame_ms: np.ndarray, cfg: DatasetConfig, cal: RcCalibration):
    """(u, label stamp ms, labelled, valid) per frame from RC_CHANNELS (module docstring),
    mapped back to sticks through the vehicle's RCn_MIN/TRIM/MAX/REVERSED (``cal``)."""
    rc_ms = np.asarray(segment.rc_time_boot_ms, dtype=np.int64)
    rc_ms, rc_pwm = _dedupe_last(
        rc_ms, np.asarray(segment.rc_pwm_us, dtype=np.int64).reshape(-1, 3)
    )
    lo, hi = cfg.pwm_valid_us
    lag = cfg.label_lag_frames
    if lag >= 1:
        idx = np.searchsorted(rc_ms, frame_ms, side="right") + (lag - 1)
    else:
        idx = np.searchsorted(rc_ms, frame_ms, side="right") - 1
    ok = (idx >= 0) & (idx < len(rc_ms))
    idx_c = np.clip(idx, 0, max(len(rc_ms) - 1, 0))
    if not len(rc_ms):
        none = np.zeros(len(frame_ms), dtype=bool)
        return np.zeros((len(frame_ms), 3)), frame_ms, none, none
    gap_ok = np.abs(rc_ms[idx_c] - frame_ms) <= cfg.max_label_gap_s * 1000.0
    pwm = rc_pwm[idx_c]
    valid = np.all((pwm >= lo) & (pwm <= hi), axis=1)
    u = cal.pwm_to_sticks(pwm)
    return u, rc_ms[idx_c], ok & gap_ok, valid


def _previous_sticks(segment: Segment, frame_ms: np.ndarray, cfg: DatasetConfig,
                     cal: RcCalibration) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """(u_(k-1) per frame (N, 3), whether it is known (N,)): the stick the vehicle reported
    in the last RC_CHANNELS at or before each frame (the bridge reports u_(k-1) at frame k;
    a real vehicle the channels it was flying), through the vehicle's RC calibration. Unknown
    where no report is that recent (``max_label_gap_s``) or its PWM is out of range."""
    rc_ms, rc_pwm = _dedupe_last(np.asarray(segment.rc_time_boot_ms, dtype=np.int64),
                                 np.asarray(segment.rc_pwm_us, dtype=np.int64).reshape(-1, 3))  # fmt: skip
    if not len(rc_ms):
        return np.zeros((len(frame_ms), N_ACTIONS)), np.zeros(len(frame_ms), dtype=bool)
    idx = np.searchsorted(rc_ms, frame_ms, side="right") - 1
    idx_c = np.clip(idx, 0, len(rc_ms) - 1)
    lo, hi = cfg.pwm_valid_us
    pwm = rc_pwm[idx_c]
    known = ((idx >= 0) & (frame_ms - rc_ms[idx_c] <= cfg.max_label_gap_s * 1000.0)
             & np.all((pwm >= lo) & (pwm <= hi), axis=1))  # fmt: skip
    return np.where(known[:, None], cal.pwm_to_sticks(pwm), 0.0), known


#: Columns that describe the state a sample's policy saw; the others describe its label.
STATE_COLUMNS = ("x", "t_s", "lap_id", "waypoint_k", "position_enu_m", "velocity_enu_m_s",
                 "attitude_rad", "euler_rates_rad_s")  # fmt: skip
#: The state columns a delay between two frames interpolates (the others: the earlier frame's).
INTERPOLATED_COLUMNS = ("x", "t_s", "position_enu_m", "velocity_enu_m_s", "attitude_rad",
                        "euler_rates_rad_s")  # fmt: skip
#: With a perception delay, the state must be within this of t - delay (half a 10 Hz frame:
#: the very frame the companion would have seen, or none).
DELAY_MAX_AGE_S = 0.05


def delay_states(
    cols: dict[str, np.ndarray], delay_s: float, *, interpolated: bool = False
) -> tuple[dict[str, np.ndarray], int]:
    """One segment's samples re-paired for a perception delay (``flightmath.delay``): each
    label keeps its own columns and takes the state columns of the sample that a policy
    delayed by ``delay_s`` sees at the label's frame; labels with no state of that age (the
    segment's first frames, lost frames) are dropped. Returns the columns and the number
    dropped. ``delay_s`` 0 returns the columns as they are.

    ``interpolated``: the state of t - delay between the two frames around it
    (``flightmath.delay.interpolated_rows``, not across a waypoint switch): the float state
    columns interpolated (roll_n in x, roll and yaw in the attitude across their wrap), the
    frame counters (lap, waypoint) the earlier frame's, ``t_s`` the time the state is of."""
    if delay_s == 0.0 or not len(cols["t_s"]):
        return cols, 0
    if not interpolated:
        j = delayed_rows(cols["t_s"], delay_s, DELAY_MAX_AGE_S)
        keep = np.flatnonzero(j >= 0)
        out = {k: (v[j[keep]] if k in STATE_COLUMNS else v[keep]) for k, v in cols.items()}
        return out, int(len(j) - len(keep))
    j0, j1, w = interpolated_rows(cols["t_s"], delay_s, DELAY_MAX_AGE_S, cols["waypoint_k"])
    keep = np.flatnonzero(j0 >= 0)
    a, b, wk = j0[keep], j1[keep], w[keep]
    wrap = {"x": ((FEATURE_NAMES.index("roll_n"),), ()), "attitude_rad": ((), (0, 2))}
    out = {}
    for k, v in cols.items():
        if k not in STATE_COLUMNS:
            out[k] = v[keep]
        elif k in INTERPOLATED_COLUMNS:
            turns, rad = wrap.get(k, ((), ()))
            if v.ndim == 1:
                out[k] = (v[a] + wk * (v[b] - v[a])).astype(v.dtype)
            else:
                out[k] = interpolate_states(v[a], v[b], wk, wrap_turns=turns,
                                            wrap_rad=rad).astype(v.dtype)  # fmt: skip
        else:
            out[k] = v[a]
    return out, int(len(j0) - len(keep))


def concat_columns(parts: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    if not parts:
        return empty_columns()
    return {k: np.concatenate([p[k] for p in parts]) for k in COLUMNS}
