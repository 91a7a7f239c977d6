"""A tlog decoded once into columns (one table per message type), cached beside the file.

``tlog_columns(path, types)`` gives every frame of ``types`` in file order, as
numpy columns, and keeps them in ``<path>.columns.npz`` (written atomically) under
the tlog's sha256: an unchanged tlog is never decoded again, a changed one is. A
cache file that cannot be read, or was made from other bytes, another format or
other types, is ignored (with a warning when unreadable) and rebuilt.

The decoder does what pymavlink's tlog reader does, on the whole file at once:

- the index: the same walk as ``mavutil.mavmmaplog.init_arrays`` (record = 8-byte
  big-endian microseconds + one MAVLink 1/2 frame; a byte that starts no frame is
  skipped; frames of ids the dialect lacks are stepped over, not listed);
- each frame of a wanted type as ``MAVLink.decode`` does it: CRC (pymavlink's
  ``x25crc``, with the type's crc_extra) checked, payload zero-padded to the type's
  size (MAVLink 2 truncates trailing zeros), fields unpacked with the layout of
  pymavlink's own message class (``unpacker.format``, ``ordered_fieldnames``);
- ``BAD`` for a frame whose CRC fails, ``TRUNCATED`` for one cut off by the end of
  the file. pymavlink stays the reference: ``pymavlink_columns`` builds the same
  columns from ``mavutil`` + ``MAVLink.decode``, and tests hold the two equal.

Columns of each table: ``_t_us`` (the record's timestamp, us since the Unix epoch),
``_src_system``, ``_src_component``, then the message's fields by name (numbers as
pymavlink's struct formats give them; char[] fields as raw bytes, see ``text``).
"""

from __future__ import annotations

import hashlib
import json
import logging
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from pymavlink.generator import mavcrc

from .atomic import atomic_write

log = logging.getLogger("common.tlogcols")
FORMAT = "bcpilot-tlog-columns-1"
CACHE_SUFFIX = ".columns.npz"
#: ``kind`` of a frame that fails its CRC / is cut off by the end of the file.
BAD, TRUNCATED = -1, -2
_NP = {"B": "u1", "b": "i1", "H": "<u2", "h": "<i2", "I": "<u4", "i": "<i4", "Q": "<u8",
       "q": "<i8", "f": "<f4", "d": "<f8", "c": "S1"}  # fmt: skip
_SIGNED = mavlink.MAVLINK_IFLAG_SIGNED
_SIG_LEN = mavlink.MAVLINK_SIGNATURE_BLOCK_LEN


@dataclass(frozen=True)
class TlogColumns:
    """The frames of ``types`` in a tlog, in file order."""

    sha256: str
    size_bytes: int
    types: tuple[str, ...]
    kind: np.ndarray
    """(n,) int16: per frame of a wanted type, its index in ``types``, or BAD / TRUNCATED."""
    row: np.ndarray
    """(n,) int32: the frame's row in its type's table (-1 for BAD / TRUNCATED)."""
    tables: dict[str, np.ndarray]
    """Per type a structured array: ``_t_us``, ``_src_system``, ``_src_component``, then
    the message's fields."""
    n_indexed: int
    """Frames pymavlink's index lists (every type the dialect knows)."""
    tail_bytes: int
    """Bytes after the end of the last indexed frame (a record cut before its header)."""

    def rows(self, mtype: str, fields: tuple[str, ...]) -> list[tuple]:
        """``mtype``'s rows as tuples of Python numbers (exactly pymavlink's values)."""
        t = self.tables[mtype]
        return list(zip(*[t[f].tolist() for f in fields], strict=True))


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def text(raw: bytes) -> str:
    """A char[] field as pymavlink's message classes give it (up to the first NUL)."""
    return raw.split(b"\x00", 1)[0].decode("ascii", errors="replace")


