"""Where independent jobs run: this machine's process pool, or a Ray cluster.

Every figure is a batch of independent jobs of two kinds:

``EpisodeSpec``  one flight (a bridge + companion pair, ``rollout.fly_episode``),
                 scored on the driver (``scoring.score_run``);
``CommandJob``   the documented commands of one demonstration set (dataset + train,
                 or dagger), with the files they read and the folders they write.

An ``Executor`` runs a batch and returns results in job order, calling ``on_result``
as each lands, with one progress display (a tqdm bar on a terminal, log lines
otherwise). ``LocalExecutor`` (the default) is a process pool on this machine.
``RayExecutor`` (``training.experiments.ray_executor``; Ray is imported only when it
is asked for) runs each job as a Ray task on whichever node it lands on.

No shared filesystem is assumed. A job carries the bytes of the files it names
(``pack_files``) and runs in a node-local workspace laid out like the driver's working
directory (the node's own ``configs/`` first, the shipped files over it); the task
returns what it wrote, and the driver writes it where the local executor would have.
So the run folder is the same either way.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, Protocol

from tqdm import tqdm

from common.errors import BcpilotError, ConfigError

from .rollout import EpisodeSpec

log = logging.getLogger("training.executors")

#: The repository (or installed tree) this runtime runs from: its configs/ seed a workspace.
PACKAGE_ROOT = Path(__file__).resolve().parents[2]


@dataclass(frozen=True)
class ExecutorConfig:
    """Which executor runs a batch (the ``executor:`` section of a study or demo config)."""

    kind: Literal["local", "ray"] = "local"
    """local: a process pool on this machine; ray: Ray tasks (embedded or a cluster)."""
    ray_address: str | None = None
    """ray only: None starts Ray embedded on this machine with its cores; ``auto`` or
    HOST:PORT joins a running cluster (``ray start --head``)."""
    retries: int = 1
    """ray only: a task whose worker or node dies is run again this many times, then
    reported as a failed job with the reason."""
    flights: Literal["inprocess", "mavlink"] = "inprocess"
    """How its flights fly (never what they fly: ``rollout.EpisodeSpec.path``):
    ``inprocess``, the bridge's and the companion's own code in one process without
    sockets (``inprocess.py``); ``mavlink``, two processes over UDP on 127.0.0.1, as a
    real aircraft's companion flies. Each result says which path flew it."""
    mavlink_check: int = 1
    """inprocess: the first this many flights of every batch fly once more over MAVLink
    and are compared with their in-process flight frame by frame (``pathcheck.py``);
    ``check_paths`` fails the caller loudly on any difference."""

    def __post_init__(self) -> None:
        if self.retries < 0:
            raise ValueError(f"retries must be >= 0, got {self.retries}")
        if self.mavlink_check < 0:
            raise ValueError(f"mavlink_check must be >= 0, got {self.mavlink_check}")
        if self.kind == "local" and self.ray_address is not None:
            raise ValueError("ray_address needs kind: ray")


@dataclass(frozen=True)
class CommandJob:
    """Commands run in order in one working directory (a set's dataset + training)."""

    commands: list[list[str]]
    """argv lists; paths in them are relative to the working directory (or absolute)."""
    log_path: str
    """Where the commands' output goes."""
    inputs: list[str] = field(default_factory=list)
    """Files the commands read (shipped to a remote node)."""
    outputs: list[str] = field(default_factory=list)
    """Files or folders the commands write (brought back from a remote node)."""


@dataclass(frozen=True)
class CommandResult:
    code: int
    """0, or the exit status of the first command that failed (-1: the job itself failed)."""
    failed_command: str = ""
    """That command, or the executor's reason."""


@dataclass(frozen=True)
class FlightScoring:
    """How the caller turns flights into results. An executor runs jobs; scoring belongs
    to the caller (``evaluate.SCORING``), which hands these in. Module-level functions, so
    a process pool can send them to its workers."""

    fly_and_score: Callable[[EpisodeSpec, Any], dict]
    """Fly one spec and score it, in a worker (where the flight's files are)."""
    score_record: Callable[[dict, Any], dict]
    """Score a rollout record on the driver (the Ray executor flies remotely)."""
    failed_flight: Callable[[EpisodeSpec, str, str], dict]
    """The result of a flight that could not be flown (spec, reason, failure)."""


