"""Benchmark: the floor that pymavlink puts under a flight, against raw JSBSim (issue 18).

Issue 18's flight target is >= 0.5x raw JSBSim: everything a flight does besides the physics
may cost no more than the physics itself. pymavlink stays the codec (the issue's rule), so
its share of a frame is a cost no change of ours removes. In one run, side by side:

  raw      -- the aircraft's JSBSim model stepped in this process, 12 FDM steps per 0.1 s
              frame (``bench_flight.raw_rate``): us per frame;
  codec    -- what pymavlink does per frame of a real flight, timed on that flight's own
              messages (a tlog recorded by ``--tlog`` or flown here in process): the
              bridge packing each frame's telemetry (``msg.pack`` on the ``MAVLink``
              object), the companion parsing it as one datagram (``parse_buffer``), the
              companion packing its RC_CHANNELS_OVERRIDE and the bridge parsing it; plus the
              tlog record of every message (``common.tlog.TlogWriter``, to a temporary file);
  flight   -- with a flight flown here: its wall us per frame in process (no sockets).

The codec is timed twice on the same messages: pymavlink's own calls (the reference) and
``common.mavcodec`` (what the bridge and the companion call now: the same bytes and message
objects, ``tests/common/test_mavcodec.py``), with their ratio per piece.

It prints the ceiling the codec alone leaves (raw / (raw + codec): a flight that did
nothing but the physics and pymavlink), and what the target leaves for everything else per
frame (raw - codec: the filter, the features, the policy, the sequencer, the safety layer,
the bridge's state and telemetry building, both loops) against what that is in the flight
of the same run (flight - raw - codec).

Usage: python bench/bench_codec_floor.py [--laps 1] [--repeat 3] [--tlog FLIGHT.tlog]
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "bench"))

from bench_flight import fly_inprocess, raw_rate  # noqa: E402

VEHICLE_SYSID = 1


def frames_of(tlog: Path) -> tuple[list[list], list]:
    """The vehicle's messages of each frame (those between two overrides) and the
    companion's overrides, as pymavlink message objects, from the first override on."""
    import os

    from pymavlink import mavutil

    os.environ["MAVLINK20"] = "1"  # MAVLink 2 message classes, as the bridge packs them
    conn = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    frames: list[list] = []
    overrides: list = []
    current: list = []
    while (m := conn.recv_match()) is not None:
        if m.get_type() == "RC_CHANNELS_OVERRIDE":
            if overrides:
                frames.append(current)
            overrides.append(m)
            current = []
        elif m.get_srcSystem() == VEHICLE_SYSID and overrides:
            current.append(m)
    conn.close()
    if len(frames) < 10:
        raise SystemExit(f"{tlog}: {len(frames)} frames with an override; fly a longer flight")
    return frames, overrides[: len(frames)]


