"""Task names -> track files, resolved against the repository (not the working directory).

Pure: no simulator, no link (training imports it, as ``envs.spaces`` and ``envs.reward``).
"""

from __future__ import annotations

from pathlib import Path

from common.errors import ConfigError
from common.tasks import TASKS

#: The repository root: task, aircraft and bridge config paths are relative to it.
REPO = Path(__file__).resolve().parent.parent


def track_file(task: str) -> Path:
    """A task name (task1..3) or a track file -> the track file."""
    if task in TASKS:
        return REPO / TASKS[task]
    if Path(task).is_file():
        return Path(task)
    raise ConfigError(f"unknown task {task!r}: use one of {sorted(TASKS)} or a track file path")


def repo_path(path: str | None) -> str | None:
    """``path`` as given when it exists (or is None), else under the repository if it is there."""
    if path is None or Path(path).is_file() or not (REPO / path).is_file():
        return path
    return str(REPO / path)
