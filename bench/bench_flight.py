"""Benchmark: a real evaluation flight against raw JSBSim, and each process's frame budget.

Issue 18, lever 1 ("profile first"). In one run, side by side:
  raw     -- the aircraft's JSBSim model stepped in this process: 12 FDM steps per 0.1 s
             frame at 120 Hz, the sticks set each frame; no telemetry, no I/O;
  flight  -- what an evaluation flies: ``python -m sim_bridge --clock lockstep --config
             configs/bridge/eval.yaml --mission TRACK`` and ``python -m companion
             --mission-from-vehicle --record --summary`` against it, as
             ``training/experiments/rollout.py`` starts them, from one or more checkouts
             (``--root``: a git worktree of an older commit is the baseline);
  inprocess -- with ``--inprocess``, the same flight from the same arguments in one
             process (``training/experiments/inprocess.py``: the bridge's and the
             companion's own code, no sockets), for each root that has it.
It prints simulated seconds per wall second for both, their ratio (target >= 0.5), and,
with ``--profile``, a per-frame budget of each process from py-spy (``py-spy record
--nonblocking --pid``, attached to both processes of a separate flight): microseconds of
busy time per frame under the main loop, by function, as a tree two levels deep.

Usage: python bench/bench_flight.py [--laps 3] [--repeat 3] [--profile] [--inprocess]
       [--root /tmp/base --root .]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from common.trackfile import load_track  # noqa: E402
from sim_bridge.aircraft import load_aircraft  # noqa: E402
from sim_bridge.vehicle import Vehicle  # noqa: E402

#: The loop each process runs once per frame: (function names, file ending); the deepest
#: match in a stack counts. Samples outside it (start-up, mission download, shutdown) are
#: not part of the frame budget.
ANCHORS = {
    "bridge": (("run",), "sim_bridge/server.py"),
    "companion": (("run", "_loop"), "companion/runner.py"),
}


# ---------------------------------------------------------------- raw JSBSim
def raw_rate(aircraft: str, sim_s: float, period_s: float = 0.1) -> float:
    """Simulated s per wall s of the bare FDM (a wings-level pilot keeps it flying)."""
    v = Vehicle(load_aircraft(aircraft))
    n, steps, run = int(round(sim_s / period_s)), v.steps_for(period_s), v.fdm.run
    pm = v.fdm.get_property_manager()
    roll, pitch = (
        pm.get_node(k).get_double_value for k in ("attitude/phi-rad", "attitude/theta-rad")
    )
    ail, elev = (pm.get_node(f"fcs/{k}-cmd-norm").set_double_value for k in ("aileron", "elevator"))
    t0 = time.perf_counter()
    for _ in range(n):
        ail(max(-0.3, min(0.3, -roll())))
        elev(max(-0.3, min(0.3, 0.5 * pitch())))  # JSBSim: + elevator is nose down
        for _ in range(steps):
            run()
    return n * period_s / (time.perf_counter() - t0)


# ---------------------------------------------------------------- a flight
def fly(root: Path, args, out: Path, profile: bool = False) -> dict:
    """One evaluation flight from checkout ``root``; its rate from the companion's tlog."""
    out.mkdir(parents=True, exist_ok=True)
    tlog, summary, port_file = out / "flight.tlog", out / "summary.json", out / "port"
    croot = (args.companion_root or root).resolve()
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONUNBUFFERED="1")
    cenv = dict(env, PYTHONPATH=str(croot))
    py = sys.executable
    logs = {k: open(out / f"{k}.log", "wb") for k in ("bridge", "companion")}  # noqa: SIM115
    t_start = time.monotonic()
    bridge = subprocess.Popen(
        [py, "-m", "sim_bridge", "--aircraft", args.aircraft, "--listen", "127.0.0.1:0",
         "--port-file", str(port_file), "--clock", "lockstep", "--mission", args.track,
         "--seed", str(args.seed), "--config", args.bridge_config, "--log-level", "WARNING"],
        cwd=root, env=env, stdout=logs["bridge"], stderr=subprocess.STDOUT,
    )  # fmt: skip
    spies: dict[str, subprocess.Popen] = {}
    try:
        while not (port_file.exists() and port_file.read_text().strip().isdigit()):
            if bridge.poll() is not None or time.monotonic() - t_start > 60:
                raise RuntimeError(f"bridge did not start; see {out / 'bridge.log'}")
            time.sleep(0.02)
        port = int(port_file.read_text())
        leg_m = load_track(str(croot / args.track))[0].leg_m
        comp = subprocess.Popen(
            [py, "-m", "companion", "--connect", f"udpout:127.0.0.1:{port}",
             "--pilot", args.pilot, "--mission-from-vehicle", "--leg-m", repr(leg_m),
             "--aircraft", args.aircraft, "--seed", str(args.seed), "--record", str(tlog),
             "--summary", str(summary), "--laps", str(args.laps), "--quiet"],
            cwd=croot, env=cenv, stdout=logs["companion"], stderr=subprocess.STDOUT,
        )  # fmt: skip
        if profile:
            for name, proc in (("bridge", bridge), ("companion", comp)):
                spies[name] = _py_spy(proc.pid, out / f"{name}.pyspy.txt", args.rate_hz)
        cpu = _cpu_samples(bridge.pid, comp, args.wall_timeout_s)
        code = comp.wait()
    finally:
        for p in (locals().get("comp"), bridge):
            if p is not None and p.poll() is None:
                p.terminate()
                p.wait(10)
        for s in spies.values():
            s.wait(30)
        for f in logs.values():
            f.close()
    wall_all = time.monotonic() - t_start
    if code != 0:
        raise RuntimeError(f"companion exited {code}; see {out / 'companion.log'}")
    sim_s, wall_s, stamps = _frame_clock(tlog)
    frames = len(stamps) - 1
    rec = {"root": str(root), "sim_s": sim_s, "flight_wall_s": wall_s, "frames": frames,
           "sim_s_per_wall_s": sim_s / wall_s, "wall_s_with_start_up": wall_all,
           "cpu_us_per_frame": _cpu_per_frame(cpu, stamps),
           "summary": json.loads(summary.read_text())}  # fmt: skip
    if profile:
        rec["budget"] = {k: budget(out / f"{k}.pyspy.txt", frames, args.rate_hz, ANCHORS[k])
                         for k in spies}  # fmt: skip
    return rec