class Executor(Protocol):
    name: str

    def flights(
        self,
        specs: Sequence[EpisodeSpec],
        experts: Sequence,
        *,
        scoring: FlightScoring,
        desc: str,
        progress: bool,
        on_result: Callable[[int, dict], None] | None,
    ) -> list[dict]: ...

    def commands(
        self,
        jobs: Sequence[CommandJob],
        *,
        desc: str,
        progress: bool,
        on_result: Callable[[int, CommandResult], None] | None,
    ) -> list[CommandResult]: ...


def make_executor(cfg: ExecutorConfig | None = None, *, workers: int | None = None) -> Executor:
    """The executor a config names; ``workers`` bounds concurrent jobs (default: cores)."""
    cfg = cfg or ExecutorConfig()
    if cfg.kind == "local":
        return LocalExecutor(workers, cfg)
    if cfg.kind == "ray":
        from .ray_executor import RayExecutor

        return RayExecutor(cfg, workers=workers)
    raise ConfigError(f"unknown executor {cfg.kind!r}: use local or ray")


def executor_from_args(args, base: ExecutorConfig | None = None) -> ExecutorConfig:
    """``--executor`` / ``--ray-address`` / ``--flight-path`` / ``--mavlink-check`` over a
    config's executor section."""
    cfg = base or ExecutorConfig()
    kind = getattr(args, "executor", None) or cfg.kind
    address = getattr(args, "ray_address", None)
    if address is not None and kind != "ray":
        raise ConfigError("--ray-address needs --executor ray")
    try:
        check = getattr(args, "mavlink_check", None)
        return replace(cfg, kind=kind, ray_address=address if address else cfg.ray_address,
                       flights=getattr(args, "flight_path", None) or cfg.flights,
                       mavlink_check=cfg.mavlink_check if check is None else check)  # fmt: skip
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc


def plan_paths(specs: Sequence[EpisodeSpec], cfg: ExecutorConfig) -> list[EpisodeSpec]:
    """The batch's specs on the configured path: in process, the first ``mavlink_check``
    of them checked against MAVLink (``rollout.EpisodeSpec.path``)."""
    if cfg.flights == "mavlink":
        return [replace(s, path="mavlink") for s in specs]
    return [replace(s, path="checked" if i < cfg.mavlink_check else "inprocess")
            for i, s in enumerate(specs)]  # fmt: skip


class PathMismatchError(BcpilotError):
    """A flight flown in process differs from the same flight over MAVLink."""


def check_paths(results: Sequence[dict], what: str) -> dict:
    """The MAVLink checks among ``results``: ``{"checked", "identical", "not_comparable"}``
    counts. Raises PathMismatchError, naming the flights and their first differences, if
    any checked flight differs: the in-process figures cannot be trusted then."""
    checks = [(r.get("name", "?"), r["mavlink_check"]) for r in results if "mavlink_check" in r]
    bad = [(n, c) for n, c in checks if c.get("comparable") and not c.get("identical")]
    out = {"checked": len(checks),
           "identical": sum(1 for _, c in checks if c.get("comparable") and c.get("identical")),
           "not_comparable": sum(1 for _, c in checks if not c.get("comparable"))}  # fmt: skip
    for name, c in checks:
        if not c.get("comparable"):
            log.warning("%s: %s (%s)", what, c.get("why"), name)
    if bad:
        lines = "; ".join(f"{n}: {', '.join(c.get('differences', [])[:3])}" for n, c in bad)
        raise PathMismatchError(
            f"{what}: {len(bad)} of {len(checks)} flights checked over MAVLink differ from "
            f"their in-process flight: {lines}. The in-process figures are not the product "
            "path's; rerun with --flight-path mavlink and report this as a bug."
        )
    return out


def add_executor_arguments(p) -> None:
    p.add_argument("--executor", choices=["local", "ray"], default=None,
                   help="where jobs run: local process pool (default) or ray")  # fmt: skip
    p.add_argument("--ray-address", default=None, metavar="auto|HOST:PORT",
                   help="join this Ray cluster (default with --executor ray: start Ray "
                        "embedded on this machine)")  # fmt: skip
    p.add_argument("--flight-path", choices=["inprocess", "mavlink"], default=None,
                   help="fly in one process without sockets (the default) or over MAVLink "
                        "UDP, two processes per flight")  # fmt: skip
    p.add_argument("--mavlink-check", type=int, default=None, metavar="N",
                   help="in process: fly the first N flights of each batch again over MAVLink "
                        "and stop if any differs frame by frame (default 1; 0: none)")  # fmt: skip


