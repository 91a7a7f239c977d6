"""Counters of everything the bridge rejected, clamped or ignored (issue 2, "Bad input").

Each counter belongs to one SYS_STATUS error field so a ground station sees
them without reading logs:

    errors_count1  link: garbage, bad CRC, truncated, bad signature, unsigned
    errors_count2  authority: input from a non-GCS system id or for another target
    errors_count3  values: out-of-range PWM / MANUAL_CONTROL axes clamped
    errors_count4  protocol: mission sequence errors, bad parameter names, unsupported commands,
                   FTP requests (no file system)
"""

from __future__ import annotations

from collections import Counter

GROUP = {
    "bad_prefix": 1,
    "bad_crc": 1,
    "bad_length": 1,
    "bad_data": 1,
    "bad_signature": 1,
    "unknown_message": 1,
    "override_not_gcs": 2,
    "override_wrong_target": 2,
    "manual_not_gcs": 2,
    "manual_wrong_target": 2,
    "command_wrong_target": 2,
    "pwm_out_of_range": 3,
    "manual_out_of_range": 3,
    "mission_bad_sequence": 4,
    "mission_bad_item": 4,
    "mission_timeout": 4,
    "mission_unsupported": 4,
    "param_bad_name": 4,
    "param_read_only": 4,
    "param_bad_value": 4,
    "command_unsupported": 4,
    "ftp_request": 4,
    "command_bad_value": 4,
    "message_unavailable": 4,
    "lockstep_timeout": 4,
}


#: Counted and logged but not announced by STATUSTEXT: what every ground station does on
#: connect (MAVProxy, MAVSDK and QGroundControl probe commands, mission types and
#: messages a plane may not have). Each is still answered (COMMAND_ACK UNSUPPORTED / MISSION_ACK UNSUPPORTED) and
#: counted in SYS_STATUS errors_count4.
QUIET = frozenset(
    {"command_unsupported", "mission_unsupported", "ftp_request", "message_unavailable"}
)


class Rejects:
    """Named counters with SYS_STATUS grouping and a compact summary."""

    def __init__(self) -> None:
        self.counts: Counter[str] = Counter()
        self._reported: Counter[str] = Counter()

    def add(self, name: str, n: int = 1) -> None:
        if name not in GROUP:
            raise KeyError(f"unknown reject counter {name!r}")
        self.counts[name] += n

    def group_totals(self) -> tuple[int, int, int, int]:
        out = [0, 0, 0, 0]
        for name, n in self.counts.items():
            out[GROUP[name] - 1] += n
        return (out[0], out[1], out[2], out[3])

    @property
    def total(self) -> int:
        return sum(self.counts.values())

    def new_since_report(self) -> dict[str, int]:
        """Counters that grew since the last call (and mark them reported)."""
        grown = {k: v - self._reported[k] for k, v in self.counts.items() if v > self._reported[k]}
        self._reported = Counter(self.counts)
        return grown

    def summary(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in sorted(self.counts.items())) or "none"
