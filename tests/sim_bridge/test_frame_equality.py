"""A pure speed change changes no flight (issue 18): frame by frame against stored traces.

Each case flies the expert for 25 s of vehicle time (251 frames) against a lockstep bridge
with a fixed seed, and compares every field of every telemetry message the companion
received and of every RC_CHANNELS_OVERRIDE it answered with, exactly, with the trace that
the code of 2026-12-17 (before the bridge's per-frame speedups) recorded
(``tests/sim_bridge/data/lockstep_*.npz``; ``python tests/sim_bridge/flight_trace.py``
records them anew, which only a change that means to alter flights may do).
"""

import numpy as np
import pytest
from flight_trace import CASES, COMMAND, TELEMETRY, fly, reference_path, trace

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(("name", "config", "seed"), CASES, ids=[c[0] for c in CASES])
def test_lockstep_flight_matches_the_stored_trace(tmp_path, name, config, seed):
    tlog = tmp_path / "flight.tlog"
    fly(config, seed, tlog)
    got = trace(tlog)
    ref = np.load(reference_path(name))
    assert sorted(got) == sorted(ref.files)
    for t in (*TELEMETRY, COMMAND):
        assert list(got[f"{t}.fields"]) == list(ref[f"{t}.fields"]), t
        a, b = got[t], ref[t]
        assert a.shape == b.shape, f"{t}: {a.shape} frames x fields, stored {b.shape}"
        diff = ~((a == b) | (np.isnan(a) & np.isnan(b)))
        if diff.any():
            i, j = np.argwhere(diff)[0]
            raise AssertionError(
                f"{name}: {t}.{got[f'{t}.fields'][j]} differs first at frame {i} "
                f"(got {a[i, j]!r}, stored {b[i, j]!r}; {int(diff.any(axis=1).sum())} frames differ)"
            )
    assert np.ptp(ref["ATTITUDE"][:, 1]) > 0.01  # the expert did fly something
