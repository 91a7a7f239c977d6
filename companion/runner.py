"""The control loop: one command per telemetry frame (ATTITUDE closes a frame).

    recv -> (LOCAL_POSITION_NED -> pipeline) | (ATTITUDE -> pipeline -> policy ->
            sanitise -> RC_CHANNELS_OVERRIDE [-> shadow -> DEBUG_VECT SHADOW])
            | (HEARTBEAT -> watchdog)

With a shadow pilot (``--shadow expert``, DAgger) the shadow sees the same frames
and its would-be sticks go out as DEBUG_VECT ``SHADOW`` after the override, so
the tlog carries them as labels (``training dataset --labels shadow``).

The loop reacts to telemetry, never to wall time, so it works unchanged in the
bridge's realtime, speedup and lockstep clocks. Wall time is used only to
supervise the link (heartbeat loss, stale telemetry) and to send our own
HEARTBEAT. The pipeline is fed only from message fields that are in the tlog
(time_boot_ms, ATTITUDE, LOCAL_POSITION_NED), so a dataset rebuilt from the
recording gets identical states.
"""

from __future__ import annotations

import gc
import logging
import time

import numpy as np
from tqdm import tqdm

from common import mav as cmav
from common.errors import LinkClosedError, LinkError
from common.plane_modes import MODE_MANUAL, PLANE_MODES, mode_name
from flightmath.pipeline import StatePipeline
from flightmath.sticks import RcCalibration
from flightmath.throttle import AirspeedHold, AirspeedHoldConfig
from flightmath.tracks import Track

from .config import CompanionConfig
from .link import (
    MessageReader,
    OverrideSender,
    RateMonitor,
    command_mode,
    link_closed,
    send_gcs_heartbeat,
)
from .outcome import (
    EXIT_EMERGENCY,
    EXIT_ENVELOPE,
    EXIT_HEARTBEAT_LOST,
    EXIT_MAX_SIM,
    EXIT_MODE_CHANGED,
    EXIT_OK,
    FlightSummary,
    Goal,
    Outcome,
)
from .policies import NEUTRAL, Policy
from .safety import ActionCounters, EnvelopeMonitor, Watchdog, action_to_pwm, sanitize_action

log = logging.getLogger("companion")
M = cmav.mav
#: A repeated frame is answered at most this often (s, wall): keeps overrides alive (3 s timeout).
KEEPALIVE_S = 1.0