def _py_spy(pid: int, path: Path, rate_hz: int) -> subprocess.Popen:
    exe = shutil.which("py-spy") or str(Path(sys.executable).parent / "py-spy")
    return subprocess.Popen(
        [exe, "record", "--pid", str(pid), "--nonblocking", "--function", "--rate",
         str(rate_hz), "--format", "raw", "--output", str(path)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def _cpu_samples(bridge_pid: int, comp: subprocess.Popen, timeout_s: float) -> list:
    """[(unix s, bridge (user, sys) CPU s, companion (user, sys))] every 50 ms until the
    companion exits."""
    tick = os.sysconf("SC_CLK_TCK")

    def cpu_s(pid: int) -> float:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rpartition(")")[2].split()
        return int(fields[11]) / tick, int(fields[12]) / tick  # utime, stime

    out, deadline = [], time.monotonic() + timeout_s
    while comp.poll() is None and time.monotonic() < deadline:
        try:
            out.append((time.time(), cpu_s(bridge_pid), cpu_s(comp.pid)))
        except (OSError, IndexError, ValueError):
            pass  # exiting
        time.sleep(0.05)
    if comp.poll() is None:
        raise RuntimeError(f"the flight took longer than {timeout_s:g} s of wall time")
    return out


def _cpu_per_frame(samples: list, stamps: list[float]) -> dict:
    """CPU microseconds per frame of each process between the first and last CPU samples
    taken during the flight (frames counted by their tlog stamps in that window)."""
    inside = [s for s in samples if stamps[0] <= s[0] <= stamps[-1]]
    if len(inside) < 2:
        return {}
    a, b = inside[0], inside[-1]
    n = sum(1 for t in stamps if a[0] < t <= b[0])
    out = {"wall": (b[0] - a[0]) / n * 1e6}
    for i, k in ((1, "bridge"), (2, "companion")):
        user, sys_ = ((b[i][j] - a[i][j]) / n * 1e6 for j in (0, 1))
        out.update({k: user + sys_, f"{k}_user": user, f"{k}_sys": sys_})
    return out


def _frame_clock(tlog: Path) -> tuple[float, float, list[float]]:
    """(simulated s, wall s, the unix stamps of the frames) from the first answered frame
    to the last, by the tlog's receive stamps of each new ATTITUDE."""
    from pymavlink import mavutil

    conn = mavutil.mavlink_connection(str(tlog), dialect="ardupilotmega")
    stamps: dict[int, float] = {}
    while (m := conn.recv_match(type="ATTITUDE")) is not None:
        if m.get_srcSystem() == 1:
            stamps.setdefault(m.time_boot_ms, m._timestamp)
    conn.close()
    ms = sorted(k for k in stamps if k > 0)
    return (ms[-1] - ms[0]) / 1000.0, stamps[ms[-1]] - stamps[ms[0]], [stamps[k] for k in ms]


_CHILD = """
import sys, json
from training.experiments.rollout import EpisodeSpec
from training.experiments.inprocess import fly_inprocess
a = json.loads(sys.argv[1])
r = fly_inprocess(EpisodeSpec(**a))
sys.exit(r["exit_code"])
"""


def fly_inprocess(root: Path, args, out: Path) -> dict:
    """The same flight in one process (``inprocess.fly_inprocess``) from checkout ``root``;
    its rate from its tlog, its CPU from /proc (one process: reported as ``companion``)."""
    out.mkdir(parents=True, exist_ok=True)
    spec = dict(name="flight", out_dir=str(out), pilot=args.pilot, track=args.track,
                aircraft=args.aircraft, seed=args.seed, laps=args.laps,
                bridge_config=args.bridge_config, path="inprocess")  # fmt: skip
    env = dict(os.environ, PYTHONPATH=str(root), PYTHONUNBUFFERED="1")
    t_start = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, json.dumps(spec)], cwd=root, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    cpu = _cpu_samples(proc.pid, proc, args.wall_timeout_s)
    code = proc.wait()
    wall_all = time.monotonic() - t_start
    if code != 0:
        raise RuntimeError(f"in-process flight exited {code}; see {out / 'flight.companion.log'}")
    tlog = out / "flight.tlog"
    sim_s, wall_s, stamps = _frame_clock(tlog)
    cpu_frame = _cpu_per_frame(cpu, stamps)
    for k in ("bridge", "bridge_user", "bridge_sys"):  # one process: counted once
        cpu_frame.pop(k, None)
    return {"root": str(root), "path": "inprocess", "sim_s": sim_s, "flight_wall_s": wall_s,
            "frames": len(stamps) - 1, "sim_s_per_wall_s": sim_s / wall_s,
            "wall_s_with_start_up": wall_all, "cpu_us_per_frame": cpu_frame,
            "summary": json.loads((out / "flight.summary.json").read_text())}  # fmt: skip


# ---------------------------------------------------------------- py-spy budget
def budget(path: Path, frames: int, rate_hz: int, anchor: tuple[tuple[str, ...], str]) -> dict:
    """Busy microseconds per frame under the anchor loop, by callee (two levels)."""
    us = 1e6 / rate_hz / max(1, frames)
    tree: dict = defaultdict(lambda: [0, defaultdict(int)])
    inclusive: dict[str, int] = defaultdict(int)
    busy = outside = 0
    for line in path.read_text().splitlines():
        stack, _, n = line.rpartition(" ")
        frames_ = stack.split(";")
        at = next((i for i in range(len(frames_) - 1, -1, -1) if _is(frames_[i], anchor)), None)
        if at is None:
            outside += int(n)
            continue
        busy += int(n)
        for f in {_short(f) for f in frames_[at + 1 :]}:
            inclusive[f] += int(n)
        kids = [_short(f) for f in frames_[at + 1 : at + 3]] or ["(the loop itself)"]
        node = tree[kids[0]]
        node[0] += int(n)
        node[1][kids[1] if len(kids) > 1 else "(self)"] += int(n)
    pieces = sorted(tree.items(), key=lambda kv: -kv[1][0])
    return {
        "busy_us_per_frame": busy * us,
        "outside_loop_s": outside / rate_hz,
        "pieces": [
            {"name": k, "us": v[0] * us,
             "children": [{"name": c, "us": m * us}
                          for c, m in sorted(v[1].items(), key=lambda x: -x[1])]}
            for k, v in pieces
        ],
        "functions": [{"name": k, "us": v * us}
                      for k, v in sorted(inclusive.items(), key=lambda kv: -kv[1])],
    }  # fmt: skip


def _is(frame: str, anchor: tuple[tuple[str, ...], str]) -> bool:
    name, _, where = frame.partition(" (")
    return name.rpartition(".")[2] in anchor[0] and where.split(":")[0].endswith(anchor[1])


def _short(frame: str) -> str:
    """'send (pymavlink/dialects/v20/ardupilotmega.py:123)' -> 'send (ardupilotmega.py)'."""
    name, _, where = frame.partition(" (")
    return f"{name} ({Path(where.split(':')[0]).name})" if where else name


def print_budget(b: dict, min_us: float, top: int) -> None:
    print(f"    busy {b['busy_us_per_frame']:7.0f} us/frame in the loop")
    for p in b["pieces"]:
        if p["us"] < min_us:
            continue
        print(f"      {p['us']:7.0f}  {p['name']}")
        for c in p["children"]:
            if c["us"] >= min_us:
                print(f"      {'':7s}  {c['us']:7.0f}  {c['name']}")
    print(f"    top {top} functions, inclusive us/frame:")
    for f in b["functions"][:top]:
        print(f"      {f['us']:7.0f}  {f['name']}")


# ---------------------------------------------------------------- main
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--root", type=Path, action="append",
                    help="checkout to fly (repeatable; default this one), e.g. a git worktree "
                         "of the baseline commit")  # fmt: skip
    ap.add_argument("--companion-root", type=Path,
                    help="fly every root's bridge against this checkout's companion (to time "
                         "a bridge change alone)")  # fmt: skip
    ap.add_argument("--pilot", default="expert", help="companion --pilot (expert | bc:PATH.npz)")
    ap.add_argument("--track", default="configs/tracks/task1.yaml")
    ap.add_argument("--laps", type=int, default=3)
    ap.add_argument("--aircraft", default="f16")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--bridge-config", default="configs/bridge/eval.yaml")
    ap.add_argument("--repeat", type=int, default=3,
                    help="raw / flight per root, the roots' order reversed every other repeat")  # fmt: skip
    ap.add_argument("--raw-sim-s", type=float, default=300.0, help="simulated s of raw JSBSim")
    ap.add_argument("--profile", action="store_true", help="one more flight per root under py-spy")
    ap.add_argument("--inprocess", action="store_true",
                    help="also fly each root in one process (where the root has inprocess.py)")  # fmt: skip
    ap.add_argument("--rate-hz", type=int, default=250, help="py-spy samples per second")
    ap.add_argument("--min-us", type=float, default=10.0, help="budget lines shown from here")
    ap.add_argument("--top", type=int, default=20, help="functions listed by inclusive time")
    ap.add_argument("--wall-timeout-s", type=float, default=900.0)
    ap.add_argument("--keep", type=Path, help="keep the flights' tlogs, logs and profiles here")
    ap.add_argument("--json", type=Path, help="also write the results here")
    args = ap.parse_args(argv)
    roots = [r.resolve() for r in (args.root or [REPO])]
    res: dict = {"raw": [], "flights": {str(r): [] for r in roots}, "profiles": {},
                 "inprocess": {}}  # fmt: skip
    inproc = [r for r in roots if args.inprocess
              and (r / "training/experiments/inprocess.py").is_file()]  # fmt: skip
    for r in inproc:
        res["inprocess"][str(r)] = []
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        for i in range(args.repeat):
            res["raw"].append(raw_rate(args.aircraft, args.raw_sim_s))
            order = list(enumerate(roots))
            if i % 2:  # the roots take turns at going first
                order.reverse()
            for j, r in order:
                rec = fly(r, args, work / f"r{j}_{i}")
                res["flights"][str(r)].append(rec)
                print(f"[{i + 1}/{args.repeat}] raw {res['raw'][-1]:6.1f}  {r}: "
                      f"{rec['sim_s_per_wall_s']:6.1f} sim s/s ({rec['frames']} frames)",
                      flush=True)  # fmt: skip
                if r in inproc:
                    rec = fly_inprocess(r, args, work / f"m{j}_{i}")
                    res["inprocess"][str(r)].append(rec)
                    print(f"[{i + 1}/{args.repeat}]             {r} in process: "
                          f"{rec['sim_s_per_wall_s']:6.1f} sim s/s ({rec['frames']} frames)",
                          flush=True)  # fmt: skip
        if args.profile:
            for j, r in enumerate(roots):
                res["profiles"][str(r)] = fly(r, args, work / f"p{j}", profile=True)["budget"]
    raw = res["raw"]
    print(f"\nmachine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"Python {platform.python_version()}; pilot {args.pilot}, {args.laps} laps of "
          f"{args.track}, bridge {args.bridge_config}")  # fmt: skip
    print(f"raw JSBSim ({args.aircraft}, 120 Hz): {_spread(raw)} sim s / wall s")
    for r in roots:
        rates = [f["sim_s_per_wall_s"] for f in res["flights"][str(r)]]
        ratios = [f / w for f, w in zip(rates, raw, strict=True)]
        print(f"flight {r}:")
        if rates:
            print(f"  {_spread(rates)} sim s / wall s; ratio to raw {_spread(ratios, 2)} "
                  f"(target >= 0.5); {_spread([1e5 / x for x in rates], 0)} us per frame")  # fmt: skip
        cpu = [f["cpu_us_per_frame"] for f in res["flights"][str(r)] if f["cpu_us_per_frame"]]
        if cpu:
            print("  CPU per frame (/proc, utime + stime): " + ", ".join(
                f"{k} {_spread([c[k] for c in cpu], 0)} us" for k in (
                    "bridge", "bridge_sys", "companion", "companion_sys", "wall")))  # fmt: skip
        mem = res["inprocess"].get(str(r), [])
        if mem:
            rates_m = [f["sim_s_per_wall_s"] for f in mem]
            print(f"  in process: {_spread(rates_m)} sim s / wall s; ratio to raw "
                  f"{_spread([f / w for f, w in zip(rates_m, raw, strict=True)], 2)}; "
                  f"{_spread([f / m for f, m in zip(rates_m, rates, strict=True)], 2)}x the "
                  f"MAVLink flight of the same repeat; CPU "
                  f"{_spread([f['cpu_us_per_frame'].get('companion', 0) for f in mem], 0)} us "
                  "per frame; d-bar " + ", ".join(
                      f"{f['summary']['d_bar_m']:.3f}" for f in mem) + " m (MAVLink: " + ", ".join(
                      f"{f['summary']['d_bar_m']:.3f}" for f in res["flights"][str(r)]) + " m)")  # fmt: skip
        for k, b in res["profiles"].get(str(r), {}).items():
            print(f"  {k} (py-spy, {args.rate_hz} Hz):")
            print_budget(b, args.min_us, args.top)
    if len(roots) > 1:
        first = roots[0]
        for r in roots[1:]:
            for path, key in (("MAVLink", "flights"), ("in process", "inprocess")):
                a, b = res[key].get(str(first), []), res[key].get(str(r), [])
                if a and b:
                    x = [q["sim_s_per_wall_s"] / p["sim_s_per_wall_s"]
                         for p, q in zip(a, b, strict=True)]  # fmt: skip
                    print(f"{r} against {first}, {path}, same repeat: {_spread(x, 2)}x")
    if args.json:
        args.json.write_text(json.dumps(res, indent=2))
    return 0


def _spread(xs: list[float], nd: int = 1) -> str:
    """'median (min-max)'."""
    s = sorted(xs)
    if not s:
        return "n/a"
    return f"{s[len(s) // 2]:.{nd}f} ({s[0]:.{nd}f}-{s[-1]:.{nd}f})"


if __name__ == "__main__":
    sys.exit(main())