def _crc(buf, extra: bytes) -> int:
    """CRC-16/MCRF4XX of ``buf`` then ``extra`` as pymavlink computes it (its fastcrc call,
    or its pure-Python one)."""
    if mavcrc.mcrf4xx is not None:
        return mavcrc.mcrf4xx(extra, mavcrc.mcrf4xx(buf, 0xFFFF))
    return mavcrc.x25crc(bytes(buf) + extra).crc


def _table(cls, n: int) -> np.ndarray:
    """An empty table of ``n`` rows of ``cls``: the record's columns, then its fields."""
    dt = _layout(cls)
    names = ("_t_us", "_src_system", "_src_component", *cls.fieldnames)
    formats = ["<u8", "u1", "u1", *[dt.fields[f][0] for f in cls.fieldnames]]
    return np.zeros(n, dtype=np.dtype({"names": list(names), "formats": formats}))


def _layout(cls) -> np.dtype:
    """numpy dtype of ``cls``'s wire payload (pymavlink's struct format, packed)."""
    fmt, formats, count = cls.unpacker.format.lstrip("<"), [], ""
    for ch in fmt:
        if ch.isdigit():
            count += ch
            continue
        n = int(count or 1)
        count = ""
        formats.append(f"S{n}" if ch == "s" else (_NP[ch] if n == 1 else (_NP[ch], (n,))))
    return np.dtype({"names": list(cls.ordered_fieldnames), "formats": formats})


_KNOWN = frozenset(mavlink.mavlink_map)
_INSTANCED = frozenset(i for i, c in mavlink.mavlink_map.items() if c.instance_field)


def _index(data: bytes) -> np.ndarray:
    """Offsets of the records ``mavmmaplog.init_arrays`` lists, in file order (its walk,
    without the per-type bookkeeping)."""
    n, out, ofs = len(data), [], 0
    known, instanced = _KNOWN, _INSTANCED
    while ofs + 14 < n:
        marker, plen = data[ofs + 8], data[ofs + 9]
        if marker == 0xFE:
            mtype, mlen, hlen = data[ofs + 13], plen + 16, 14
        elif marker == 0xFD:
            if ofs + 18 > n:
                break
            mtype = data[ofs + 15] | data[ofs + 16] << 8 | data[ofs + 17] << 16
            mlen, hlen = plen + 20 + (_SIG_LEN if data[ofs + 10] & _SIGNED else 0), 18
        else:  # no frame starts here (a malformed log): try the next byte
            ofs += 1
            continue
        if mtype in known:
            if mtype in instanced and ofs + hlen + plen > n:
                break  # pymavlink stops at a cut-off frame of a type with an instance field
            out.append(ofs)
        ofs += mlen
    return np.asarray(out, dtype=np.int64)


def _frame_end(a: np.ndarray, ofs: np.ndarray) -> np.ndarray:
    """File offset just past each record's frame (CRC and signature included)."""
    s = ofs + 8
    v2 = a[s] == 0xFD
    signed = v2 & ((a[np.minimum(s + 2, len(a) - 1)] & _SIGNED) != 0)
    return s + a[s + 1].astype(np.int64) + np.where(v2, 12, 8) + _SIG_LEN * signed


