"""How busy a stage kept the machine: its CPU time against its wall time x cores.

``StageMeter`` measures a stage's wall time and the CPU time (user + system) of this
process and of every child process it waited for: the local pool's workers, the
bridge and companion processes of MAVLink flights, the training commands. The
stage's utilisation is that CPU time over wall time x cores (1.0: every core busy
from start to end). Ray's workers are not children of the driver, so a Ray stage
shows only the driver's share.
"""

from __future__ import annotations

import os
import resource
import time
from pathlib import Path

from common.jsonio import read_json, write_json_atomic


def _cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


class StageMeter:
    """``with StageMeter() as m: ...``; then ``m.wall_s``, ``m.cpu_s``, ``m.record()``."""

    def __init__(self) -> None:
        self.cores = os.cpu_count() or 1
        self.wall_s = self.cpu_s = 0.0

    def __enter__(self) -> StageMeter:
        self._t0, self._c0 = time.monotonic(), _cpu_s()
        return self

    def __exit__(self, *_exc) -> None:
        self.wall_s = time.monotonic() - self._t0
        self.cpu_s = _cpu_s() - self._c0

    @property
    def utilisation(self) -> float:
        return self.cpu_s / (self.wall_s * self.cores) if self.wall_s > 0 else 0.0

    def record(self) -> dict:
        return {"wall_s": round(self.wall_s, 2), "cpu_s": round(self.cpu_s, 2),
                "cores": self.cores, "utilisation": round(self.utilisation, 3)}  # fmt: skip


def write_stage(path: Path, stage: str, meter: StageMeter, **extra) -> None:
    """Add ``stage``'s figures (and ``extra``) to ``path`` (``utilisation.json`` beside
    ``timings.json``)."""
    data = read_json(path) if path.is_file() else {}
    data[stage] = {**meter.record(), **extra}
    write_json_atomic(path, data)
