"""Jobs as Ray tasks: embedded on this machine, or on a cluster (``--executor ray``).

Imported only when a command asks for Ray (``executors.make_executor``). With no
address Ray starts embedded with this machine's cores; with ``auto`` or HOST:PORT it
joins a running cluster. Each job is one task with one CPU, which starts its own bridge
and companion (ports chosen on its node) in a node-local workspace. The task returns
its artefacts through the object store; the driver writes the run folder
(``executors`` module docstring). A task whose worker or node dies, or that raises, is
run again ``retries`` times and then reported as a failed job with the reason. Ctrl-C
cancels every outstanding task (their bridges and companions die with their workers)
and re-raises.

Every node needs the same bcpilot installed (same commit: the aircraft configs and the
JSBSim models come from the node's own tree) and the same Ray version; docs/cluster.md.
"""

from __future__ import annotations

import logging
import os
import shutil
import sys
from dataclasses import asdict
from pathlib import Path

from common.errors import ConfigError

from .executors import (
    CommandJob,
    CommandResult,
    ExecutorConfig,
    Progress,
    collect_files,
    make_workspace,
    pack_files,
    plan_paths,
    rewrite_args,
    run_command_job,
    spec_files,
    spec_in_workspace,
    unpack_files,
    workspace_path,
)
from .rollout import EpisodeSpec, RolloutError, fly_episode

log = logging.getLogger("training.ray")

#: A flight's artefacts: record key -> file suffix (what the local executor writes).
ARTEFACTS = {
    "tlog": ".tlog",
    "summary_path": ".summary.json",
    "bridge_log": ".bridge.log",
    "companion_log": ".companion.log",
}


def _import_ray():
    try:
        import ray
    except ImportError as exc:
        raise ConfigError(
            "--executor ray needs Ray: pip install -e '.[cluster]' (or pip install ray)"
        ) from exc
    return ray


