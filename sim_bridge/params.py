"""Parameters a ground station can list, read and set (MAVLINK.md "Parameters").

A small real set: ArduPilot names where ArduPilot has them (RC_OVERRIDE_TIME,
MAV_GCS_SYSID, SYSID_THISMAV, RCn_REVERSED), SIM_* for the simulator's own
settings. Each parameter is a getter plus an optional setter with a range;
read-only ones answer a PARAM_SET with their unchanged value (as ArduPilot does).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

from pymavlink.dialects.v20 import ardupilotmega as mavlink2

from .counters import Rejects

log = logging.getLogger("sim_bridge.params")
M = mavlink2


@dataclass(frozen=True)
class Param:
    name: str
    get: Callable[[], float]
    set: Callable[[float], None] | None = None
    lo: float = float("-inf")
    hi: float = float("inf")
    integer: bool = False
    doc: str = ""

    @property
    def mav_type(self) -> int:
        return M.MAV_PARAM_TYPE_INT32 if self.integer else M.MAV_PARAM_TYPE_REAL32


class ParamTable:
    """PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET, answered with PARAM_VALUE."""

    def __init__(self, params: list[Param], *, rejects: Rejects, send_to, send_all) -> None:
        self.params = list(params)
        self.index = {p.name: i for i, p in enumerate(self.params)}
        self.rejects = rejects
        self.send_to = send_to
        self.send_all = send_all

    def handle(self, m, peer) -> bool:
        t = m.get_type()
        if t not in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            return False
        if m.target_system not in (1, 0):
            return True
        if t == "PARAM_REQUEST_LIST":
            for i in range(len(self.params)):
                self.send_to(self._value(i), peer)
        elif t == "PARAM_REQUEST_READ":
            i = m.param_index if m.param_index >= 0 else self.index.get(_name(m.param_id), -1)
            if not 0 <= i < len(self.params):
                self.rejects.add("param_bad_name")
                log.warning("PARAM_REQUEST_READ for unknown %r / index %d", m.param_id, i)
                return True
            self.send_to(self._value(i), peer)
        else:
            self._set(m, peer)
        return True

    def _set(self, m, peer) -> None:
        name = _name(m.param_id)
        i = self.index.get(name)
        if i is None:
            self.rejects.add("param_bad_name")
            log.warning("PARAM_SET of unknown parameter %r ignored", name)
            return
        p = self.params[i]
        v = float(m.param_value)
        if p.set is None:
            self.rejects.add("param_read_only")
            log.warning("PARAM_SET of read-only %s ignored", name)
        elif not (p.lo <= v <= p.hi) or (p.integer and v != round(v)):
            self.rejects.add("param_bad_value")
            log.warning("PARAM_SET %s = %g rejected (range %g..%g)", name, v, p.lo, p.hi)
        else:
            try:
                p.set(round(v) if p.integer else v)
            except ValueError as exc:  # the setter's own validity rule
                self.rejects.add("param_bad_value")
                log.warning("PARAM_SET %s = %g rejected: %s", name, v, exc)
            else:
                log.info("parameter %s set to %g", name, v)
                self.send_all(self._value(i))  # ArduPilot announces a change to every GCS
                return
        self.send_to(self._value(i), peer)

    def _value(self, i: int):
        p = self.params[i]
        return M.MAVLink_param_value_message(
            p.name.encode("ascii"), float(p.get()), p.mav_type, len(self.params), i
        )


def _name(param_id) -> str:
    if isinstance(param_id, bytes):
        param_id = param_id.decode("ascii", "replace")
    return param_id.split("\x00", 1)[0]