# ---------------------------------------------------------------------------
# Progress: one display for every executor
# ---------------------------------------------------------------------------


class Progress:
    """A tqdm bar on a terminal; a log line per finished job otherwise."""

    def __init__(self, total: int, desc: str, unit: str, enabled: bool) -> None:
        self.total, self.desc, self.done = total, desc, 0
        self.enabled = enabled
        self.bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr,
                        disable=not (enabled and sys.stderr.isatty()))  # fmt: skip

    def update(self, note: str) -> None:
        self.done += 1
        self.bar.update(1)
        self.bar.set_postfix_str(note)
        if self.enabled and self.bar.disable:
            log.info("%s %d/%d: %s", self.desc, self.done, self.total, note)

    def close(self) -> None:
        self.bar.close()


# ---------------------------------------------------------------------------
# Local: a process pool on this machine
# ---------------------------------------------------------------------------


def _mp_context():
    """The platform's default start method, except beside a live Ray driver: a fork of
    a process holding Ray's gRPC threads crashes when the child's garbage collector tears
    the inherited client down (SIGSEGV in ``~GcsClient``), so workers then come from a
    fork server. (A fork server re-imports ``__main__`` by path: a driver script needs
    the usual ``if __name__ == "__main__":`` guard, and a script piped on stdin cannot
    use it, which is why it is not the default.)"""
    import multiprocessing

    ray = sys.modules.get("ray")
    if ray is not None and getattr(ray, "is_initialized", lambda: False)():
        return multiprocessing.get_context("forkserver")
    return multiprocessing.get_context()


def _workers(workers: int | None, n_jobs: int) -> int:
    return max(1, min(workers or os.cpu_count() or 1, n_jobs or 1))


def run_command_job(job: CommandJob, cwd: str | None = None) -> CommandResult:
    """Run a job's commands in order, output to its log; stops at the first failure."""
    log_path = Path(cwd or ".") / job.log_path
    log_path.parent.mkdir(parents=True, exist_ok=True)
    with open(log_path, "w") as fh:
        for cmd in job.commands:
            fh.write("$ " + " ".join(cmd) + "\n")
            fh.flush()
            code = subprocess.run(cmd, stdout=fh, stderr=subprocess.STDOUT, cwd=cwd).returncode
            if code != 0:
                return CommandResult(code, " ".join(cmd))
    return CommandResult(0)


class LocalExecutor:
    """Jobs in a process pool on this machine (``workers`` processes, default: cores)."""

    name = "local"

    def __init__(self, workers: int | None = None, cfg: ExecutorConfig | None = None) -> None:
        self.workers = workers
        self.cfg = cfg or ExecutorConfig()

    def flights(self, specs, experts, *, scoring, desc, progress, on_result):
        specs = plan_paths(specs, self.cfg)
        calls = [(scoring.fly_and_score, (s, e)) for s, e in zip(specs, experts, strict=True)]
        return self._pool(calls, Progress(len(specs), desc, "flight", progress), on_result,
                          lambda i, r: f"{specs[i].name}: {r['exit_reason']}")  # fmt: skip

    def commands(self, jobs, *, desc, progress, on_result):
        calls = [(run_command_job, (j,)) for j in jobs]
        return self._pool(calls, Progress(len(jobs), desc, "job", progress), on_result,
                          lambda i, r: f"{jobs[i].log_path}: exit {r.code}")  # fmt: skip

    def _pool(self, calls, bar: Progress, on_result, note) -> list:
        """Run ``fn(*args)`` for each call in a process pool; results in call order."""
        from concurrent.futures import ProcessPoolExecutor, as_completed

        results: dict = {}
        ctx = _mp_context()
        workers = _workers(self.workers, len(calls))
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futs = {pool.submit(fn, *args): i for i, (fn, args) in enumerate(calls)}
            for fut in as_completed(futs):
                i = futs[fut]
                results[i] = fut.result()
                if on_result:
                    on_result(i, results[i])
                bar.update(note(i, results[i]))
        bar.close()
        return [results[i] for i in range(len(calls))]


