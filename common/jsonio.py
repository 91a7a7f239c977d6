"""Machine-readable results: strict JSON (NaN/inf become null), written atomically."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .atomic import atomic_write


def to_jsonable(obj):
    """Plain JSON types; non-finite floats -> None, numpy scalars/arrays -> Python."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json_atomic(path: str | Path, obj, *, indent: int = 2) -> Path:
    """Write ``obj`` as strict JSON via a temp file and a rename (never a partial file)."""
    path = Path(path)
    text = json.dumps(to_jsonable(obj), indent=indent, allow_nan=False)
    with atomic_write(path, "w") as fh:
        fh.write(text + "\n")
    return path


def read_json(path: str | Path):
    return json.loads(Path(path).read_text())