def decode(data: bytes, types: tuple[str, ...]) -> dict:
    """The columns of ``types`` in tlog bytes ``data`` (``TlogColumns`` fields, less the
    digest); see the module docstring for what is checked."""
    a = np.frombuffer(data, dtype=np.uint8)
    n = len(a)
    offs = _index(data)
    n_indexed = len(offs)
    tail = max(0, n - int(_frame_end(a, offs[-1:])[0])) if len(offs) else 0
    ids = {mavlink.mavlink_map[getattr(mavlink, f"MAVLINK_MSG_ID_{t}")].id: k
           for k, t in enumerate(types)}  # fmt: skip
    p = np.concatenate([a, np.zeros(300, dtype=np.uint8)])
    s = offs + 8
    v2 = p[s] == 0xFD
    msgid = np.where(v2, p[s + 7].astype(np.int64) | p[s + 8].astype(np.int64) << 8
                     | p[s + 9].astype(np.int64) << 16, p[s + 5])  # fmt: skip
    kind_all = np.full(len(offs), -9, dtype=np.int16)
    for i, k in ids.items():
        kind_all[msgid == i] = k
    wanted = np.flatnonzero(kind_all >= 0)
    offs, s, v2, kind = offs[wanted], s[wanted], v2[wanted], kind_all[wanted]
    end = _frame_end(p, offs)
    kind[end > n] = TRUNCATED
    hlen = np.where(v2, 10, 6)
    plen = p[s + 1].astype(np.int64)
    crc_at = s + hlen + plen
    crc = p[crc_at] | p[crc_at + 1].astype(np.int64) << 8
    tables, row = {}, np.full(len(kind), -1, dtype=np.int32)
    mv = memoryview(data)
    for k, mtype in enumerate(types):
        cls = mavlink.mavlink_map[getattr(mavlink, f"MAVLINK_MSG_ID_{mtype}")]
        sel = np.flatnonzero(kind == k)
        extra = bytes((cls.crc_extra,))
        ok = np.array([_crc(mv[b:e], extra) == c for b, e, c in zip(
            (s[sel] + 1).tolist(), crc_at[sel].tolist(), crc[sel].tolist(), strict=True)],
            dtype=bool)  # fmt: skip
        kind[sel[~ok]] = BAD
        sel = sel[ok]
        row[sel] = np.arange(len(sel), dtype=np.int32)
        dt = _layout(cls)
        cols = np.arange(dt.itemsize)
        start = (s[sel] + hlen[sel])[:, None]
        mat = np.where(cols < np.minimum(plen[sel], dt.itemsize)[:, None], p[start + cols], 0)
        rec = np.ascontiguousarray(mat, dtype=np.uint8).view(dt).reshape(len(sel))
        t_us = p[offs[sel][:, None] + np.arange(8)].astype(np.uint8).copy().view(">u8")
        src = np.where(v2[sel], 5, 3)
        table = _table(cls, len(sel))
        table["_t_us"] = t_us.reshape(len(sel))
        table["_src_system"] = p[s[sel] + src]
        table["_src_component"] = p[s[sel] + src + 1]
        for f in cls.fieldnames:
            table[f] = rec[f]
        tables[mtype] = table
    return {"types": tuple(types), "kind": kind, "row": row, "tables": tables,
            "n_indexed": n_indexed, "tail_bytes": tail}  # fmt: skip


