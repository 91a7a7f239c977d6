"""Start a real ``python -m sim_bridge`` process on a free loopback port (for tests).

    from bridge_fixture import start_bridge, running_bridge

    proc, port = start_bridge("--clock", "lockstep", "--mission", "configs/tracks/task1.yaml")
    ...
    stop_bridge(proc)

    with running_bridge("--clock", "lockstep") as (proc, port):
        conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255)

The bridge binds 127.0.0.1:0 and reports its port through ``--port-file``, so
parallel tests never collide. Extra arguments go straight to the CLI. The
stable API: ``start_bridge(*args, timeout_s=30, env=None) -> (proc, port)``,
``stop_bridge(proc, timeout_s=10) -> returncode``, ``running_bridge(*args)``.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def start_bridge(
    *args: str, timeout_s: float = 30.0, env: dict | None = None
) -> tuple[subprocess.Popen, int]:
    """Launch the bridge; returns (process, UDP port) once it listens."""
    fd, port_file = tempfile.mkstemp(prefix="bridge-port-")
    os.close(fd)
    os.unlink(port_file)
    cmd = [sys.executable, "-m", "sim_bridge", "--listen", "127.0.0.1:0", "--port-file", port_file]
    full_env = dict(os.environ)
    full_env["PYTHONPATH"] = os.pathsep.join(
        [str(REPO)] + ([full_env["PYTHONPATH"]] if full_env.get("PYTHONPATH") else [])
    )
    if env:
        full_env.update(env)
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen(
        [*cmd, *args], cwd=REPO, env=full_env, stdout=subprocess.DEVNULL, stderr=log
    )
    proc.stderr_file = log  # type: ignore[attr-defined]
    deadline = time.monotonic() + timeout_s
    try:
        while time.monotonic() < deadline:
            if proc.poll() is not None:
                raise RuntimeError(f"bridge exited with {proc.returncode}:\n{bridge_stderr(proc)}")
            try:
                text = Path(port_file).read_text().strip()
            except FileNotFoundError:
                text = ""
            if text:
                return proc, int(text)
            time.sleep(0.02)
        raise RuntimeError(f"bridge did not report its port within {timeout_s} s")
    except BaseException:
        stop_bridge(proc)
        raise
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(port_file)


def bridge_stderr(proc: subprocess.Popen) -> str:
    """Everything the bridge wrote to stderr so far (its log)."""
    f = getattr(proc, "stderr_file", None)
    if f is None:
        return ""
    f.seek(0)
    return f.read().decode("utf-8", "replace")


def stop_bridge(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGTERM, wait, SIGKILL if needed; returns the exit code."""
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


@contextlib.contextmanager
def running_bridge(*args: str, **kw) -> Iterator[tuple[subprocess.Popen, int]]:
    proc, port = start_bridge(*args, **kw)
    try:
        yield proc, port
    finally:
        stop_bridge(proc)
