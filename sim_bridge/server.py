"""The bridge process core: one loop, one socket, frames of simulation time.

Each control frame k the bridge publishes the streams due at t_k = k * period,
all stamped time_boot_ms = t_k, HEARTBEAT first when due and ATTITUDE last
(docs/ARCHITECTURE.md). Then, depending on the clock, it waits for the
frame's wall time (realtime / speedup) or for the pilot's command (lockstep),
applies the sticks and steps the FDM one period.
"""

from __future__ import annotations

import logging
import math
import select
import time

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from common.mav import mission_to_items
from common.plane_modes import MODE_MANUAL
from flightmath.geo import GeoOrigin
from flightmath.mission import track_to_mission
from flightmath.tracks import Track

from . import telemetry as tm
from .aircraft import AircraftConfig, describe_variant
from .clock import ClockSpec, Pacer
from .commands import CommandHandler
from .config import BridgeConfig
from .counters import QUIET, Rejects
from .failsafe import GcsFailsafe
from .frame import FrameCore, initial_condition
from .ftp import FtpServer
from .link import Link
from .mission import MissionStore
from .params import ParamTable
from .params_set import build_params
from .streams import StreamSchedule
from .vehicle import InitialCondition, VehicleState

log = logging.getLogger("sim_bridge")
M = mavlink2
_HOLD_REPUBLISH_S = 0.1
#: In lockstep these go out every frame, whatever rates peers request: ATTITUDE marks the
#: frame the pilot answers, positions and RC_CHANNELS are its state and its label.
LOCKSTEP_FRAME_STREAMS = frozenset(
    {"ATTITUDE", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "RC_CHANNELS"}
)
_HEARTBEAT_WALL_S = 1.0


