"""Telemetry logs in MAVProxy/QGroundControl's tlog format (MAVLINK.md "Logs").

Each record: 8-byte big-endian uint64 microseconds since the Unix epoch, then
the raw MAVLink frame (signature included), nothing in between. pymavlink's
``mavutil.mavlink_connection("x.tlog")`` and ``mavlogdump.py`` read it.

The writer is crash-safe: every record goes to the OS in one unbuffered
``write``, so after ``kill -9`` the file is readable up to the last record
written; the worst case is the record being written at that instant, which
readers skip as a truncated frame. With ``batched=True`` (the companion's control
loop) records collect in memory and go to the OS in one ``write`` per ``flush()``
(once per telemetry frame there) or every 64 KiB: after ``kill -9`` the file is
readable up to the last flush, and at most the records since then are lost.
"""

from __future__ import annotations

import os
import struct
import time
from pathlib import Path

from .errors import BcpilotError

_HEADER = struct.Struct(">Q")


class TlogExistsError(BcpilotError):
    """Refusing to overwrite an existing log."""


class TlogWriter:
    """Append MAVLink frames with wall-clock timestamps to a tlog file."""

    #: A batched writer flushes by itself when this many bytes are waiting.
    BATCH_BYTES = 65536

    def __init__(self, path: str | Path, *, overwrite: bool = False, batched: bool = False) -> None:
        self.path = Path(path)
        if self.path.exists() and not overwrite:
            raise TlogExistsError(f"{self.path} exists; pass overwrite to replace it")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC
        self._fd: int | None = os.open(self.path, flags, 0o644)
        self.records = 0
        self._batched = batched
        self._pending = bytearray()

    def write(self, frame: bytes, t_unix_s: float | None = None) -> None:
        """One record; ``frame`` is a complete MAVLink packet as sent on the wire."""
        if self._fd is None:
            raise ValueError(f"{self.path}: write after close")
        t = time.time() if t_unix_s is None else t_unix_s
        record = _HEADER.pack(int(t * 1e6)) + bytes(frame)
        self.records += 1
        if not self._batched:
            os.write(self._fd, record)
            return
        self._pending += record
        if len(self._pending) >= self.BATCH_BYTES:
            self.flush()

    def flush(self) -> None:
        """Hand the waiting records to the OS in one write (a no-op unbatched)."""
        while self._pending and self._fd is not None:  # a regular file takes it all at once
            del self._pending[: os.write(self._fd, self._pending)]

    def write_message(self, msg) -> None:
        """Record a pymavlink message (received or just sent)."""
        buf = msg.get_msgbuf()
        if buf:
            self.write(buf)

    def close(self) -> None:
        if self._fd is not None:
            self.flush()
            os.fsync(self._fd)
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
