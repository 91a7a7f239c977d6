"""The dataset file: an ``.npz`` of per-sample columns plus a JSON ``meta`` record.

Rows are every labelled raw sample of every log (``mirrored`` False), then the
mirrored twin of each raw sample the resampling kept (``mirrored`` True,
``twin_of`` = the row it mirrors). Training uses the rows with ``kept`` True;
evaluation and plots can use all raw rows (whole trajectories).

==================  ========  =====================================================
column              shape     meaning
==================  ========  =====================================================
x                   (N, 12)   state, flightmath.features FEATURE_NAMES (eq. 11)
u                   (N, 3)    label [aileron, elevator, rudder] in [-1, 1]
t_s                 (N,)      vehicle time of the frame (time_boot_ms / 1000), s
label_t_s           (N,)      vehicle time of the RC_CHANNELS giving the label, s
log_id              (N,)      index into meta["sources"]
segment_id          (N,)      episode within the log (vehicle resets split a log)
lap_id              (N,)      waypoint_k // waypoints per lap
waypoint_k          (N,)      waypoints passed before this frame
position_enu_m      (N, 3)    estimated position (east, north, up), m
velocity_enu_m_s    (N, 3)    estimated velocity, m/s
attitude_rad        (N, 3)    roll, pitch, yaw, rad
euler_rates_rad_s   (N, 3)    roll, pitch, yaw rates (Euler-angle derivatives), rad/s
mirrored            (N,)      this row is a mirrored twin
kept                (N,)      the row survives resampling (a twin always does)
twin_of             (N,)      row mirrored by this one, -1 for raw rows
==================  ========  =====================================================

Written atomically (temp file + rename); a crash never leaves a partial file.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from common.atomic import atomic_write
from common.errors import BcpilotError
from common.jsonio import to_jsonable
from common.npzmeta import load_npz_with_meta
from flightmath.features import n_inputs

from .samples import COLUMNS

DATASET_FORMAT = "bcpilot-dataset-v1"
EXTRA_COLUMNS = {"mirrored": np.bool_, "kept": np.bool_, "twin_of": np.int64}


class DatasetError(BcpilotError):
    """A dataset file is unreadable, inconsistent or built for another feature spec."""


@dataclass(frozen=True)
class Dataset:
    columns: dict[str, np.ndarray]
    meta: dict

    @property
    def n_rows(self) -> int:
        return len(self.columns["x"])

    def kept(self) -> dict[str, np.ndarray]:
        """The training rows (resampled raw samples and their twins)."""
        m = self.columns["kept"]
        return {k: v[m] for k, v in self.columns.items()}


def save_dataset(path: str | Path, columns: dict[str, np.ndarray], meta: dict) -> Path:
    path = Path(path)
    missing = [k for k in (*COLUMNS, *EXTRA_COLUMNS) if k not in columns]
    if missing:
        raise DatasetError(f"cannot save dataset {path}: missing columns {missing}")
    meta = dict(meta, format=DATASET_FORMAT)
    arrays = dict(columns)
    arrays["meta"] = np.array(json.dumps(to_jsonable(meta), allow_nan=False))
    with atomic_write(path) as fh:
        np.savez_compressed(fh, **arrays)
    return path


def load_dataset(path: str | Path) -> Dataset:
    """Read a dataset; DatasetError if it is not one or its feature spec differs."""
    path = Path(path)
    arrays, meta = load_npz_with_meta(
        path, fmt=DATASET_FORMAT, what="dataset file", error=DatasetError
    )
    missing = [k for k in (*COLUMNS, *EXTRA_COLUMNS) if k not in arrays]
    if missing:
        raise DatasetError(f"{path}: missing columns {missing}")
    n = len(arrays["x"])
    width = n_inputs(meta.get("feature_spec") or {})
    if arrays["x"].ndim != 2 or arrays["x"].shape[1] != width:
        raise DatasetError(f"{path}: x has shape {arrays['x'].shape}; its feature spec "
                           f"({meta['feature_spec'].get('version')}) has {width} inputs")  # fmt: skip
    bad = [k for k, v in arrays.items() if len(v) != n]
    if bad:
        raise DatasetError(f"{path}: columns {bad} do not have {n} rows like 'x'")
    return Dataset(columns=arrays, meta=meta)
