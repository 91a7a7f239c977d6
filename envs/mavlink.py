"""The MAVLink backend: a real ``python -m sim_bridge --clock lockstep`` over loopback UDP.

    start:  bridge process (free port, --port-file) -> open_link -> wait_vehicle ->
            ensure_manual                                (the companion's link code)
    reset:  COMMAND_LONG MAV_CMD_USER_1 (param1 = seed) -> COMMAND_ACK -> frame 0
    step:   RC_CHANNELS_OVERRIDE (OverrideSender) -> the bridge steps one frame ->
            LOCAL_POSITION_NED ... ATTITUDE of the next frame (ATTITUDE closes a frame)

One bridge serves every episode of an environment: ``reset`` is the bridge's episode
reset, not a restart. The bridge is a child process started with ``PR_SET_PDEATHSIG``
(it dies with the process that started it, e.g. a killed vector-env worker), and
``close`` (or the environment's garbage collection, or the interpreter's exit) stops it
and waits for it, so no bridge outlives its environment. Its log goes to a temporary
folder, whose tail is quoted in any error.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path

import yaml

from common import mav as cmav
from common.errors import LinkError
from common.procs import PREEXEC, stop_process, tail_text, wait_port
from companion.config import LinkConfig
from companion.link import (
    OverrideSender,
    ensure_manual,
    open_link,
    send_gcs_heartbeat,
    wait_vehicle,
)
from sim_bridge.commands import CMD_RESET

from .backend import Telemetry

M = cmav.mav
#: How long one frame (or a reset's acknowledgement) may take before the link counts as
#: lost, s of wall time: far more than a lockstep frame takes on a loaded machine.
FRAME_TIMEOUT_S = 30.0
#: How long the bridge may take to start listening, s.
START_TIMEOUT_S = 60.0


def _stop(proc: subprocess.Popen, conn, folder: str) -> None:
    """Stop the bridge and wait for it; close the link; remove the temporary folder."""
    try:
        if conn is not None:
            conn.close()
    finally:
        stop_process(proc)
        shutil.rmtree(folder, ignore_errors=True)


class MavlinkBackend:
    """One bridge process flown over MAVLink (module docstring)."""

    def __init__(
        self,
        *,
        aircraft: str,
        track_file: str | Path,
        bridge_config: dict,
        period_s: float,
        link: LinkConfig | None = None,
        cwd: str | Path | None = None,
    ) -> None:
        self.link_cfg = link or LinkConfig()
        self._folder = tempfile.mkdtemp(prefix="bcpilot-env-")
        folder = Path(self._folder)
        config_file, port_file = folder / "bridge.yaml", folder / "bridge.port"
        self.log_path = folder / "bridge.log"
        config_file.write_text(yaml.safe_dump(bridge_config))
        cmd = [
            sys.executable, "-m", "sim_bridge",
            "--aircraft", aircraft,
            "--listen", "127.0.0.1:0",
            "--port-file", str(port_file),
            "--clock", "lockstep",
            "--mission", str(track_file),
            "--config", str(config_file),
            "--log-level", "WARNING",
        ]  # fmt: skip
        self.conn = None
        try:
            with open(self.log_path, "wb") as log:
                self.proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=cwd,
                                             env=dict(os.environ, PYTHONUNBUFFERED="1"),
                                             preexec_fn=PREEXEC)  # fmt: skip
        except OSError:
            shutil.rmtree(self._folder, ignore_errors=True)
            raise
        self._finalizer = weakref.finalize(self, _stop, self.proc, None, self._folder)
        try:
            port = wait_port(port_file, self.proc, START_TIMEOUT_S, self.log_path, error=LinkError)
            self.conn = open_link(f"udpout:127.0.0.1:{port}", self.link_cfg)
            self._finalizer.detach()
            self._finalizer = weakref.finalize(self, _stop, self.proc, self.conn, self._folder)
            hb = wait_vehicle(self.conn, self.link_cfg)
            ensure_manual(
                self.conn, hb, set_manual=False, vehicle_system=self.link_cfg.vehicle_system
            )
        except BaseException:
            self.close()
            raise
        self.sender = OverrideSender(self.conn, throttle_pwm=None)
        self.period_s = period_s
        self.frame = 0
        self._crash: str | None = None
        self._next_hb = 0.0

    @property
    def pid(self) -> int:
        """The bridge process's id."""
        return self.proc.pid

    # -- episode ------------------------------------------------------------
    def reset(self, seed: int) -> Telemetry:
        """The bridge's episode reset (MAV_CMD_USER_1, param1 = seed); frame 0 after its ACK."""
        vehicle = self.link_cfg.vehicle_system
        self.conn.mav.command_long_send(vehicle, M.MAV_COMP_ID_AUTOPILOT1, CMD_RESET, 0,
                                        float(seed), 0, 0, 0, 0, 0, 0)  # fmt: skip
        deadline = time.monotonic() + FRAME_TIMEOUT_S
        while True:  # what arrives before the ACK belongs to the last episode
            m = self._recv(deadline, "COMMAND_ACK of the episode reset")
            if m.get_type() == "COMMAND_ACK" and m.command == CMD_RESET:
                if m.result != M.MAV_RESULT_ACCEPTED:
                    raise LinkError(f"the bridge refused the episode reset (seed {seed}): "
                                    f"MAV_RESULT {m.result}; bridge log:\n{tail_text(self.log_path)}")  # fmt: skip
                break
        self.frame, self._crash = 0, None
        return self._frame(0)

    def step(self, pwm_1_2_4: tuple[int, int, int]) -> Telemetry:
        """Send the sticks; the bridge answers with the next frame."""
        self.sender.send(pwm_1_2_4)
        self.frame += 1
        return self._frame(int(round(self.frame * self.period_s * 1000.0)))  # the bridge's stamp

    # -- receiving ----------------------------------------------------------
    def _frame(self, ms: int) -> Telemetry:
        """Read up to the ATTITUDE stamped ``ms``; its frame's LOCAL_POSITION_NED came before it."""
        deadline = time.monotonic() + FRAME_TIMEOUT_S
        position = None
        while True:
            m = self._recv(deadline, f"the frame at time_boot_ms {ms}")
            kind = m.get_type()
            if kind == "STATUSTEXT" and m.text.startswith("crash: "):
                self._crash = m.text[len("crash: ") :]
            elif kind == "HEARTBEAT" and m.system_status == M.MAV_STATE_EMERGENCY:
                self._crash = self._crash or "vehicle reports EMERGENCY"
            elif getattr(m, "time_boot_ms", None) != ms:
                continue  # an earlier frame re-published while the bridge held
            elif kind == "LOCAL_POSITION_NED":
                position = (m.x, m.y, m.z, m.vx, m.vy, m.vz)
            elif kind == "ATTITUDE":
                if position is None:
                    raise LinkError(
                        f"frame at time_boot_ms {ms}: ATTITUDE without LOCAL_POSITION_NED"
                    )
                att = (m.roll, m.pitch, m.yaw, m.rollspeed, m.pitchspeed, m.yawspeed)
                return Telemetry(ms, position, att, self._crash)

    def _recv(self, deadline: float, waiting_for: str):
        """The next message from the vehicle, sending our HEARTBEAT once a second meanwhile."""
        vehicle = self.link_cfg.vehicle_system
        while True:
            now = time.monotonic()
            if now >= self._next_hb:
                send_gcs_heartbeat(self.conn)
                self._next_hb = now + self.link_cfg.gcs_heartbeat_period_s
            if now >= deadline or self.proc.poll() is not None:
                why = (f"exited with code {self.proc.returncode}" if self.proc.poll() is not None
                       else f"did not send it within {FRAME_TIMEOUT_S:g} s")  # fmt: skip
                raise LinkError(f"waiting for {waiting_for}: the bridge {why}; bridge log:\n"
                                f"{tail_text(self.log_path)}")  # fmt: skip
            m = self.conn.recv_match(blocking=True, timeout=0.1)
            if m is not None and m.get_srcSystem() == vehicle and m.get_type() != "BAD_DATA":
                if m.get_type() != "HEARTBEAT" or m.type not in (
                    M.MAV_TYPE_GCS,
                    M.MAV_TYPE_ONBOARD_CONTROLLER,
                ):
                    return m

    def close(self) -> None:
        """Stop the bridge and wait for it (idempotent)."""
        self._finalizer()