class Companion(FlightSummary):
    """Flies ``policy`` on the vehicle behind ``conn`` until ``goal``, a signal or a failure."""

    def __init__(
        self,
        conn,
        *,
        config: CompanionConfig,
        policy: Policy,
        track: Track,
        goal: Goal,
        rng: np.random.Generator,
        clock=time.monotonic,
        progress_bar: bool = False,
        ned_origin_enu_m: np.ndarray | None = None,
        shadow: Policy | None = None,
        rc_cal: RcCalibration | None = None,
        protect_envelope: bool = False,
        airspeed_hold: AirspeedHoldConfig | None = None,
        flush_record=None,
    ) -> None:
        self.conn = conn
        self._flush_record = flush_record or (lambda: None)  # a batched tlog, once a frame
        self.rc_cal = rc_cal or RcCalibration()
        self.protect_envelope = protect_envelope
        self.envelope = EnvelopeMonitor(config.envelope, float(np.mean(track.waypoints_enu[:, 2])))
        self.shadow = shadow
        self.shadow_labels = 0
        self.ned_origin_enu_m = ned_origin_enu_m
        self.config = config
        self.policy = policy
        self.track = track
        self.goal = goal
        self.rng = rng
        self.clock = clock
        # throttle 0..1 -> channel 3 through RC3_MIN..RC3_MAX, as ArduPlane reads it
        self._thr_pwm = self.rc_cal.throttle.throttle_to_pwm
        throttle = None if config.throttle is None else self._thr_pwm(config.throttle)
        self.sender = OverrideSender(conn, throttle_pwm=throttle)
        hold = airspeed_hold or config.airspeed_hold
        self.airspeed_hold = AirspeedHold(hold) if hold.target_m_s is not None else None
        if self.airspeed_hold is not None:
            self.sender.ch3 = self._thr_pwm(self.airspeed_hold.throttle)
        self.counters = ActionCounters()
        self.rates = RateMonitor()
        self.outcome = Outcome()
        self.stop_requested: str | None = None
        self.rate_problems: list[str] = []
        self.release_failure: str | None = None
        self._vehicle = config.link.vehicle_system
        self._bar = tqdm(
            total=goal.waypoints, unit="wp", desc="waypoints", disable=not progress_bar, leave=False
        )
        self._new_episode()

    def _new_episode(self) -> None:
        self.pipeline = StatePipeline(
            self.track, self.config.estimator, ned_origin_enu_m=self.ned_origin_enu_m
        )
        self.policy.reset(self.track, rng=self.rng)
        if self.shadow is not None:
            # its own stream, so a shadow never changes the flying pilot's draws
            self.shadow.reset(self.track, rng=np.random.default_rng(self.rng.integers(2**63)))
        self._last_ms: int | None = None
        self._first_ms: int | None = None
        self._last_pwm: tuple[int, int, int] | None = None
        self._last_send_s = -float("inf")
        self._rates_checked = False

    # -- the loop -------------------------------------------------------------
    def run(self) -> Outcome:
        link = self.config.link
        now = self.clock()
        self.watchdog = Watchdog(
            heartbeat_loss_s=link.heartbeat_loss_s,
            stale_attitude_s=link.stale_attitude_s,
            now_s=now,
        )
        next_hb = now
        # Everything built so far (modules, config, policy) lives for the whole flight:
        # move it out of the collector's view so a full collection mid-flight stays short.
        gc.collect()
        gc.freeze()
        log.info("flying %s on %s: %s", self.policy.name, self.track.name, self.goal.describe())
        recv, perf = MessageReader(self.conn).recv, time.perf_counter
        try:
            return self._loop(recv, perf, next_hb)
        except LinkClosedError as exc:  # raised once, by the first EOF / reset (link.py)
            log.error("%s: the sticks cannot be released over it; exiting", exc)
            return self._end(EXIT_HEARTBEAT_LOST, f"link lost: {link_closed(self.conn)}")

    def _loop(self, recv, perf, next_hb: float) -> Outcome:
        link, flush = self.config.link, self._flush_record
        while True:
            msg = recv(0.02)
            t_recv = perf()
            now = self.clock()
            if msg is None:
                flush()
            elif msg.get_srcSystem() == self._vehicle:
                done = self._dispatch(msg, t_recv, now)
                if done:
                    return self._finish()
            if self.stop_requested:
                return self._end(EXIT_OK, f"stopped by {self.stop_requested}")
            if now >= next_hb:
                send_gcs_heartbeat(self.conn)
                next_hb = now + link.gcs_heartbeat_period_s
            if self.watchdog.heartbeat_lost(now):
                log.error(
                    "vehicle HEARTBEAT lost for %.1f s: releasing channels 1-4 and exiting",
                    now - self.watchdog.last_heartbeat_s,
                )
                return self._end(EXIT_HEARTBEAT_LOST, "vehicle heartbeat lost")
            if self.watchdog.check_stale(now):
                log.warning(
                    "no ATTITUDE for %.2f s: telemetry is stale, stopped commanding",
                    self.watchdog.silence_s(now),
                )

    def _dispatch(self, msg, t_recv: float, now: float) -> bool:
        """Handle one vehicle message; True when the flight is over (self.outcome set)."""
        mtype = msg.get_type()
        if mtype == "ATTITUDE":
            return self._on_attitude(msg, t_recv, now)
        if mtype == "LOCAL_POSITION_NED":
            self.rates.saw(mtype, msg.time_boot_ms)
            self.pipeline.on_local_position_ned(
                msg.time_boot_ms, msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz
            )
        elif mtype == "HEARTBEAT":
            if msg.type in (M.MAV_TYPE_GCS, M.MAV_TYPE_ONBOARD_CONTROLLER):
                return False
            self.watchdog.heartbeat(now)
            if msg.system_status == M.MAV_STATE_EMERGENCY:
                log.error("vehicle reports EMERGENCY (crash or out of envelope)")
                self._end(EXIT_EMERGENCY, "vehicle emergency")
                return True
            if msg.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA and msg.custom_mode != MODE_MANUAL:
                # In another mode ArduPlane flies itself and at most mixes our sticks in
                # (in AUTO, stick mixing applied the overrides): stop, hand them back.
                log.error("vehicle left MANUAL for %s: releasing the channels",
                          mode_name(msg.custom_mode))  # fmt: skip
                self._end(EXIT_MODE_CHANGED, f"vehicle left MANUAL (mode {msg.custom_mode})")
                return True
            if msg.system_status == M.MAV_STATE_CRITICAL:
                # ArduPlane reports CRITICAL while any failsafe is triggered: the vehicle
                # acts on its own now; stop commanding and hand the sticks back.
                log.error("vehicle reports CRITICAL (a failsafe is triggered): releasing")
                self._end(EXIT_EMERGENCY, "vehicle failsafe")
                return True
        elif mtype == "VFR_HUD" and self.airspeed_hold is not None:
            t_s = (self._last_ms or 0) / 1000.0  # VFR_HUD has no time stamp: the last frame's
            self.sender.ch3 = self._thr_pwm(self.airspeed_hold.update(t_s, msg.airspeed))
        elif hasattr(msg, "time_boot_ms"):
            self.rates.saw(mtype, msg.time_boot_ms)
        return False

    def _on_attitude(self, msg, t_recv: float, now: float) -> bool:
        if self.watchdog.attitude(now):
            log.warning("ATTITUDE resumed: commanding again")
        ms = msg.time_boot_ms
        self.rates.saw("ATTITUDE", ms)
        if ms == self._last_ms:
            # The same frame again (lockstep re-publishes frame 0 until our first command).
            # Never answer it at once: a lockstep bridge advances one frame per accepted
            # command, so an answered repeat would put it a frame ahead of us. Re-send the
            # last command only as a keepalive, well inside the override timeout.
            self.outcome.duplicate_frames += 1
            if self._last_pwm is not None and now - self._last_send_s >= KEEPALIVE_S:
                self.sender.send(self._last_pwm)
                self._last_send_s = now
            return False
        if self._last_ms is not None and ms < self._last_ms:
            log.warning(
                "vehicle time went back from %d to %d ms: episode reset, starting over",
                self._last_ms,
                ms,
            )
            self.outcome.vehicle_resets += 1
            self._new_episode()
        frame = self.pipeline.on_attitude_ms(
            ms, msg.roll, msg.pitch, msg.yaw, msg.rollspeed, msg.pitchspeed, msg.yawspeed
        )
        if frame is not None and self._envelope_breached(frame, msg):
            return True
        if frame is None:
            self.outcome.frames_without_state += 1
            u = NEUTRAL
        else:
            try:
                raw = self.policy.act(frame)
            except Exception as exc:  # a policy bug must not take the aircraft with it
                self.counters.replaced_exception += 1
                log.warning("policy raised %r: neutral stick this frame", exc)
                raw = NEUTRAL
            u, why = sanitize_action(raw, self.counters)
            if why:
                log.warning("%s: replaced by neutral", why)
        pwm = action_to_pwm(u, self.rc_cal)
        self.sender.send(pwm)
        self._last_send_s = now
        self.outcome.latencies_s.append(time.perf_counter() - t_recv)
        self._last_pwm = pwm
        self._last_ms = ms
        if self.shadow is not None and frame is not None:
            self._shadow_label(frame, ms)
        self._flush_record()  # the frame's records, in one write
        if self._first_ms is None:
            self._first_ms = ms
        self.outcome.frames += 1
        self.outcome.sim_s = (ms - self._first_ms) / 1000.0
        if frame is not None and frame.passed is not None:
            self._progress(frame.passed)
        return self._goal_reached()

    def _envelope_breached(self, frame, msg) -> bool:
        """Count breaches; with protection on, the first one ends the flight: command the
        recovery mode, release the sticks, exit 7."""
        new = self.envelope.check(frame.t_s, msg.roll, msg.pitch, float(frame.position_enu[2]))
        if not new:
            return False
        if not self.protect_envelope:
            log.warning("envelope: %s (protection off: counted only)", "; ".join(new))
            return False
        mode = self.config.envelope.recovery_mode
        log.error("envelope: %s: %s and releasing the sticks", "; ".join(new),
                  f"commanding {mode}" if mode else "no recovery mode")  # fmt: skip
        if mode is not None:
            number = next(k for k, v in PLANE_MODES.items() if v == mode)
            command_mode(self.conn, self._vehicle, number)
        self._end(EXIT_ENVELOPE, f"envelope protection: {new[0]}")
        return True

    def _shadow_label(self, frame, ms: int) -> None:
        """The shadow pilot's answer to this frame, as DEBUG_VECT SHADOW (not flown)."""
        try:
            raw = self.shadow.act(frame)
        except Exception as exc:  # a shadow bug costs a label, never the flight
            log.warning("shadow pilot raised %r: no label this frame", exc)
            return
        u = np.asarray(raw, dtype=float)
        if u.shape != (3,) or not np.all(np.isfinite(u)):
            log.warning("shadow pilot gave %r: no label this frame", raw)
            return
        self.conn.mav.send(cmav.shadow_message(ms, np.clip(u, -1.0, 1.0)))
        self.shadow_labels += 1

    # -- bookkeeping ------------------------------------------------------------
    def _progress(self, p) -> None:
        self.outcome.passes.append(p)
        self._bar.update(1)
        n = self.track.n_waypoints
        if (p.k + 1) % self.config.progress_every_waypoints == 0:
            total = f"/{self.goal.waypoints}" if self.goal.waypoints else ""
            log.info(
                "waypoint %d%s (index %d, lap %d) %s at %.1f m, t = %.1f s",
                p.k + 1,
                total,
                p.waypoint_index,
                p.k // n + 1,
                p.how,
                p.min_distance_m,
                p.t_s,
            )

    def _goal_reached(self) -> bool:
        o, g = self.outcome, self.goal
        if not self._rates_checked and o.sim_s >= self.config.link.rate_check_after_s:
            self._rates_checked = True
            self.rate_problems = self.rates.shortfalls(
                self.config.link.rates_hz, self.config.link.rate_tolerance
            )
            for line in self.rate_problems:
                log.warning("telemetry rate too low: %s", line)
        if g.waypoints is not None and len(o.passes) >= g.waypoints:
            self._end(EXIT_OK, f"completed {len(o.passes)} waypoints")
            return True
        if self.pipeline.sequencer.finished and g.duration_s is None:
            self._end(EXIT_OK, f"completed the track ({len(o.passes)} waypoints)")
            return True
        if g.duration_s is not None and o.sim_s >= g.duration_s:
            self._end(EXIT_OK, f"flew {o.sim_s:.1f} s")
            return True
        if g.max_sim_s is not None and o.sim_s >= g.max_sim_s:
            self._end(EXIT_MAX_SIM, f"--max-sim-s {g.max_sim_s:g} reached before completion")
            return True
        return False

    def _end(self, code: int, reason: str) -> Outcome:
        self.outcome.exit_code, self.outcome.reason = code, reason
        return self._finish()

    def _finish(self) -> Outcome:
        self._bar.close()
        if link_closed(self.conn):
            self.release_failure = f"link closed ({link_closed(self.conn)}): not sent"
        elif not self.sender.released:
            try:
                self.sender.release()
            except (OSError, LinkError) as exc:  # the link itself may be gone
                self.release_failure = f"send failed: {exc}"
                log.warning("could not release channels: %s", exc)
        return self.outcome
