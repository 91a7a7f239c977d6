"""MAVLink FTP (FILE_TRANSFER_PROTOCOL) without a file system: answered at once.

Ground stations try MAVLink FTP before the classic protocols (MAVProxy fetches
parameters as ``@PARAM/param.pck`` first). A vehicle that never answers makes them
wait for a timeout before they fall back. The bridge has no files, so it answers
every request at once, the way ArduPilot's FTP server answers a path it does not
have:

- ResetSessions and TerminateSession: ACK (there is nothing to close);
- OpenFileRO, OpenFileWO, CreateFile, ListDirectory, CalcFileCRC32, RemoveFile,
  RemoveDirectory, CreateDirectory, TruncateFile, Rename: NAK FileNotFound;
- ReadFile, BurstReadFile, WriteFile (no session can be open): NAK InvalidSession;
- anything else: NAK UnknownCommand.

Each request is counted (``ftp_request``, SYS_STATUS errors_count4). The reply's
payload is packed by pymavlink (``pymavlink.mavftp_op.FTP_OP``); the request's
12-byte header (seq, session, opcode, ...) is read in the layout MAVLink's FTP
specification gives it.
"""

from __future__ import annotations

import logging
import struct

from pymavlink import mavftp_op as op
from pymavlink.dialects.v20 import ardupilotmega as mavlink2
from pymavlink.mavftp import FtpError

from .counters import Rejects

log = logging.getLogger("sim_bridge.ftp")
M = mavlink2

_HEADER = struct.Struct("<HBBBBBBI")  # seq, session, opcode, size, req_opcode, burst, pad, offset
_NOT_FOUND = {
    op.OP_OpenFileRO, op.OP_OpenFileWO, op.OP_CreateFile, op.OP_ListDirectory,
    op.OP_CalcFileCRC32, op.OP_RemoveFile, op.OP_RemoveDirectory, op.OP_CreateDirectory,
    op.OP_TruncateFile, op.OP_Rename,
}  # fmt: skip
_NO_SESSION = {op.OP_ReadFile, op.OP_BurstReadFile, op.OP_WriteFile}


def reply_for(payload: bytes) -> tuple[int, int | None, int, int, int]:
    """(reply opcode, error code or None for an ACK, request seq, session, request opcode)."""
    seq, session, opcode, *_ = _HEADER.unpack_from(bytes(payload))
    if opcode in (op.OP_ResetSessions, op.OP_TerminateSession):
        return op.OP_Ack, None, seq, session, opcode
    if opcode in _NOT_FOUND:
        return op.OP_Nack, FtpError.FileNotFound, seq, session, opcode
    if opcode in _NO_SESSION:
        return op.OP_Nack, FtpError.InvalidSession, seq, session, opcode
    return op.OP_Nack, FtpError.UnknownCommand, seq, session, opcode


class FtpServer:
    """Answers FILE_TRANSFER_PROTOCOL addressed to this vehicle (or to everyone)."""

    def __init__(self, *, rejects: Rejects, send_to, sysid: int = 1) -> None:
        self.rejects = rejects
        self.send_to = send_to
        self.sysid = sysid

    def handle(self, m, peer) -> bool:
        if m.get_type() != "FILE_TRANSFER_PROTOCOL":
            return False
        if m.target_system not in (self.sysid, 0):
            return True
        self.rejects.add("ftp_request")
        try:
            code, error, seq, session, req = reply_for(m.payload)
        except struct.error:
            log.warning("FILE_TRANSFER_PROTOCOL with a short payload ignored")
            return True
        data = bytearray([int(error)]) if error is not None else None
        # As ArduPilot's FTP server: the request's session, its seq + 1, its opcode named.
        reply = op.FTP_OP(seq=(seq + 1) % 65536, session=session, opcode=code,
                          size=len(data or b""), req_opcode=req, burst_complete=0, offset=0,
                          payload=data)  # fmt: skip
        body = reply.pack()
        body += bytearray(251 - len(body))
        log.info("FTP request opcode %d answered %s", req, "ACK" if error is None else
                 f"NAK {FtpError(error).name}")  # fmt: skip
        self.send_to(
            M.MAVLink_file_transfer_protocol_message(
                0, m.get_srcSystem(), m.get_srcComponent(), list(body)
            ),  # fmt: skip
            peer,
        )
        return True
