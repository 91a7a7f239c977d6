"""Benchmark: tlogs -> vehicle log -> dataset, the old path against the column cache (issue 18).

On one real tlog (recorded here: the bridge in lockstep and the companion flying the
expert on task 1, ``--record``; or ``--tlog FILE``), in one run, interleaved, best of
``--repeats`` (the machine is shared):

    old     ``decoder="pymavlink"``: mavutil's tlog index + ``MAVLink.decode`` per frame,
            and the StatePipeline, on every read (no cache is read or written)
    first   nothing cached: the column decoder (``common.tlogcols``), writing the
            columns beside the tlog (and, for a dataset, the log's samples)
    cols    the columns cached, the samples not (a dataset with another config)
    cached  everything cached (what a DAgger round reads for its earlier rounds' logs)

for two things: ``read`` (``read_vehicle_log`` alone) and ``dataset`` (``build_dataset``:
the read plus the StatePipeline, labels, resampling and mirroring). Figures are frames
per second (the log's ATTITUDE frames). With ``--baseline-src DIR`` (a source tree with
the reader before issue 18, e.g. ``git archive <commit> training common flightmath
configs | tar -x -C DIR``) that tree's read and dataset are timed too, in a subprocess,
and the ratios are taken against it (else against ``old``).
Target (issue 18): dataset from tlogs >= 5x.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "tests"))

from common import tlogcols  # noqa: E402
from training.config import DatasetConfig  # noqa: E402
from training.dataset import SAMPLES_SUFFIX, build_dataset  # noqa: E402
from training.logread import read_vehicle_log  # noqa: E402

TASK1 = "configs/tracks/task1.yaml"
_TIMER = """
import json, logging, sys, time
logging.disable(logging.CRITICAL)
from training.config import DatasetConfig
from training.dataset import build_dataset
from training.logread import read_vehicle_log
p, n = sys.argv[1], int(sys.argv[2])
out = {"read": [], "dataset": []}
for _ in range(n):
    t = time.perf_counter(); read_vehicle_log(p); out["read"].append(time.perf_counter() - t)
    t = time.perf_counter(); build_dataset([p], DatasetConfig(), progress=False)
    out["dataset"].append(time.perf_counter() - t)
print(json.dumps(out))
"""


def record(out: Path, duration_s: float) -> None:
    """A real flight: the bridge (lockstep) and the companion (expert, ``--record``)."""
    from bridge_fixture import running_bridge

    env = dict(os.environ, PYTHONPATH=str(REPO))
    with running_bridge("--clock", "lockstep", "--mission", TASK1) as (_proc, port):
        r = subprocess.run(
            [sys.executable, "-m", "companion", "--connect", f"udp:127.0.0.1:{port}",
             "--pilot", "expert", "--mission-from-vehicle", "--duration", str(duration_s),
             "--seed", "1", "--record", str(out), "--quiet"],
            cwd=REPO, env=env, capture_output=True, text=True, timeout=60 + 10 * duration_s,
        )  # fmt: skip
    if r.returncode != 0:
        raise SystemExit(f"recording failed ({r.returncode}):\n{r.stderr}")


def measure(tlog: Path, repeats: int, baseline: Path | None) -> dict:
    cache = tlogcols.cache_path(tlog)
    cfg = DatasetConfig()
    times: dict[str, list[float]] = {}

    def timed(name, fn):
        t0 = time.perf_counter()
        fn()
        times.setdefault(name, []).append(time.perf_counter() - t0)

    samples = tlog.with_name(tlog.name + SAMPLES_SUFFIX)

    def dataset():
        build_dataset([tlog], cfg, progress=False)

    for _ in range(repeats):
        timed("read old", lambda: read_vehicle_log(tlog, decoder="pymavlink"))
        cache.unlink(missing_ok=True)
        timed("read first", lambda: read_vehicle_log(tlog))
        timed("read cached", lambda: read_vehicle_log(tlog))
        timed("dataset old",
              lambda: build_dataset([tlog], cfg, progress=False, decoder="pymavlink"))  # fmt: skip
        cache.unlink(missing_ok=True)
        samples.unlink(missing_ok=True)
        timed("dataset first", dataset)
        samples.unlink(missing_ok=True)
        timed("dataset cols", dataset)
        timed("dataset cached", dataset)
    if baseline is not None:
        r = subprocess.run([sys.executable, "-c", _TIMER, str(tlog), str(repeats)],
                           cwd=baseline, env=dict(os.environ, PYTHONPATH=str(baseline)),
                           capture_output=True, text=True, check=True)  # fmt: skip
        for k, v in json.loads(r.stdout).items():
            times[f"{k} baseline"] = v
    return {k: min(v) for k, v in times.items()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__.split("\n\n")[0],
        epilog="Prints a table of frames/s and the ratios, then one JSON line.",
    )
    p.add_argument("--tlog", type=Path, help="a real tlog to read (default: record one here)")
    p.add_argument("--record-s", type=float, default=300.0,
                   help="vehicle seconds to record when no --tlog (default 300)")  # fmt: skip
    p.add_argument("--repeats", type=int, default=5, help="runs of each, best taken (default 5)")
    p.add_argument("--baseline-src", type=Path,
                   help="source tree of an older commit to time beside (see above)")  # fmt: skip
    args = p.parse_args(argv)
    logging.disable(logging.CRITICAL)
    with tempfile.TemporaryDirectory(prefix="bench-logs-") as tmp:
        tlog = Path(tmp) / "flight.tlog"
        if args.tlog is None:
            record(tlog, args.record_s)
        else:
            tlog.write_bytes(args.tlog.read_bytes())  # the cache goes beside the copy
        frames = read_vehicle_log(tlog).counts["ATTITUDE"]
        best = measure(tlog, args.repeats, args.baseline_src)
        size = tlog.stat().st_size
    fps = {k: frames / v for k, v in best.items()}
    print(f"{platform.node()} ({os.cpu_count()} CPUs), python {platform.python_version()}")
    print(f"tlog: {size / 1e6:.2f} MB, {frames} frames; best of {args.repeats}")
    ref = "baseline" if args.baseline_src else "old"
    cols = ["old", *(["baseline"] if args.baseline_src else []), "first", "cols", "cached"]
    print(f"{'frames/s':<9}" + "".join(f"{c:>10}" for c in cols)
          + "".join(f"{c + '/' + ref[:4]:>13}" for c in ("first", "cols", "cached")))  # fmt: skip
    for what in ("read", "dataset"):
        row = [fps.get(f"{what} {c}") for c in cols]
        print(f"{what:<9}" + "".join(f"{v:>10.0f}" if v else f"{'-':>10}" for v in row)
              + "".join(f"{fps[f'{what} {c}'] / fps[f'{what} {ref}']:>12.1f}x"
                        if f"{what} {c}" in fps else f"{'-':>13}" for c in ("first", "cols", "cached")))  # fmt: skip
    print(json.dumps({"frames": frames, "tlog_bytes": size, "seconds": best,
                      "frames_per_s": {k: round(v) for k, v in fps.items()}}))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
