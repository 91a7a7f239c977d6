"""Handing back a flight mode the companion changed (docs/companion.md, "Mode hand-back").

A companion that commanded MANUAL (``--set-manual``) owns that change: when it stops, after
releasing the sticks, it restores the mode it found, or ``handback.mode``, and waits for a
HEARTBEAT that shows it. Not after a failsafe or EMERGENCY the vehicle reported (its own
mode stands), a mode someone else chose during the flight (theirs stands), or envelope
protection (its ``recovery_mode`` is the hand-back).
"""

from __future__ import annotations

import logging
import time

from common import mav as cmav
from common.errors import LinkError
from common.plane_modes import PLANE_MODES, mode_name

from .config import HandbackConfig
from .link import command_mode, link_closed
from .outcome import EXIT_EMERGENCY, EXIT_ENVELOPE, EXIT_MODE_CHANGED

log = logging.getLogger("companion")
M = cmav.mav
PLANE_NUMBERS = {name: number for number, name in PLANE_MODES.items()}


#: Exits after which a mode the companion changed is not handed back, and why.
NO_HANDBACK = {
    EXIT_EMERGENCY: "the vehicle reported EMERGENCY or took a failsafe itself: its mode stands",
    EXIT_MODE_CHANGED: "someone else changed the mode during the flight: theirs stands",
    EXIT_ENVELOPE: "envelope protection commanded its recovery mode instead",
}


def hand_back(conn, found: int, code: int, cfg: HandbackConfig | None) -> dict:
    """Restore the mode the companion found (``found``, before it commanded MANUAL), or
    ``handback.mode``, after an exit with ``code``; the sticks are released before this.
    Returns the summary's ``handback`` entry."""
    cfg = cfg or HandbackConfig()
    out: dict = {"found": mode_name(found), "setting": cfg.mode, "mode": None, "sent": False,
                 "confirmed": False, "why": None}  # fmt: skip
    if code in NO_HANDBACK:
        out["why"] = NO_HANDBACK[code]
        log.warning("mode not handed back: %s", out["why"])
        return out
    if cfg.mode == "none":
        out["why"] = "handback.mode none: left in MANUAL"
        log.warning("leaving the vehicle in MANUAL (handback.mode: none): nobody is on the "
                    "sticks but the radio")  # fmt: skip
        return out
    number = found if cfg.mode == "found" else PLANE_NUMBERS[cfg.mode]
    vehicle = conn.target_system
    out.update(hand_back_mode(conn, vehicle_system=vehicle, mode=number, confirm_s=cfg.confirm_s))
    if out["confirmed"]:
        log.info("handed back: the vehicle is in %s again (it was in %s before --set-manual)",
                 out["mode"], out["found"])  # fmt: skip
    else:
        log.error("could not hand the mode back to %s: %s; the vehicle may still be in MANUAL",
                  out["mode"], out["why"])  # fmt: skip
    return out


def hand_back_mode(conn, *, vehicle_system: int, mode: int, confirm_s: float) -> dict:
    """Command ArduPlane mode ``mode`` and wait up to ``confirm_s`` for a HEARTBEAT that
    shows it (re-asked every second). Returns what happened, for the summary: never
    raises for a dead link, it says so instead."""
    out = {"mode": mode_name(mode), "sent": False, "confirmed": False, "why": None}
    if link_closed(conn):
        out["why"] = f"link closed ({link_closed(conn)}): nothing can reach the vehicle"
        return out
    deadline = time.monotonic() + confirm_s
    next_ask = 0.0
    try:
        while time.monotonic() < deadline:
            if time.monotonic() >= next_ask:
                command_mode(conn, vehicle_system, mode)
                out["sent"] = True
                next_ask = time.monotonic() + 1.0
            m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.1)
            if (m is not None and m.get_srcSystem() == vehicle_system
                    and m.type not in (M.MAV_TYPE_GCS, M.MAV_TYPE_ONBOARD_CONTROLLER)
                    and m.custom_mode == mode):  # fmt: skip
                out["confirmed"] = True
                return out
    except (OSError, LinkError) as exc:
        out["why"] = f"link failed: {exc}"
        return out
    out["why"] = f"no HEARTBEAT in {mode_name(mode)} within {confirm_s:g} s"
    return out