def ensure_ray(address: str | None):
    """Ray, initialised once per process: embedded (address None) or joined."""
    ray = _import_ray()
    if not ray.is_initialized():
        opts = dict(include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
        if address is None:
            # Ray runs its workers at nice 15 by default; a flight's bridge and companion
            # inherit it and, on a busy machine, miss their lockstep deadlines. Flights
            # are the work here: run them at normal priority (docs/cluster.md says the
            # same for `ray start`).
            os.environ.setdefault("RAY_worker_niceness", "0")
            ray.init(num_cpus=os.cpu_count() or 1, **opts)
            log.info("Ray started embedded on this machine (%d CPUs)", os.cpu_count() or 1)
        else:
            try:
                ray.init(address=address, **opts)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ConfigError(
                    f"--ray-address {address}: cannot join the cluster: {exc}"
                ) from exc
            log.info("joined the Ray cluster at %s (%s CPUs)", address,
                     ray.cluster_resources().get("CPU"))  # fmt: skip
    return ray


# ---------------------------------------------------------------------------
# What runs on a node
# ---------------------------------------------------------------------------


def remote_flight(spec_fields: dict, files: dict[str, bytes]) -> dict:
    """Fly one spec in a node-local workspace; its record and artefacts' bytes."""
    spec = EpisodeSpec(**spec_fields)
    root = make_workspace(files)
    try:
        try:
            record = fly_episode(spec_in_workspace(spec, str(root / "out")), cwd=root)
        except RolloutError as exc:
            return {"rollout_error": str(exc)}
        artefacts = {}
        for key in ARTEFACTS:
            p = Path(record[key])
            if p.is_file():
                artefacts[key] = p.read_bytes()
        if "mavlink_check" in record:  # its MAVLink twin's files come back beside it
            twin = Path(record["mavlink_check"]["tlog"]).with_suffix("")
            for key, suffix in ARTEFACTS.items():
                p = Path(str(twin) + suffix)
                if p.is_file():
                    artefacts[f"mavlink_check.{key}"] = p.read_bytes()
        return {"record": record, "artefacts": artefacts, "node": os.uname().nodename}
    finally:
        shutil.rmtree(root, ignore_errors=True)


def remote_commands(job_fields: dict, files: dict[str, bytes], driver_python: str) -> dict:
    """Run a command job in a node-local workspace; its result and what it wrote."""
    job = CommandJob(**job_fields)
    root = make_workspace(files)
    try:
        paths = [*job.inputs, *job.outputs]
        cmds = []
        for cmd in job.commands:
            cmd = rewrite_args(cmd, paths)
            if cmd and cmd[0] == driver_python:  # this node's interpreter, not the driver's
                cmd = [sys.executable, *cmd[1:]]
            cmds.append(cmd)
        local = CommandJob(cmds, workspace_path(job.log_path), job.inputs, job.outputs)
        res = run_command_job(local, cwd=str(root))
        back = collect_files(root, [*job.outputs, job.log_path])
        return {"code": res.code, "failed_command": res.failed_command, "files": back}
    finally:
        shutil.rmtree(root, ignore_errors=True)


# ---------------------------------------------------------------------------
# The driver
# ---------------------------------------------------------------------------


def write_flight(spec: EpisodeSpec, out: dict) -> dict:
    """A remote flight's record as the local executor would have left it: artefacts
    in ``spec.out_dir`` under the run's name, the record naming them and the driver's spec."""
    record = dict(out["record"])
    stem = Path(spec.out_dir) / spec.name
    stem.parent.mkdir(parents=True, exist_ok=True)
    for key, suffix in ARTEFACTS.items():
        record[key] = _write_artefact(Path(str(stem) + suffix), out["artefacts"].get(key))
    if "mavlink_check" in record:
        check = record["mavlink_check"] = dict(record["mavlink_check"])
        twin = Path(f"{stem}-mavlink")
        for key, suffix in ARTEFACTS.items():
            path = _write_artefact(Path(str(twin) + suffix),
                                   out["artefacts"].get(f"mavlink_check.{key}"))  # fmt: skip
            if key == "tlog":
                check["tlog"] = path
    record["spec"] = asdict(spec)
    record["node"] = out.get("node")
    return record


def _write_artefact(dest: Path, data: bytes | None) -> str:
    if data is None:
        dest.unlink(missing_ok=True)
    else:
        tmp = dest.with_name(f".{dest.name}.part")
        tmp.write_bytes(data)
        tmp.replace(dest)
    return str(dest)


class RayExecutor:
    """Each job a Ray task with one CPU; at most ``workers`` in flight (default: all)."""

    name = "ray"

    def __init__(self, cfg: ExecutorConfig, *, workers: int | None = None) -> None:
        self.ray = ensure_ray(cfg.ray_address)
        self.cfg = cfg
        self.retries = cfg.retries
        self.workers = workers
        opts = dict(num_cpus=1, max_retries=cfg.retries, retry_exceptions=True)
        self._flight = self.ray.remote(**opts)(remote_flight)
        self._commands = self.ray.remote(**opts)(remote_commands)

    def _run(self, n, submit, finish, fail, bar: Progress, on_result, note) -> list:
        """Submit jobs 0..n-1 (at most ``workers`` outstanding); each lands as
        ``finish(i, value)`` or ``fail(i, reason)``, is passed to ``on_result`` and shown
        on ``bar``. Results in job order. Ctrl-C cancels the rest and re-raises."""
        ray = self.ray
        queue = list(range(n))
        pending: dict = {}
        results: dict = {}
        try:
            while queue or pending:
                while queue and (self.workers is None or len(pending) < self.workers):
                    i = queue.pop(0)
                    pending[submit(i)] = i
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    i = pending.pop(ref)
                    try:
                        value = ray.get(ref)
                    except Exception as exc:  # the task failed after its retries
                        reason = f"{type(exc).__name__} after {self.retries} retries: "
                        results[i] = fail(i, reason + (str(exc).strip().splitlines() or [""])[-1])
                    else:
                        results[i] = finish(i, value)
                    if on_result:
                        on_result(i, results[i])
                    bar.update(note(i, results[i]))
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            log.warning("cancelled %d outstanding Ray task(s)", len(pending))
            raise
        finally:
            bar.close()
        return [results[i] for i in range(n)]

    def flights(self, specs, experts, *, scoring, desc, progress, on_result):
        specs = plan_paths(specs, self.cfg)
        failed_flight, score_record = scoring.failed_flight, scoring.score_record
        cache: dict[str, bytes] = {}

        def submit(i):
            spec = specs[i]
            paths = spec_files(spec)
            for p in paths:
                if p not in cache:
                    cache[p] = pack_files([p])[workspace_path(p)]
            files = {workspace_path(p): cache[p] for p in paths}
            return self._flight.remote(asdict(spec), files)

        def finish(i, out):
            if "rollout_error" in out:
                return failed_flight(specs[i], "rollout error", out["rollout_error"])
            return score_record(write_flight(specs[i], out), experts[i])

        return self._run(len(specs), submit, finish,
                         lambda i, reason: failed_flight(specs[i], "executor error", reason),
                         Progress(len(specs), desc, "flight", progress), on_result,
                         lambda i, r: f"{specs[i].name}: {r['exit_reason']}")  # fmt: skip

    def commands(self, jobs, *, desc, progress, on_result):
        def submit(i):
            job = jobs[i]
            return self._commands.remote(asdict(job), pack_files(job.inputs), sys.executable)

        def finish(i, out):
            unpack_files(out["files"], [*jobs[i].outputs, jobs[i].log_path])
            return CommandResult(out["code"], out["failed_command"])

        return self._run(len(jobs), submit, finish, lambda i, reason: CommandResult(-1, reason),
                         Progress(len(jobs), desc, "job", progress), on_result,
                         lambda i, r: f"{jobs[i].log_path}: exit {r.code}")  # fmt: skip
