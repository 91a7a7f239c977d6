"""Shared fixtures: a synthetic tlog (pymavlink-encoded, bridge framing) and its dataset."""

import sys
from pathlib import Path

import numpy as np
import pytest

TESTS = Path(__file__).resolve().parent.parent
for p in (TESTS.parent, TESTS):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

from common.trackfile import load_track  # noqa: E402
from training.config import DatasetConfig  # noqa: E402
from training.datafile import Dataset, save_dataset  # noqa: E402
from training.dataset import build_dataset  # noqa: E402
from training.synthlog import write_synthetic_log  # noqa: E402

REPO = TESTS.parent
TASK1 = REPO / "configs" / "tracks" / "task1.yaml"


@pytest.fixture(scope="session")
def task1():
    return load_track(TASK1)


@pytest.fixture(scope="session")
def synth_log(tmp_path_factory, task1):
    """Two episodes (a vehicle reset between them): 200 s and 80 s of 10 Hz frames."""
    track, origin = task1
    path = tmp_path_factory.mktemp("logs") / "synth.tlog"
    flight = write_synthetic_log(
        path, track, origin, episode_s=(200.0, 80.0), rng=np.random.default_rng(1)
    )
    return path, flight


@pytest.fixture(scope="session")
def synth_dataset(tmp_path_factory, synth_log):
    path, _ = synth_log
    columns, meta = build_dataset([path], DatasetConfig(), progress=False)
    out = tmp_path_factory.mktemp("data") / "synth.npz"
    save_dataset(out, columns, meta)
    return out, Dataset(columns=columns, meta=meta)
