"""Child processes (a bridge, a companion) that a flight or an environment starts.

- ``PREEXEC``: on Linux the child gets SIGTERM when the process that started it dies
  (PR_SET_PDEATHSIG), so a killed pool worker, Ray task or environment never leaves a
  bridge or companion behind;
- ``wait_port``: the port a ``--port-file`` bridge reports once it listens;
- ``stop_process``: SIGTERM, then SIGKILL after a timeout;
- ``tail_text``: the last lines of a child's log, for error messages.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

from .errors import BcpilotError


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


#: ``preexec_fn`` for ``subprocess.Popen``: the child dies with its parent (Linux).
PREEXEC = _die_with_parent if sys.platform.startswith("linux") else None


def wait_port(
    port_file: Path,
    proc: subprocess.Popen,
    timeout_s: float,
    log_path: Path,
    *,
    error: type[BcpilotError] = BcpilotError,
) -> int:
    """The port the bridge wrote to ``port_file``; ``error`` if it exits or takes too long."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise error(
                f"bridge exited with code {proc.returncode} before listening; see {log_path}:\n"
                + tail_text(log_path)
            )
        if port_file.exists():
            text = port_file.read_text().strip()
            if text.isdigit():
                return int(text)
        time.sleep(0.02)
    raise error(f"bridge did not report its port within {timeout_s:g} s; see {log_path}")


def tail_text(path: Path, n: int = 15) -> str:
    """The last ``n`` lines of a text file ("" if unreadable)."""
    try:
        return "\n".join(path.read_text(errors="replace").splitlines()[-n:])
    except OSError:
        return ""


def stop_process(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGTERM, wait, then SIGKILL; the return code."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode
