"""Self-describing ``.npz`` files: arrays plus a JSON ``meta`` record with a format tag
and the feature spec they were made with (datasets and exported policies)."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np

from flightmath.features import feature_spec_mismatch


def load_npz_with_meta(
    path: str | Path, *, fmt: str, what: str, error: type[Exception]
) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays, meta); ``error`` naming the file for an unreadable or truncated file, a
    missing or broken meta record, another format, or another feature spec."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise error(f"{path}: not a readable {what}: {exc}") from exc
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except (KeyError, json.JSONDecodeError) as exc:
        raise error(f"{path}: {what} has no valid 'meta' record") from exc
    if meta.get("format") != fmt:
        raise error(f"{path}: format is {meta.get('format')!r}, this runtime reads {fmt!r}")
    diff = feature_spec_mismatch(meta.get("feature_spec") or {})
    if diff:
        raise error(f"{path}: feature spec mismatch: {diff}")
    return arrays, meta
