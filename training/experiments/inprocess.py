"""One flight in this process: the bridge's and the companion's own code, no sockets.

``fly_inprocess(spec)`` flies what ``rollout.fly_episode`` flies over UDP, from the
same arguments (``rollout.bridge_argv`` / ``companion_argv``, parsed by the two
programs' own parsers):

    sim_bridge.__main__.build_bridge (a Bridge on a MemoryLink)
        <- companion.loopback (a pymavlink connection whose transport is that link)
        <- companion.cli.fly (the companion's start-up and control loop, unchanged)

Every message is still packed and parsed by pymavlink, the tlog is the same stream of
messages, and the frames are identical to the UDP flight's
(tests/training/experiments/test_inprocess.py flies one seed both ways). What it saves
is two process starts, the loopback wake-ups and the syscalls of every frame. Both
sides run on ``companion.loopback.VirtualClock``, so a busy machine can never make a
lockstep flight time out or lose its heartbeat. The process logs go to the same
``NAME.bridge.log`` and ``NAME.companion.log`` files as on the MAVLink path.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import logging
import os
import time
import traceback
from pathlib import Path

from common.errors import BcpilotError

from .rollout import (
    EpisodeSpec,
    RolloutError,
    artefacts,
    bridge_argv,
    companion_argv,
    episode_record,
)

_FORMAT = "%(asctime)s %(name)s %(levelname)s: %(message)s"


@contextlib.contextmanager
def _working_dir(cwd):
    if cwd is None:
        yield
        return
    before = os.getcwd()
    os.chdir(cwd)
    try:
        yield
    finally:
        os.chdir(before)


@contextlib.contextmanager
def _process_logs(bridge_log: Path, companion_log: Path):
    """The two programs' logging as their processes would have it: the bridge's loggers
    at INFO into its log, everything else at WARNING (``--quiet``) into the companion's,
    and the companion's final line (stdout) there too. Restored afterwards."""
    root = logging.getLogger()
    bridge = logging.getLogger("sim_bridge")
    saved = (root.handlers[:], root.level, bridge.handlers[:], bridge.level, bridge.propagate)
    with open(bridge_log, "w") as bfh, open(companion_log, "w") as cfh:
        bh, ch = logging.StreamHandler(bfh), logging.StreamHandler(cfh)
        bh.setFormatter(logging.Formatter(_FORMAT))
        ch.setFormatter(logging.Formatter(_FORMAT))
        root.handlers, root.level = [ch], logging.WARNING
        bridge.handlers, bridge.level, bridge.propagate = [bh], logging.INFO, False
        try:
            with contextlib.redirect_stdout(cfh):
                yield cfh
        finally:
            root.handlers, root.level = saved[0], saved[1]
            bridge.handlers, bridge.level, bridge.propagate = saved[2], saved[3], saved[4]


def fly_inprocess(spec: EpisodeSpec, *, cwd: str | Path | None = None) -> dict:
    """Fly ``spec`` in this process; the same record as ``rollout.fly_episode``."""
    import companion.cli as ccli
    import sim_bridge.__main__ as bmain
    from companion.loopback import VirtualClock, WallClockTimeout, open_loopback

    stem = artefacts(spec)
    absolute = stem.absolute()  # the argv's paths outlive the change of directory
    t0 = time.monotonic()
    code, bridge_code = 1, 0
    with _process_logs(stem.with_suffix(".bridge.log"), stem.with_suffix(".companion.log")) as out:
        with _working_dir(cwd):
            clock = VirtualClock()
            try:
                bargs = bmain.build_parser().parse_args(
                    bridge_argv(spec, absolute.with_suffix(".port"))
                )
                bridge, *_ = bmain.build_bridge(bargs, memory_link=True, wall_clock=clock)
            except (BcpilotError, OSError, SystemExit) as exc:
                raise RolloutError(f"{spec.name}: the bridge did not start: {exc}") from exc
            try:
                cargs = ccli.build_parser().parse_args(
                    companion_argv(spec, "in-process", absolute, cwd)
                )
                code = ccli.fly(cargs, open_conn=lambda _device, cfg: open_loopback(
                    bridge, clock, cfg, wall_timeout_s=spec.wall_timeout_s))  # fmt: skip
            except WallClockTimeout as exc:  # as rollout stops a companion that runs too long
                print(f"companion: {exc}", file=out)
                code = -1
            except Exception:  # a bug must cost this flight, not the study: as a crashed process
                traceback.print_exc(file=out)
                code = 1
            finally:
                gc.unfreeze()  # Companion.run froze the flight's objects; this process lives on
                logging.getLogger("sim_bridge").info(
                    "stopping at t=%.1f s sim, frame %d; rejected: %s",
                    bridge.t_s, bridge.frame, bridge.rejects.summary(),
                )  # fmt: skip
                bridge.close()
    return episode_record(spec, stem, code, bridge_code, time.monotonic() - t0)


def fly_checked(spec: EpisodeSpec, *, cwd: str | Path | None = None) -> dict:
    """``spec`` in process (the record's figures), then over MAVLink as ``NAME-mavlink``;
    ``record["mavlink_check"]`` says whether the two are the same flight, frame by frame.

    A MAVLink twin that lost its link or whose bridge advanced without a command
    (lockstep timeouts: a machine too busy for the lockstep) is not comparable, and says
    so; anything else that differs is a difference in the frame code."""
    from .pathcheck import compare_flights, lockstep_timeouts
    from .rollout import fly_episode

    record = fly_inprocess(spec, cwd=cwd)
    twin = fly_episode(dataclasses.replace(spec, name=f"{spec.name}-mavlink", path="mavlink"),
                       cwd=cwd)  # fmt: skip
    check: dict = {"tlog": twin["tlog"], "exit_code": twin["exit_code"]}
    timeouts = lockstep_timeouts(twin["bridge_log"])
    if twin["exit_code"] == 3 or timeouts:
        why = "link lost" if twin["exit_code"] == 3 else f"{timeouts} lockstep timeouts"
        check.update(comparable=False, why=f"the MAVLink flight is not comparable: {why}")
    elif not (Path(record["tlog"]).is_file() and Path(twin["tlog"]).is_file()):
        check.update(comparable=True, identical=False, frames=[0, 0],
                     differences=["a tlog is missing"])  # fmt: skip
    else:
        check.update(comparable=True, **compare_flights(record["tlog"], twin["tlog"]))
        if twin["exit_code"] != record["exit_code"]:
            check["identical"] = False
            check["differences"].insert(0, f"exit {record['exit_code']} in process against "
                                           f"{twin['exit_code']} over MAVLink")  # fmt: skip
        if not check["identical"]:  # what the two companions saw at start-up, for the report
            check["summary_differences"] = summary_differences(record.get("summary"),
                                                               twin.get("summary"))  # fmt: skip
    record["mavlink_check"] = check
    record["path"] = "inprocess"  # its figures are the in-process flight's
    return record


#: Summary entries that only the flight and its start-up decide (not wall time): where two
#: flights of one spec differ, these say what the companions saw differently (a parameter,
#: rate or origin request that timed out on a loaded machine, say).
_SUMMARY_KEYS = ("exit_reason", "waypoints_passed", "frames", "frames_without_state",
                 "rates_hz", "rate_warnings", "stale_events", "envelope", "actions")  # fmt: skip


def summary_differences(a: dict | None, b: dict | None) -> dict:
    """``{key: [in process, over MAVLink]}`` for the summary entries that differ."""
    a, b = a or {}, b or {}
    return {k: [a.get(k), b.get(k)] for k in _SUMMARY_KEYS if a.get(k) != b.get(k)}