def pymavlink_columns(path: str | Path, types: tuple[str, ...]) -> dict:
    """The same columns as ``decode``, built from pymavlink itself: ``mavutil``'s tlog
    index and ``MAVLink.decode`` on each listed frame (the reference, and the old path)."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(str(path), dialect="ardupilotmega")
    try:
        data, n = conn.data_map, conn.data_len
        offsets = getattr(conn, "offsets", None) or {}
        ids = {conn.name_to_id[t]: k for k, t in enumerate(types) if t in conn.name_to_id}
        listed = sorted(o for i in ids for o in offsets[i])
        kind, row, rows = [], [], {t: [] for t in types}
        for ofs in listed:
            end = ofs + 8 + data[ofs + 9] + (12 if data[ofs + 8] == 0xFD else 8)
            if data[ofs + 8] == 0xFD and data[ofs + 10] & _SIGNED:
                end += _SIG_LEN
            if end > n:
                kind.append(TRUNCATED), row.append(-1)
                continue
            try:
                msg = conn.mav.decode(bytearray(data[ofs + 8 : end]))
            except mavlink.MAVError:
                kind.append(BAD), row.append(-1)
                continue
            k = types.index(msg.get_type())
            fields = [getattr(msg, f"_{f}_raw", getattr(msg, f)) for f in msg.get_fieldnames()]
            t_us = int.from_bytes(data[ofs : ofs + 8], "big")
            rows[types[k]].append((t_us, msg.get_srcSystem(), msg.get_srcComponent(), *fields))
            kind.append(k), row.append(len(rows[types[k]]) - 1)
        n_indexed = int(getattr(conn, "_count", 0))
        tail = 0
        if listed or offsets:
            last = max(max(v) for v in offsets.values() if v)
            tail = max(0, n - int(_frame_end(np.frombuffer(data[last : last + 16], np.uint8),
                                              np.zeros(1, dtype=np.int64))[0]) - last)  # fmt: skip
    finally:
        conn.close()
    tables = {}
    for mtype in types:
        cls = mavlink.mavlink_map[getattr(mavlink, f"MAVLINK_MSG_ID_{mtype}")]
        tables[mtype] = table = _table(cls, len(rows[mtype]))
        for f, c in zip(table.dtype.names, zip(*rows[mtype], strict=True), strict=False):
            table[f] = np.array(c, dtype=table.dtype.fields[f][0])
    return {"types": tuple(types), "kind": np.array(kind, dtype=np.int16),
            "row": np.array(row, dtype=np.int32), "tables": tables,
            "n_indexed": n_indexed, "tail_bytes": tail}  # fmt: skip


# ---------------------------------------------------------------------------
# The cache beside the tlog
# ---------------------------------------------------------------------------


def cache_path(path: str | Path) -> Path:
    path = Path(path)
    return path.with_name(path.name + CACHE_SUFFIX)


def _load_cache(cache: Path, sha256: str, types: tuple[str, ...]) -> dict | None:
    """The cached columns, or None when absent, stale or unreadable (warned)."""
    if not cache.is_file():
        return None
    try:
        with np.load(cache, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
        meta = json.loads(str(arrays.pop("meta")))
        if meta.get("format") != FORMAT or meta.get("sha256") != sha256:
            return None  # made by another version, or from other bytes: rebuilt
        if not set(types) <= set(meta["types"]):
            return None
        tables = {t: arrays[f"table_{t}"] for t in meta["types"]}
        return {"types": tuple(meta["types"]), "kind": arrays["_kind"], "row": arrays["_row"],
                "tables": tables, "n_indexed": int(meta["n_indexed"]),
                "tail_bytes": int(meta["tail_bytes"])}  # fmt: skip
    except (OSError, ValueError, KeyError, EOFError, TypeError, zipfile.BadZipFile) as exc:
        log.warning("%s: unreadable tlog column cache, rebuilding it: %s", cache, exc)
        return None


def _save_cache(cache: Path, cols: dict, sha256: str, size: int) -> None:
    meta = {"format": FORMAT, "sha256": sha256, "size_bytes": size, "types": list(cols["types"]),
            "n_indexed": cols["n_indexed"], "tail_bytes": cols["tail_bytes"]}  # fmt: skip
    arrays = {f"table_{t}": tab for t, tab in cols["tables"].items()}
    try:
        with atomic_write(cache) as fh:
            np.savez(fh, meta=np.array(json.dumps(meta)), _kind=cols["kind"], _row=cols["row"],
                     **arrays)  # fmt: skip
    except OSError as exc:  # a read-only folder: the columns are still returned
        log.warning("%s: cannot write the tlog column cache: %s", cache, exc)


def tlog_columns(path: str | Path, types: tuple[str, ...], *, cache: bool = True) -> TlogColumns:
    """The columns of ``types`` in the tlog at ``path`` (see module docstring); with
    ``cache`` read from / written to ``cache_path(path)``. OSError if unreadable."""
    path = Path(path)
    data = path.read_bytes()
    sha = hashlib.sha256(data).hexdigest()
    cols = _load_cache(cache_path(path), sha, types) if cache else None
    if cols is None:
        cols = decode(data, types)
        if cache:
            _save_cache(cache_path(path), cols, sha, len(data))
    return TlogColumns(sha256=sha, size_bytes=len(data), **cols)
