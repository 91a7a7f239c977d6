"""Run ``python -m companion`` as a real process (for the end-to-end tests)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def companion_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "companion", *args]


def env() -> dict:
    e = dict(os.environ)
    e["PYTHONPATH"] = os.pathsep.join(
        [str(REPO)] + ([e["PYTHONPATH"]] if e.get("PYTHONPATH") else [])
    )
    return e


def run_companion(*args: str, timeout_s: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        companion_cmd(*args), cwd=REPO, env=env(), capture_output=True, text=True, timeout=timeout_s
    )


def start_companion(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        companion_cmd(*args),
        cwd=REPO,
        env=env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def read_summary(path: Path) -> dict:
    return json.loads(Path(path).read_text())