def codec_us_per_frame(frames: list[list], overrides: list, *, fast: bool = False) -> dict:
    """pymavlink's work per frame on these messages, us (see the module docstring); with
    ``fast``, the same work through ``common.mavcodec``."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from common import mavcodec
    from common.tlog import TlogWriter

    if fast:  # the bridge packs with ``frame``, the companion sends with ``pack``
        tpack, pack, parse = mavcodec.frame, mavcodec.pack, mavcodec.parse_buffer
    else:

        def pack(m, mav):
            return m.pack(mav)

        tpack = pack

        def parse(mav, d):
            return mav.parse_buffer(d)

    bridge = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    companion = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    n = len(frames)
    t0 = time.perf_counter()
    datagrams = [b"".join(tpack(m, bridge) for m in msgs) for msgs in frames]
    t1 = time.perf_counter()
    parsed = 0
    for d in datagrams:
        parsed += len(parse(companion, d) or ())
    t2 = time.perf_counter()
    sent = [pack(o, companion) for o in overrides]
    t3 = time.perf_counter()
    for s in sent:
        parse(bridge, s)
    t4 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        w = TlogWriter(Path(tmp) / "r.tlog")
        t5 = time.perf_counter()
        for msgs, o in zip(frames, overrides, strict=True):
            for m in msgs:
                w.write_message(m)
            w.write_message(o)
        w.close()
        t6 = time.perf_counter()
    if parsed != sum(len(m) for m in frames):
        raise RuntimeError(f"parsed {parsed} messages of {sum(len(m) for m in frames)}")
    us = {
        "telemetry_pack": (t1 - t0) / n * 1e6,
        "telemetry_parse": (t2 - t1) / n * 1e6,
        "override_pack": (t3 - t2) / n * 1e6,
        "override_parse": (t4 - t3) / n * 1e6,
        "tlog_record": (t6 - t5) / n * 1e6,
    }
    us["total"] = sum(us.values())
    us["messages_per_frame"] = sum(len(m) for m in frames) / n + 1
    return us


def codec_both(frames: list[list], overrides: list, passes: int) -> tuple[dict, dict]:
    """pymavlink's and mavcodec's work per frame, each piece the best of ``passes`` passes,
    the two alternating pass by pass (so a busy moment of the machine hits both alike)."""
    ref: list[dict] = []
    fast: list[dict] = []
    for _ in range(passes):
        ref.append(codec_us_per_frame(frames, overrides))
        fast.append(codec_us_per_frame(frames, overrides, fast=True))

    def best(rows: list[dict]) -> dict:
        out = {k: min(r[k] for r in rows) for k in rows[0] if k != "total"}
        out["messages_per_frame"] = rows[0]["messages_per_frame"]
        out["total"] = sum(v for k, v in out.items() if k != "messages_per_frame")
        return out

    return best(ref), best(fast)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--tlog", help="time the codec on this flight's messages (no flight flown)")
    ap.add_argument("--pilot", default="expert", help="companion --pilot (expert | bc:PATH.npz)")
    ap.add_argument("--track", default="configs/tracks/task1.yaml")
    ap.add_argument("--laps", type=int, default=1)
    ap.add_argument("--aircraft", default="f16")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--bridge-config", default="configs/bridge/eval.yaml")
    ap.add_argument("--repeat", type=int, default=3, help="raw / codec / flight, alternating")
    ap.add_argument("--raw-sim-s", type=float, default=300.0, help="simulated s of raw JSBSim")
    ap.add_argument("--passes", type=int, default=5,
                    help="codec passes per repeat, each piece the best of them")  # fmt: skip
    ap.add_argument("--wall-timeout-s", type=float, default=900.0)
    ap.add_argument("--json", help="also write the results here")
    args = ap.parse_args(argv)

    print(f"machine: {platform.machine()}, {platform.python_version()}, {platform.node()}; "
          f"{time.strftime('%Y-%m-%d %H:%M:%S %Z')}")  # fmt: skip
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeat):
            raw_us = 0.1e6 / raw_rate(args.aircraft, args.raw_sim_s)
            flight_us = None
            tlog = Path(args.tlog) if args.tlog else None
            if tlog is None:
                f = fly_inprocess(REPO, args, Path(tmp) / f"f{i}")
                flight_us = 0.1e6 / f["sim_s_per_wall_s"]
                tlog = Path(tmp) / f"f{i}" / "flight.tlog"
            msgs = frames_of(tlog)
            codec, fast = codec_both(*msgs, args.passes)
            rows.append({"raw_us": raw_us, "codec_us": codec, "fast_us": fast,
                         "flight_us": flight_us})  # fmt: skip
            print(f"[{i + 1}/{args.repeat}] raw JSBSim {raw_us:6.0f} us/frame, pymavlink "
                  f"{codec['total']:5.0f} us/frame ({codec['messages_per_frame']:.1f} messages), "
                  f"mavcodec {fast['total']:5.0f}"
                  + (f", flight in process {flight_us:6.0f} us/frame" if flight_us else ""))  # fmt: skip

    def med(xs):
        return statistics.median(xs)

    raw = med([r["raw_us"] for r in rows])
    parts = {k: med([r["codec_us"][k] for r in rows]) for k in rows[0]["codec_us"]}
    fparts = {k: med([r["fast_us"][k] for r in rows]) for k in rows[0]["fast_us"]}
    print(f"\nmedian of {len(rows)}, us per 0.1 s frame:        pymavlink  mavcodec  faster")
    print(f"  raw JSBSim                       {raw:7.0f}")
    for k in ("telemetry_pack", "telemetry_parse", "override_pack", "override_parse",
              "tlog_record", "total"):  # fmt: skip
        print(f"  codec / record: {k:<17}{parts[k]:7.0f}  {fparts[k]:8.0f}  "
              f"{parts[k] / max(fparts[k], 1e-9):5.2f}x")  # fmt: skip
    out = {"raw_us": raw, "codec_us": parts, "mavcodec_us": fparts, "rows": rows}
    for name, codec in (("pymavlink", parts["total"]), ("mavcodec", fparts["total"])):
        print(f"  {name}: {codec / raw:.2f}x the physics; ceiling raw / (raw + codec) = "
              f"{raw / (raw + codec):.2f}x raw; left for everything else at 0.5x raw: "
              f"{raw - codec:.0f} us")  # fmt: skip
        out[name] = {"ceiling_ratio": raw / (raw + codec), "budget_left_us": raw - codec}
    codec = fparts["total"]  # what this tree's flight spends on the codec
    flights = [r["flight_us"] for r in rows if r["flight_us"]]
    if flights:
        fl = med(flights)
        rest = fl - raw - codec
        print(
            f"  the in-process flight (this tree, mavcodec): {fl:.0f} us/frame = "
            f"{raw / fl:.2f}x raw; everything else {rest:.0f} us, "
            f"{rest / max(raw - codec, 1e-9):.1f}x what 0.5x leaves"
        )
        out.update(flight_us=fl, flight_ratio=raw / fl, everything_else_us=rest)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
