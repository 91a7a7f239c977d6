"""What the companion and the bridge load to start: no torch, scipy or matplotlib.

The companion is what a real aircraft's companion computer runs (numpy inference, no torch
at flight time), and every evaluation flight starts both programs again: a heavy import is
paid per flight (scipy.spatial alone was 0.3 s of each companion start, for d-bar tau*,
which no flight computes)."""

import subprocess
import sys

import pytest

HEAVY = ("torch", "scipy", "matplotlib", "filterpy")


@pytest.mark.parametrize("module", ["companion.cli", "sim_bridge.__main__"])
def test_a_flight_program_starts_without_the_heavy_libraries(module):
    code = (f"import sys, {module}\n"
            f"print(sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r})))")  # fmt: skip
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert r.stdout.strip() == "[]", f"{module} imports {r.stdout.strip()}"
