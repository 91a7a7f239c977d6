"""``python -m companion``: fly a policy on a MAVLink vehicle by RC override."""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
from tqdm.contrib.logging import logging_redirect_tqdm

from common import mav as cmav
from common.errors import BcpilotError, ConfigError, LinkClosedError, LinkError
from common.jsonio import write_json_atomic
from common.plane_modes import MODE_MANUAL
from common.tlog import TlogWriter
from common.trackfile import load_track
from flightmath.geo import GeoOrigin, local_origin_offset
from flightmath.mission import track_from_mission
from flightmath.sticks import RcCalibration
from flightmath.throttle import VEHICLE_PARAMS, fit_to_vehicle
from flightmath.tracks import Track, TrackError

from .config import load_companion_config
from .handback import hand_back
from .link import (
    attach_recorder,
    ensure_manual,
    link_closed,
    open_link,
    rc_calibration,
    read_params,
    request_ekf_origin,
    request_rates,
    wait_vehicle,
)
from .outcome import EXIT_ERROR, EXIT_HEARTBEAT_LOST, EXIT_OK, Goal
from .policies import make_policy
from .runner import Companion

log = logging.getLogger("companion")

EPILOG = """\
connection strings (pymavlink's, one project rule):
  udp:HOST:PORT    dial a vehicle listening on HOST:PORT (sent as udpout:), e.g. the
                   bridge's default 127.0.0.1:14550; pymavlink alone would *listen* there
  udp:0.0.0.0:PORT listen for a vehicle that pushes telemetry to us (sent as udpin:)
  udpin:/udpout:/tcp:HOST:PORT/serial device: passed to pymavlink unchanged

exit codes:
  0 track/duration completed, or SIGINT/SIGTERM (channels released first)
  1 error (config, checkpoint, link, mission) with a message
  2 usage error
  3 vehicle heartbeat lost for 2 s (channels 1-4 released first), or the vehicle closed a
    TCP link (EOF / reset: said once; nothing can be released over it)
  4 vehicle reported EMERGENCY (crash / out of envelope) or CRITICAL (a failsafe)
  5 --max-sim-s reached before the requested track was complete
  6 the vehicle left MANUAL while commanding (channels 1-4 released first)
  7 envelope protection: bank, pitch or altitude beyond the config's limits; the recovery
    mode (FBWA) was commanded and channels 1-4 released (on by default against a real-time
    vehicle, off in lockstep: envelope.protect)

examples:
  python -m companion --connect udp:127.0.0.1:14550 --pilot expert --mission-from-vehicle --laps 6 --record demo.tlog
  python -m companion --connect udp:127.0.0.1:14550 --pilot bc:runs/x/policy.npz --track configs/tracks/task2.yaml --laps 9
"""