# ---------------------------------------------------------------------------
# Shipping files to a node and back (no shared filesystem)
# ---------------------------------------------------------------------------


def workspace_path(path: str | Path) -> str:
    """Where a driver path lives in a node's workspace: a relative path as it is, an
    absolute one (or one that climbs out with '..') under ``_abs/``."""
    p = Path(path)
    if not p.is_absolute() and ".." not in p.parts:
        return p.as_posix()
    return "_abs" + Path(os.path.abspath(p)).as_posix()


def rewrite_args(cmd: list[str], paths: Sequence[str]) -> list[str]:
    """A command with every argument that is one of ``paths`` (or bc:PATH) mapped to
    its workspace path."""
    mapping = {str(p): workspace_path(p) for p in paths}
    out = []
    for a in cmd:
        if a in mapping:
            out.append(mapping[a])
        elif a.startswith("bc:") and a[3:] in mapping:
            out.append("bc:" + mapping[a[3:]])
        else:
            out.append(a)
    return out


def pack_files(paths: Sequence[str | Path]) -> dict[str, bytes]:
    """{workspace path: bytes} of every named file (a missing one is a clear error)."""
    files = {}
    for p in paths:
        try:
            files[workspace_path(p)] = Path(p).read_bytes()
        except OSError as exc:
            raise BcpilotError(f"{p}: cannot ship this file to a worker: {exc}") from exc
    return files


def make_workspace(files: dict[str, bytes]) -> Path:
    """A node-local folder laid out like the driver's working directory: this node's
    ``configs/`` first, then the shipped files over it."""
    root = Path(tempfile.mkdtemp(prefix="bcpilot-job-"))
    if (PACKAGE_ROOT / "configs").is_dir():
        shutil.copytree(PACKAGE_ROOT / "configs", root / "configs")
    for rel, data in files.items():
        dest = root / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_bytes(data)
    return root


def collect_files(root: Path, outputs: Sequence[str]) -> dict[str, bytes]:
    """{workspace path: bytes} of every file under the workspace's ``outputs``."""
    files = {}
    for out in outputs:
        p = root / workspace_path(out)
        found = [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file())
        for q in found:
            files[q.relative_to(root).as_posix()] = q.read_bytes()
    return files


def unpack_files(files: dict[str, bytes], outputs: Sequence[str]) -> list[Path]:
    """Write a job's returned files where the driver's own paths put them; each file
    atomically (temp + rename), so an interrupted unpack never leaves a partial file."""
    back = {workspace_path(o): Path(o) for o in outputs}
    written = []
    for rel, data in files.items():
        dest = None
        for w, driver in back.items():
            if rel == w:
                dest = driver
            elif rel.startswith(w.rstrip("/") + "/"):
                dest = driver / rel[len(w.rstrip("/")) + 1 :]
            if dest is not None:
                break
        if dest is None:
            raise BcpilotError(f"a worker returned {rel}, which is under none of {list(back)}")
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = dest.with_name(f".{dest.name}.part")
        tmp.write_bytes(data)
        tmp.replace(dest)
        written.append(dest)
    return written


def spec_files(spec: EpisodeSpec) -> list[str]:
    """The driver files a flight reads: its track, configs and policy files."""
    paths = [spec.track, spec.bridge_config, spec.companion_config]
    for pilot in (spec.pilot, spec.shadow):
        if pilot and pilot.startswith("bc:"):
            paths.append(pilot[3:])
    return [p for p in paths if p]


def spec_in_workspace(spec: EpisodeSpec, out_dir: str) -> EpisodeSpec:
    """The spec with its file paths mapped into a workspace and its artefacts in ``out_dir``."""

    def pilot(p: str | None) -> str | None:
        return "bc:" + workspace_path(p[3:]) if p and p.startswith("bc:") else p

    def maybe(p: str | None) -> str | None:
        return workspace_path(p) if p else None

    return replace(spec, out_dir=out_dir, track=workspace_path(spec.track),
                   bridge_config=maybe(spec.bridge_config),
                   companion_config=maybe(spec.companion_config),
                   pilot=pilot(spec.pilot), shadow=pilot(spec.shadow))  # fmt: skip
