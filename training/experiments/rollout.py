"""One flight: a bridge, a companion, a tlog; over real MAVLink, or in one process.

``fly_episode(spec) -> dict`` is a pure function of its spec (no shared
state): it starts ``python -m sim_bridge`` in lockstep on a free port and
``python -m companion`` against it, waits for the companion to finish,
stops the bridge, and returns what happened plus the paths of the run's
artefacts (tlog, companion summary JSON, process logs). A cluster engine can
run it anywhere the package is installed.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from common.errors import BcpilotError
from common.procs import PREEXEC, stop_process, tail_text, wait_port
from common.trackfile import load_track

#: The companion's exit code when the vehicle's heartbeat is lost for 2 s.
EXIT_LINK_LOST = 3

#: Companion exit codes (docs/ARCHITECTURE.md).
EXIT_REASONS = {
    0: "completed",
    1: "error",
    2: "usage",
    EXIT_LINK_LOST: "link lost",
    4: "vehicle emergency (crash / out of envelope) or failsafe",
    5: "time limit before the track was complete",
    6: "vehicle left MANUAL",
}


class RolloutError(BcpilotError):
    """A rollout could not be run at all (the bridge did not start, ...)."""


@dataclass(frozen=True)
class EpisodeSpec:
    """Everything that defines one flight. Same spec => same flight."""

    name: str
    """Run name; artefacts are ``out_dir/name.*``."""
    out_dir: str
    """Folder for the tlog, summary and process logs."""
    pilot: str
    """Companion pilot: ``expert``, ``neutral`` or ``bc:POLICY.npz``."""
    track: str
    """Track file (configs/tracks/*.yaml); the bridge stores it as its mission and the
    companion downloads it from the vehicle, so every tlog carries its own waypoints."""
    aircraft: str = "f16"
    """Aircraft config name (configs/aircraft/NAME.yaml)."""
    seed: int = 0
    """Seeds the bridge (initial-condition jitter, sensor noise) and the companion."""
    laps: int | None = None
    """Stop after this many laps (closed tracks)."""
    waypoints: int | None = None
    """Stop after this many waypoints (any track)."""
    max_sim_s: float = 3600.0
    """Simulation-time limit, s; reaching it is a failure to complete."""
    wall_timeout_s: float = 900.0
    """Wall-clock limit for the whole episode, s."""
    bridge_config: str | None = None
    """Extra bridge config file (``--config``)."""
    companion_config: str | None = None
    """Extra companion config file (``--config``)."""
    shadow: str | None = None
    """Companion ``--shadow`` pilot (DAgger labels in the tlog), or None."""
    path: str = "mavlink"
    """How it is flown, never what: ``mavlink`` (two processes over UDP, the product
    path), ``inprocess`` (the same bridge and companion code in one process, no
    sockets: ``inprocess.fly_inprocess``) or ``checked`` (in process, then again over
    MAVLink as ``NAME-mavlink``, the two compared frame by frame: ``pathcheck``). Same
    spec otherwise => same flight (tests/training/experiments/test_inprocess.py)."""

    def __post_init__(self) -> None:
        if self.path not in FLIGHT_PATHS:
            raise ValueError(f"path must be one of {FLIGHT_PATHS}, got {self.path!r}")


#: The two ways to fly an EpisodeSpec.
FLIGHT_PATHS = ("mavlink", "inprocess", "checked")


def _python() -> str:
    return sys.executable


def _leg_m(track_file: str, cwd: str | None) -> float:
    path = Path(track_file)
    if cwd is not None and not path.is_absolute():
        path = Path(cwd) / path
    return load_track(str(path))[0].leg_m


def bridge_argv(spec: EpisodeSpec, port_file: Path) -> list[str]:
    """``python -m sim_bridge`` arguments of a spec (both paths parse these)."""
    argv = [
        "--aircraft", spec.aircraft,
        "--listen", "127.0.0.1:0",
        "--port-file", str(port_file),
        "--clock", "lockstep",
        "--mission", spec.track,
        "--seed", str(spec.seed),
    ]  # fmt: skip
    if spec.bridge_config:
        argv += ["--config", spec.bridge_config]
    return argv


def companion_argv(spec: EpisodeSpec, connect: str, stem: Path, cwd) -> list[str]:
    """``python -m companion`` arguments of a spec (both paths parse these)."""
    argv = [
        "--connect", connect,
        "--pilot", spec.pilot,
        "--mission-from-vehicle",
        # the track's nominal d (task 3: 10 km, not its shortest leg of 11 km)
        "--leg-m", repr(_leg_m(spec.track, cwd)),
        "--aircraft", spec.aircraft,
        "--seed", str(spec.seed),
        "--record", str(stem.with_suffix(".tlog")),
        "--summary", str(stem.with_suffix(".summary.json")),
        "--max-sim-s", str(spec.max_sim_s),
        "--quiet",
    ]  # fmt: skip
    if spec.laps is not None:
        argv += ["--laps", str(spec.laps)]
    if spec.waypoints is not None:
        argv += ["--waypoints", str(spec.waypoints)]
    if spec.companion_config:
        argv += ["--config", spec.companion_config]
    if spec.shadow:
        argv += ["--shadow", spec.shadow]
    return argv


def artefacts(spec: EpisodeSpec) -> Path:
    """The run's stem (``out_dir/name``), with last run's tlog and summary removed."""
    out = Path(spec.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    stem = out / spec.name
    for suffix in (".tlog", ".summary.json", ".port"):
        stem.with_suffix(suffix).unlink(missing_ok=True)
    return stem


def episode_record(spec: EpisodeSpec, stem: Path, code: int, bridge_code, wall_s: float) -> dict:
    """The JSON-able record of a flown spec (the same for both paths)."""
    summary = stem.with_suffix(".summary.json")
    companion_log = stem.with_suffix(".companion.log")
    record: dict = {
        "spec": asdict(spec),
        "path": spec.path,
        "exit_code": code,
        "exit_reason": EXIT_REASONS.get(
            code, "wall-clock timeout" if code == -1 else f"code {code}"
        ),
        "bridge_exit_code": bridge_code,
        "wall_s": wall_s,
        "tlog": str(stem.with_suffix(".tlog")),
        "summary_path": str(summary),
        "bridge_log": str(stem.with_suffix(".bridge.log")),
        "companion_log": str(companion_log),
    }
    try:
        record["summary"] = json.loads(summary.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        record["summary"] = None
        record["summary_error"] = (
            f"{summary}: {exc}; companion log tail:\n{tail_text(companion_log)}"
        )
    return record


def fly_episode(spec: EpisodeSpec, *, cwd: str | Path | None = None) -> dict:
    """Fly one episode on ``spec.path``; returns a JSON-able record (see module
    docstring). The bridge and companion run in ``cwd`` (default: this one), which the
    spec's relative track and config paths are relative to."""
    if spec.path != "mavlink":
        from .inprocess import fly_checked, fly_inprocess

        return (fly_inprocess if spec.path == "inprocess" else fly_checked)(spec, cwd=cwd)
    stem = artefacts(spec)
    port_file = stem.with_suffix(".port")
    bridge_log = stem.with_suffix(".bridge.log")
    companion_log = stem.with_suffix(".companion.log")
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    t0 = time.monotonic()
    with open(bridge_log, "wb") as blog:
        bridge = subprocess.Popen([_python(), "-m", "sim_bridge", *bridge_argv(spec, port_file)],
                                  stdout=blog, stderr=subprocess.STDOUT, env=env,
                                  cwd=cwd, preexec_fn=PREEXEC)  # fmt: skip
    try:
        port = wait_port(port_file, bridge, 60.0, bridge_log, error=RolloutError)
        comp_cmd = [_python(), "-m", "companion",
                    *companion_argv(spec, f"udpout:127.0.0.1:{port}", stem, cwd)]  # fmt: skip
        with open(companion_log, "wb") as clog:
            comp = subprocess.Popen(comp_cmd, stdout=clog, stderr=subprocess.STDOUT, env=env,
                                    cwd=cwd, preexec_fn=PREEXEC)  # fmt: skip
            try:
                code = comp.wait(timeout=spec.wall_timeout_s)
            except subprocess.TimeoutExpired:
                code = -1
            finally:
                stop_process(comp)  # no-op once it has exited; never leave one running
    finally:
        bridge_code = stop_process(bridge)
        port_file.unlink(missing_ok=True)
    return episode_record(spec, stem, code, bridge_code, time.monotonic() - t0)