class Bridge:
    """The simulated vehicle as MAVLink system 1, component 1."""

    def __init__(
        self,
        cfg: BridgeConfig,
        aircraft: AircraftConfig,
        *,
        clock: ClockSpec,
        listen: tuple[str, int] = ("127.0.0.1", 14550),
        out: tuple[tuple[str, int], ...] = (),
        track: Track | None = None,
        track_origin: GeoOrigin | None = None,
        seed: int = 0,
        signing_key: bytes | None = None,
        link_factory=None,
        wall_clock=time.monotonic,
    ) -> None:
        """``link_factory(rejects)`` replaces the UDP socket (``sim_bridge.loopback``'s
        ``MemoryLink``: the in-process driver), ``wall_clock`` the monotonic clock that
        paces holds, timeouts and wall heartbeats (that driver's virtual clock)."""
        self.cfg = cfg
        self.wall_clock = wall_clock
        self.clock = clock
        self.seed = seed
        self.rejects = Rejects()
        ic, origin = initial_condition(cfg, track, track_origin)
        # the physics of a frame (frame.py); the rest of this class is the vehicle's MAVLink
        self.core = FrameCore(cfg, aircraft, ic, origin, rejects=self.rejects)
        self.origin, self.default_ic = origin, ic
        self.vehicle, self.inputs = self.core.vehicle, self.core.inputs
        self.realism, self.disturbance = self.core.realism, self.core.disturbance
        self.steps_per_frame = self.core.steps_per_frame
        self.period_s = cfg.control_period_s
        if link_factory is not None:
            self.link = link_factory(self.rejects)
        else:
            self.link = Link(
                listen[0],
                listen[1],
                rejects=self.rejects,
                signing_key=signing_key,
                out=out,
                peer_timeout_s=cfg.peer_timeout_s,
            )
        self.streams = StreamSchedule(
            cfg.streams.as_dict(),
            pinned=LOCKSTEP_FRAME_STREAMS if clock.mode == "lockstep" else frozenset(),
        )
        self.mission = MissionStore(rejects=self.rejects, send_to=self.link.send_to)
        self.ftp = FtpServer(rejects=self.rejects, send_to=self.link.send_to)
        self.failsafe = GcsFailsafe()
        self.mode = cfg.initial_mode
        """ArduPlane mode number (HEARTBEAT custom_mode); only MANUAL (0) obeys the sticks."""
        self._failsafe_on = False
        if track is not None and track_origin is not None:
            self.mission.preload(mission_to_items(track_to_mission(track, track_origin), 0, 0))
        self.params = ParamTable(
            build_params(self),
            rejects=self.rejects,
            send_to=self.link.send_to,
            send_all=self.link.send,
        )
        self.commands = CommandHandler(self)
        self.lockstep = clock.mode == "lockstep"
        self.lockstep_timeout_s = cfg.lockstep_timeout_s
        self.throttle_from_rc = cfg.throttle_from_rc
        self.pacer = None if self.lockstep else Pacer(self.period_s, clock.speedup)
        self.stopping = False
        self.frames_published = 0
        self._builders = self._make_builders()
        self._throttle_pwm_key: tuple | None = None
        self._throttle_pwm = 0
        self.lockstep_timeouts = 0
        self._last_timeout_log_wall = -1e9
        self._start_episode(seed)

    # -- episode ------------------------------------------------------------
    def _start_episode(
        self, seed: int, ic: InitialCondition | None = None, *, publish: bool = True
    ) -> None:
        self.seed = seed
        observed = self.core.start_episode(seed, ic)  # frame 0
        if self.core.aircraft.randomise is not None:
            log.info("episode seed %d flies a variant of %s: %s", seed, self.core.aircraft.name,
                     describe_variant(self.vehicle.aircraft))  # fmt: skip
        self.streams.reset_clock()
        self.holding = self.lockstep  # lockstep holds at frame 0 until the first command
        self.cmd_pending = False
        self.crash_reported = False
        self.epoch_unix_us = int(time.time() * 1e6)
        self.next_hb_sim_s = 0.0
        self.last_hb_wall_s = 0.0
        if self.pacer is not None:
            self.pacer.rebase()
        self.state = observed
        # ArduPlane's home is where it armed: here, the ground below the start.
        truth = self.vehicle.state()
        self.mission.set_home(truth.lat_deg, truth.lon_deg, truth.alt_m - truth.alt_agl_m)
        if publish:
            self.publish()

    def reset(
        self, seed: int | None = None, ic: InitialCondition | None = None, *, publish: bool = True
    ) -> None:
        """MAV_CMD_USER_1: back to the initial condition (or ``ic``), sim time 0."""
        self._start_episode(
            self.seed if seed is None else seed, ic or self.default_ic, publish=publish
        )
        log.info("episode reset (seed %d): %s", self.seed, self.vehicle.ic.describe())
        self.link.send(tm.statustext(M.MAV_SEVERITY_INFO, f"episode reset, seed {self.seed}"))

    @property
    def frame(self) -> int:
        """The control frame (``FrameCore.frame``): sim time is frame x period."""
        return self.core.frame

    @property
    def t_s(self) -> float:
        return self.core.frame * self.period_s

    @property
    def system_status(self) -> int:
        """As ArduPlane's vehicle_system_status: a failsafe (CRITICAL) before a crash."""
        if self.failsafe.triggered(self.t_s):
            return M.MAV_STATE_CRITICAL
        if self.vehicle.crashed is not None:
            return M.MAV_STATE_EMERGENCY
        return M.MAV_STATE_STANDBY if self.holding else M.MAV_STATE_ACTIVE

    # -- frames -------------------------------------------------------------
    def publish(self) -> None:
        """Send the streams due at this frame; HEARTBEAT first, ATTITUDE last."""
        t, s, send = self.t_s, self.state, self.link.send
        ms = int(round(t * 1000.0))
        self.link.begin_batch()
        if t + 1e-9 >= self.next_hb_sim_s:
            self._heartbeat()
            self.next_hb_sim_s = math.floor(t + 1e-9) + 1.0
        for name in self.streams.due(t):
            send(self._build(name, s, ms))
        self.link.flush()
        self.frames_published += 1

    def republish(self) -> None:
        """Lockstep hold or crashed: the same frame again (same stamps), all streams."""
        s, ms, send = self.state, int(round(self.t_s * 1000.0)), self.link.send
        self.link.begin_batch()
        for name in self.streams.active():
            send(self._build(name, s, ms))
        self.link.flush()

    def _build(self, name: str, s: VehicleState, ms: int):
        return self._builders[name](s, ms)

    def _make_builders(self) -> dict:
        """Stream name -> (state, time_boot_ms) -> message (one lookup per message)."""
        return {
            "ATTITUDE": tm.attitude,
            "GLOBAL_POSITION_INT": tm.global_position_int,
            "LOCAL_POSITION_NED": tm.local_position_ned,
            "RC_CHANNELS": lambda s, ms: tm.rc_channels(
                self.inputs.channel_pwm(self.throttle_pwm()), ms
            ),
            "VFR_HUD": lambda s, ms: tm.vfr_hud(s),
            "SERVO_OUTPUT_RAW": lambda s, ms: tm.servo_output_raw(s, tm.servo_pwm(s), ms),
            "SYS_STATUS": lambda s, ms: tm.sys_status(
                self.rejects.group_totals(), self.rejects.total
            ),
            "SYSTEM_TIME": lambda s, ms: tm.system_time(self.epoch_unix_us + ms * 1000, ms),
        }

    def _heartbeat(self) -> None:
        on = self.failsafe.triggered(self.t_s)
        if on != self._failsafe_on:
            self._failsafe_on = on
            text = "GCS failsafe on" if on else "GCS failsafe cleared"
            if self.failsafe.forced:
                text = "failsafe on (SIM_FAILSAFE)" if on else "failsafe cleared"
            (log.warning if on else log.info)("%s at t=%.1f s", text, self.t_s)
            self.link.send(tm.statustext(M.MAV_SEVERITY_CRITICAL if on else M.MAV_SEVERITY_INFO,
                                         text))  # fmt: skip
        self.link.send(tm.heartbeat(self.system_status, self.mode))
        self.last_hb_wall_s = self.wall_clock()

    def throttle_pwm(self) -> int:
        # RC_CHANNELS reports it every frame; it changes only with the throttle or with
        # RC3's calibration (a new frozen RcCalibration on every change)
        key = (self.vehicle.throttle, self.inputs.cal)
        if self._throttle_pwm_key is None or (
            key[0] != self._throttle_pwm_key[0] or key[1] is not self._throttle_pwm_key[1]
        ):
            self._throttle_pwm_key = key
            self._throttle_pwm = self.inputs.idle_throttle_pwm(key[0])
        return self._throttle_pwm

    def advance(self) -> None:
        """Apply the sticks, step one control period, publish the next frame."""
        v = self.vehicle
        self.state = self.core.step(manual=self.mode == MODE_MANUAL,
                                    throttle_from_rc=self.throttle_from_rc)  # fmt: skip
        self.holding = False
        if v.crashed is not None and not self.crash_reported:
            self.crash_reported = True
            log.error("CRASH at t=%.1f s: %s; stepping stopped until reset", self.t_s, v.crashed)
            self.link.send(tm.statustext(M.MAV_SEVERITY_EMERGENCY, f"crash: {v.crashed}"))
            self._heartbeat()
        self.publish()

    # -- input --------------------------------------------------------------
    def handle(self, m, peer) -> None:
        t = m.get_type()
        if t == "RC_CHANNELS_OVERRIDE":
            if self.inputs.on_rc_override(m, self.t_s):
                self.cmd_pending = True
                self.failsafe.seen(self.t_s)  # ArduPlane: an accepted override is a GCS heartbeat
        elif t == "MANUAL_CONTROL":
            if self.inputs.on_manual_control(m, self.t_s):
                self.cmd_pending = True
                self.failsafe.seen(self.t_s)
        elif t == "HEARTBEAT":
            peer.sysids.add(m.get_srcSystem())
            if m.get_srcSystem() == self.inputs.gcs_sysid:  # any type or component
                self.failsafe.seen(self.t_s)
        elif t in ("COMMAND_LONG", "COMMAND_INT"):
            self.commands.on_command(m, peer)
        elif t == "REQUEST_DATA_STREAM":
            if m.target_system in (1, 0):
                self.streams.request_data_stream(
                    m.req_stream_id, m.req_message_rate, bool(m.start_stop)
                )
        elif (
            self.mission.handle(m, peer) or self.params.handle(m, peer) or self.ftp.handle(m, peer)
        ):
            pass

    # -- loop ---------------------------------------------------------------
    def run(self) -> None:
        """Serve until ``stopping`` is set (SIGINT / SIGTERM): the socket driver."""
        sock = [self.link.fileno()]
        clock = self.wall_clock
        self.start_serving(clock())
        while not self.stopping:
            ready, _, _ = select.select(sock, [], [], self.wait_s(clock()))
            if ready:
                self.receive()
            self.service(clock())

    # One iteration of the loop, in three calls, so that another driver (the in-process
    # one, ``sim_bridge.loopback``) runs the very same frame code without a socket.
    def start_serving(self, now: float) -> None:
        self._last_publish_wall = now
        self._last_house_wall = now

    def wait_s(self, now: float) -> float:
        """How long the loop may wait for input before ``service`` has work to do."""
        if self.lockstep:
            wait = _HOLD_REPUBLISH_S if self.holding else self.lockstep_timeout_s
            deadline = self._last_publish_wall + wait
        else:
            deadline = self.pacer.next_wall_s()
        deadline = min(deadline, self.last_hb_wall_s + _HEARTBEAT_WALL_S, now + 0.05)
        return max(0.0, deadline - now)

    def receive(self) -> None:
        """Handle every message waiting on the link."""
        for m, peer in self.link.receive():
            self.handle(m, peer)

    def service(self, now: float) -> None:
        """Act on what arrived and on the clock: advance, hold, time out, heartbeat."""
        crashed = self.vehicle.crashed is not None
        if self.lockstep:
            if self.cmd_pending and not crashed:
                self.cmd_pending = False
                self.advance()
                self._last_publish_wall = now
            elif now - self._last_publish_wall >= (
                _HOLD_REPUBLISH_S if (self.holding or crashed) else self.lockstep_timeout_s
            ):
                if self.holding or crashed:
                    self.republish()
                else:
                    self.lockstep_timeouts += 1
                    self.rejects.add("lockstep_timeout")
                    if now - self._last_timeout_log_wall >= 10.0:
                        self._last_timeout_log_wall = now
                        log.warning(
                            "lockstep: no stick command for %.1f s (frame %d, %d timeouts "
                            "so far); continuing on the last sticks",
                            self.lockstep_timeout_s,
                            self.frame,
                            self.lockstep_timeouts,
                        )
                    self.advance()
                self._last_publish_wall = now
            self.cmd_pending = False
        elif now >= self.pacer.next_wall_s():
            self.cmd_pending = False
            if crashed:
                self.republish()
            else:
                self.advance()
            if self.pacer.advanced():
                log.warning("fell more than 1 s behind the %s clock; re-anchored", self.clock)
        else:
            self.cmd_pending = False
        if now - self.last_hb_wall_s >= _HEARTBEAT_WALL_S:
            self._heartbeat()
        if now - self._last_house_wall >= 0.25:
            self._last_house_wall = now
            self._housekeeping()

    def _housekeeping(self) -> None:
        self.mission.poll()
        self.link.expire_peers()
        now = self.wall_clock()
        if now - getattr(self, "_last_report_wall", 0.0) >= self.cfg.status_interval_s:
            grown = self.rejects.new_since_report()
            if grown:
                self._last_report_wall = now
                text = ", ".join(f"{k}={v}" for k, v in sorted(grown.items()))
                loud = ", ".join(f"{k}={v}" for k, v in sorted(grown.items()) if k not in QUIET)
                log.log(logging.WARNING if loud else logging.INFO,
                        "rejected since last report: %s (totals: %s)", text,
                        self.rejects.summary())  # fmt: skip
                if loud:  # a probe for an unsupported command is answered, not announced
                    self.link.send(tm.statustext(M.MAV_SEVERITY_WARNING, f"rejected {loud}"))

    def close(self) -> None:
        self.link.close()