class _Stop(Exception):
    """A signal arrived before the control loop started."""


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(
        prog="python -m companion",
        description="The companion computer: telemetry -> the paper's 12-D state -> a policy "
        "-> RC_CHANNELS_OVERRIDE (channels 1, 2, 4; 3 constant; 5-8 untouched), one command "
        "per telemetry frame.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument(
        "--connect",
        default="udp:127.0.0.1:14550",
        help="MAVLink connection string (default udp:127.0.0.1:14550, see below)",
    )
    ap.add_argument(
        "--pilot",
        default="expert",
        help="expert[:OUTPUT][@PRACTICE.yaml] | neutral | bc:PATH (exported policy .npz)",
    )
    ap.add_argument(
        "--shadow",
        metavar="PILOT",
        help="also run PILOT (expert | bc:PATH) on the same telemetry without flying it; its "
        "would-be sticks go out as DEBUG_VECT SHADOW (labels for DAgger, in the tlog)",
    )
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--track", metavar="FILE", help="track file (configs/tracks/*.yaml)")
    src.add_argument(
        "--mission-from-vehicle",
        action="store_true",
        help="download the vehicle's mission (seq 0 = home, where it armed; the local frame "
        "is the vehicle's EKF origin, as its LOCAL_POSITION_NED)",
    )
    ap.add_argument(
        "--leg-m",
        type=float,
        metavar="M",
        help="the track's nominal leg length d in metres, which scales the distance input "
        "(eq. 11); default: the track file's, or for a vehicle's mission the shortest leg "
        "between its waypoints. It is recorded in the tlog (NAMED_VALUE_FLOAT BC_LEG_M)",
    )
    goal = ap.add_mutually_exclusive_group()
    goal.add_argument("--laps", type=int, metavar="N", help="laps of a closed track (default 1)")
    goal.add_argument("--waypoints", type=int, metavar="K", help="number of waypoints to pass")
    goal.add_argument("--duration", type=float, metavar="S", help="vehicle seconds to fly")
    ap.add_argument("--record", metavar="OUT.tlog", help="record every message received and sent")
    ap.add_argument(
        "--config", metavar="FILE", help="companion config (configs/companion/default.yaml)"
    )
    ap.add_argument(
        "--seed", type=int, default=0, help="seed of the pilot's randomness (default 0)"
    )
    ap.add_argument(
        "--set-manual", action="store_true",
        help="if the vehicle (ArduPlane) is not in MANUAL, command MANUAL first instead of "
        "refusing to fly (MAV_CMD_DO_SET_MODE)",
    )  # fmt: skip
    ap.add_argument(
        "--handback-mode", metavar="MODE",
        help="after --set-manual changed the mode: the mode to hand back when the companion "
        "stops (found = the mode it found, the default; an ArduPlane mode such as FBWA or RTL; "
        "none = stay in MANUAL); config key handback.mode",
    )  # fmt: skip
    ap.add_argument(
        "--aircraft",
        default="f16",
        help="aircraft whose expert practice to use (configs/companion/expert_NAME.yaml), "
        "or a practice YAML path (default f16)",
    )
    ap.add_argument(
        "--max-sim-s",
        type=float,
        metavar="S",
        help="give up with exit 5 after S vehicle seconds",
    )
    ap.add_argument("--summary", metavar="FILE.json", help="write a machine-readable result")
    ap.add_argument("--quiet", action="store_true", help="only warnings and the final line")
    ap.add_argument("--log-level", choices=["DEBUG", "INFO", "WARNING", "ERROR"], default="INFO")
    return ap


def _goal(args, track: Track) -> Goal:
    for name in ("laps", "waypoints"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise ConfigError(f"--{name} must be >= 1, got {v}")
    if args.duration is not None and not args.duration > 0:
        raise ConfigError(f"--duration must be > 0, got {args.duration}")
    if args.max_sim_s is not None and not args.max_sim_s > 0:
        raise ConfigError(f"--max-sim-s must be > 0, got {args.max_sim_s}")
    if args.laps is not None and not track.closed and args.laps != 1:
        raise ConfigError(f"track {track.name!r} is open: it is flown once, not {args.laps} laps")
    if args.waypoints is not None:
        return Goal(waypoints=args.waypoints, max_sim_s=args.max_sim_s)
    if args.duration is not None:
        return Goal(duration_s=args.duration, max_sim_s=args.max_sim_s)
    laps = args.laps or 1
    return Goal(waypoints=laps * track.n_waypoints, max_sim_s=args.max_sim_s)


def _ekf_origin(conn, vehicle_system: int):
    """GPS_GLOBAL_ORIGIN (MAVLINK.md: ArduPilot reports local positions from its EKF
    origin, not from home), or None with a warning."""
    ekf = request_ekf_origin(conn, vehicle_system=vehicle_system)
    if ekf is None:
        log.warning(
            "vehicle did not report GPS_GLOBAL_ORIGIN: assuming LOCAL_POSITION_NED is "
            "relative to the track origin at 0 m MSL"
        )
    return ekf


def _ned_origin_offset(ekf, origin) -> np.ndarray:
    """The vehicle's LOCAL_POSITION_NED origin in the track frame."""
    if ekf is None:
        return np.zeros(3)
    offset = local_origin_offset(origin, *ekf)
    log.info("EKF origin %.7f, %.7f, %.1f m: %.1f m E, %.1f m N, %.1f m up of the track origin",
             *ekf, *offset)  # fmt: skip
    return offset


def _protect_envelope(setting: str, params: dict) -> bool:
    """envelope.protect: auto is on unless the vehicle is a lockstep simulation (the
    bridge's SIM_SPEEDUP 0), where the evaluation must measure the policy alone."""
    if setting != "auto":
        on = setting == "on"
    else:
        on = params.get("SIM_SPEEDUP") != 0.0
    log.info("envelope protection %s (envelope.protect: %s%s)", "on" if on else "off", setting,
             ", lockstep vehicle" if params.get("SIM_SPEEDUP") == 0.0 else "")  # fmt: skip
    return on


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(
        level=logging.WARNING if args.quiet else getattr(logging, args.log_level),
        format="%(asctime)s %(name)s %(levelname)s: %(message)s",
        stream=sys.stderr,
    )
    state: dict = {"companion": None, "conn": None, "found_mode": None}

    def on_signal(signum, _frame):
        name = signal.Signals(signum).name
        comp = state["companion"]
        if comp is not None:
            comp.stop_requested = name
        else:
            raise _Stop(name)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    try:
        return fly(args, state=state)
    finally:
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


def fly(args, *, state: dict | None = None, open_conn=open_link) -> int:
    """Connect, set up and fly as ``args`` say; the exit code. ``main`` is the process's
    driver (signals, logging); the in-process driver calls this with ``open_conn``
    giving a ``companion.loopback`` connection, so both run this one start-up and loop.
    ``state`` is shared with the caller's signal handler."""
    state = state if state is not None else {"companion": None, "conn": None, "found_mode": None}
    recorder: TlogWriter | None = None
    record_tmp: Path | None = None
    summary: dict = {}
    code = EXIT_ERROR
    config = None
    try:
        config = load_companion_config(args.config)
        if args.handback_mode is not None:
            mode = args.handback_mode
            mode = mode.lower() if mode.lower() in ("found", "none") else mode.upper()
            try:
                handback = dataclasses.replace(config.handback, mode=mode)
            except ValueError as exc:
                raise ConfigError(f"--handback-mode: {exc}") from exc
            config = dataclasses.replace(config, handback=handback)
        policy = make_policy(args.pilot, aircraft=args.aircraft)
        shadow = make_policy(args.shadow, aircraft=args.aircraft) if args.shadow else None
        if args.leg_m is not None and not (args.leg_m > 0 and math.isfinite(args.leg_m)):
            raise ConfigError(f"--leg-m must be > 0, got {args.leg_m}")
        track, origin = load_track(args.track) if args.track else (None, None)
        goal = _goal(args, track) if track is not None else None  # fail before connecting
        conn = open_conn(args.connect, config.link)
        state["conn"] = conn
        if args.record:
            out = Path(args.record)
            record_tmp = out.with_name(out.name + ".partial")
            recorder = TlogWriter(record_tmp, overwrite=True, batched=True)
            attach_recorder(conn, recorder)
        hb = wait_vehicle(conn, config.link)
        if args.set_manual and _ardupilot_not_manual(hb):
            state["found_mode"] = hb.custom_mode  # ours to hand back from here on
        hb = ensure_manual(conn, hb, set_manual=args.set_manual,
                           vehicle_system=config.link.vehicle_system)  # fmt: skip
        log.info(
            "vehicle %d/%d: type %d, autopilot %d, status %d",
            hb.get_srcSystem(),
            hb.get_srcComponent(),
            hb.type,
            hb.autopilot,
            hb.system_status,
        )
        outcome = request_rates(
            conn, _rates_wanted(config), ack_wait_s=config.link.command_ack_wait_s
        )
        log.info("rate requests: %s", ", ".join(f"{k} {v}" for k, v in outcome.items()))
        ekf = _ekf_origin(conn, config.link.vehicle_system)
        wanted = [*RcCalibration.param_names(), "SIM_SPEEDUP"]
        if config.airspeed_hold.from_vehicle:
            wanted += VEHICLE_PARAMS
        params = read_params(conn, wanted, vehicle_system=config.link.vehicle_system)
        rc_cal = rc_calibration(params)
        hold = _airspeed_hold(config, params)
        protect = _protect_envelope(config.envelope.protect, params)
        if track is None:
            items = cmav.download_mission(conn, timeout_s=config.link.mission_timeout_s)
            track, origin = track_from_mission(
                cmav.items_to_mission(items),
                frame_origin=GeoOrigin(ekf[0], ekf[1]) if ekf is not None else None,
                leg_m=args.leg_m,
            )
            log.info(
                "mission from vehicle: %d waypoints, %s, d = %.0f m, origin %.6f, %.6f",
                track.n_waypoints,
                "closed" if track.closed else "open",
                track.leg_m,
                origin.lat_deg,
                origin.lon_deg,
            )
        elif args.leg_m is not None:
            track = dataclasses.replace(track, leg_m=args.leg_m)
        goal = goal or _goal(args, track)
        ned_offset = _ned_origin_offset(ekf, origin)
        # d is not in a downloaded mission: record it for the dataset builder.
        conn.mav.send(cmav.leg_m_message(0, track.leg_m))
        comp = Companion(
            conn,
            config=config,
            policy=policy,
            track=track,
            goal=goal,
            rng=np.random.default_rng(args.seed),
            ned_origin_enu_m=ned_offset,
            shadow=shadow,
            rc_cal=rc_cal,
            protect_envelope=protect,
            airspeed_hold=hold,
            flush_record=recorder.flush if recorder is not None else None,
            progress_bar=not args.quiet and sys.stderr.isatty(),
            clock=getattr(conn, "clock", time.monotonic),  # in-process: the virtual clock
        )
        state["companion"] = comp
        with logging_redirect_tqdm():
            result = comp.run()
        code = result.exit_code
        summary = comp.summary()
        summary.update(connect=args.connect, seed=args.seed, aircraft=args.aircraft)
    except _Stop as stop:
        log.warning("%s before the flight started: releasing channels and exiting", stop)
        _release_quietly(state["conn"])
        code, summary = EXIT_OK, {"exit_code": EXIT_OK, "exit_reason": f"stopped by {stop}"}
    except LinkClosedError as exc:  # before the flight: the vehicle closed a TCP link
        log.error("%s: exiting", exc)
        code, summary = EXIT_HEARTBEAT_LOST, {"exit_code": EXIT_HEARTBEAT_LOST,
                                              "exit_reason": f"link lost: {link_closed(state['conn'])}"}  # fmt: skip
    except (BcpilotError, TrackError) as exc:  # TrackError: an unusable vehicle mission
        log.error("%s", exc)
        _release_quietly(state["conn"])
        code, summary = EXIT_ERROR, {"exit_code": EXIT_ERROR, "exit_reason": str(exc)}
    finally:
        if state["found_mode"] is not None:  # in the tlog too: the recorder is still open
            summary["handback"] = hand_back(state["conn"], state["found_mode"], code,
                                           config and config.handback)  # fmt: skip
        if recorder is not None:
            recorder.close()
            if state["companion"] is not None:
                os.replace(record_tmp, Path(args.record))
                summary["record"] = {"path": args.record, "records": recorder.records}
            else:  # never replace a good recording with the log of a flight that never began
                log.warning("no flight: the link's messages are in %s", record_tmp)
    if args.summary:
        write_json_atomic(Path(args.summary), summary)
    print(_final_line(code, summary), flush=True)
    return code


def _release_quietly(conn) -> None:
    if conn is None or getattr(conn, "target_system", 0) == 0 or link_closed(conn):
        return
    from .link import OverrideSender

    try:
        OverrideSender(conn, throttle_pwm=None).release()
    except (OSError, LinkError):
        pass


def _ardupilot_not_manual(hb) -> bool:
    return hb.autopilot == cmav.mav.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.custom_mode != MODE_MANUAL


def _final_line(code: int, s: dict) -> str:
    parts = [f"companion: exit {code} ({s.get('exit_reason', '')})"]
    if "waypoints_passed" in s:
        d = s.get("d_bar_m")
        parts.append(
            f"{s['waypoints_passed']} waypoints, {s['laps_completed']} laps, "
            f"d_bar {'n/a' if d is None else f'{d:.1f} m'}, {s['frames']} frames, "
            f"{s['actions']['replaced']} replaced / {s['actions']['clipped']} clipped outputs"
        )
        lat = s["latency_ms"]
        if lat["p99"] is not None:
            parts.append(f"latency p50 {lat['p50']:.3f} ms p99 {lat['p99']:.3f} ms")
    return "; ".join(parts)


def _rates_wanted(config) -> dict:
    """The configured streams, plus VFR_HUD (4 Hz) when the airspeed hold needs it."""
    rates = dict(config.link.rates_hz)
    if config.airspeed_hold.enabled:
        rates.setdefault("VFR_HUD", 4.0)
    return rates


def _airspeed_hold(config, params: dict):
    """The airspeed hold to fly: the config's, or fitted to the vehicle (from_vehicle)."""
    hold = config.airspeed_hold
    if not hold.from_vehicle:
        return hold
    try:
        fitted, notes = fit_to_vehicle(hold, params)
    except ValueError as exc:
        raise ConfigError(str(exc)) from exc
    log.info("airspeed hold fitted to the vehicle: %s", "; ".join(notes))
    return fitted
