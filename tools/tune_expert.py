"""Fly the synthetic expert (or a BC policy) in-process on the JSBSim vehicle, fast.

Dev tool (not part of a flight): it imports ``sim_bridge.vehicle`` and the
expert directly and runs lockstep (state -> frame -> act -> 0.1 s step) at
thousands of steps per second. The expert sees exactly what it sees over
MAVLink: each frame is fed through ``flightmath.pipeline.StatePipeline`` from
LOCAL_POSITION_NED- and ATTITUDE-like fields rounded to float32 and whole
milliseconds, as on the wire.

    python tools/tune_expert.py --aircraft f16 --track configs/tracks/task1.yaml --laps 6 --seeds 0 1 2

``--policy MODEL.policy.npz`` flies an exported behaviour-cloned policy the same
way (with ``--jitter``: the evaluation bridge's seeded start perturbation from
configs/bridge/eval.yaml), a quick check of a policy before the over-the-wire
evaluation. The sticks are rounded to whole PWM microseconds, as on the wire.
Use development seeds (100-499), never the evaluation seeds (>= 1000).
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from common.config import load_config  # noqa: E402
from common.trackfile import load_track  # noqa: E402
from companion.pilots.expert import ExpertPilot, load_expert_config  # noqa: E402
from flightmath.metrics import bootstrap_std, mean_passing_distance  # noqa: E402
from flightmath.pipeline import StatePipeline  # noqa: E402
from sim_bridge.aircraft import load_aircraft  # noqa: E402
from sim_bridge.config import BridgeConfig  # noqa: E402
from sim_bridge.jitter import jitter_initial  # noqa: E402
from sim_bridge.vehicle import InitialCondition, Vehicle  # noqa: E402

log = logging.getLogger("tune_expert")
f32 = np.float32


def fly(vehicle, track, pilot, *, seed, n_waypoints, max_sim_s, dt_s=0.1, jitter=None, origin=None):
    """One episode; returns passes, the trajectory and the reason it ended."""
    heading = math.degrees(track.start_heading_rad)
    ic = _ic(vehicle, track, heading)
    if jitter is not None:
        ic = jitter_initial(ic, jitter, seed, origin)
    vehicle.reset(ic)
    pipe = StatePipeline(track)
    pilot.reset(track, rng=np.random.default_rng(seed))
    passes, traj, sticks, reason = [], [], [], "max-sim-s"
    s = vehicle.state()
    for _ in range(int(max_sim_s / dt_s)):
        ms = int(round(s.t_s * 1000))
        e, n, u = (float(f32(v)) for v in s.enu_m)
        ve, vn, vu = (float(f32(v)) for v in s.vel_enu_m_s)
        pipe.on_local_position_ned(ms, n, e, -u, vn, ve, -vu)
        frame = pipe.on_attitude_ms(
            ms,
            *(
                float(f32(v))
                for v in (s.roll_rad, s.pitch_rad, s.yaw_rad, s.p_rad_s, s.q_rad_s, s.r_rad_s)
            ),
        )
        if frame.passed is not None:
            passes.append(frame.passed)
            if len(passes) >= n_waypoints or pipe.sequencer.finished:
                reason = "done"
                break
        act = np.round(np.clip(pilot.act(frame), -1.0, 1.0) * 500.0) / 500.0  # whole PWM us
        traj.append((s.t_s, *s.enu_m, s.roll_rad, s.pitch_rad))
        sticks.append(act)
        s = vehicle.step(act, dt_s)
        if s.crashed:
            reason = f"crashed: {s.crashed}"
            break
        if abs(s.pitch_rad) > math.radians(60) or abs(s.enu_m[2] - track.waypoints_enu[0, 2]) > 600:
            reason = "departed (pitch > 60 deg or altitude off by > 600 m)"
            break
    return passes, np.array(traj), np.array(sticks), reason


def _ic(vehicle, track, heading_deg):
    from dataclasses import replace

    return replace(vehicle.ic, heading_deg=heading_deg, alt_m=float(track.start_enu[2]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--aircraft", default="f16")
    ap.add_argument(
        "--expert", default=None, help="expert practice YAML (default: expert_<aircraft>)"
    )
    ap.add_argument("--track", default="configs/tracks/task1.yaml")
    ap.add_argument("--laps", type=int, default=None)
    ap.add_argument("--waypoints", type=int, default=None)
    ap.add_argument("--seeds", type=int, nargs="+", default=[0])
    ap.add_argument("--max-sim-s", type=float, default=3600.0)
    ap.add_argument("--policy", default=None, help="fly this exported BC policy (.policy.npz)")
    ap.add_argument("--jitter", action="store_true",
                    help="seeded start perturbation of configs/bridge/eval.yaml (as eval)")  # fmt: skip
    ap.add_argument("--plot", default=None, help="PNG of the ground tracks")
    ap.add_argument("--json", default=None, help="write the results here")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")

    track, origin = load_track(args.track)
    n_wp = (
        args.waypoints
        if args.waypoints
        else (args.laps or 1) * track.n_waypoints
        if track.closed
        else track.n_waypoints
    )
    vehicle = Vehicle(
        load_aircraft(args.aircraft),
        InitialCondition(lat_deg=origin.lat_deg, lon_deg=origin.lon_deg),
    )
    if args.policy:
        from companion.policies import BCPolicy

        pilot = BCPolicy(args.policy)
    else:
        pilot = ExpertPilot(load_expert_config(args.expert or args.aircraft))
    jitter = (
        load_config(BridgeConfig, "configs/bridge/eval.yaml").initial_jitter
        if args.jitter
        else None
    )
    results, trajs = [], []
    for seed in args.seeds:
        passes, traj, sticks, reason = fly(
            vehicle, track, pilot, seed=seed, n_waypoints=n_wp, max_sim_s=args.max_sim_s,
            jitter=jitter, origin=origin,
        )  # fmt: skip
        d = np.array([p.min_distance_m for p in passes])
        alt_err = (
            np.abs(traj[:, 3] - track.waypoints_enu[0, 2]) if len(traj) else np.array([np.nan])
        )
        r = {
            "seed": seed,
            "reason": reason,
            "waypoints_passed": len(passes),
            "d_bar_m": mean_passing_distance(d),
            "d_bar_std_m": bootstrap_std(d, rng=np.random.default_rng(seed)),
            "max_pass_m": float(d.max()) if d.size else float("nan"),
            "passes_m": [round(float(x), 1) for x in d],
            "max_alt_err_m": float(alt_err.max()),
            "max_bank_deg": float(np.degrees(np.abs(traj[:, 4]).max()))
            if len(traj)
            else float("nan"),
            "sim_s": float(traj[-1, 0]) if len(traj) else 0.0,
            "stick_abs_mean": np.abs(sticks).mean(axis=0).round(3).tolist() if len(sticks) else [],
            "stick_abs_median": np.median(np.abs(sticks), axis=0).round(3).tolist()
            if len(sticks)
            else [],
            "stick_abs_p90": np.percentile(np.abs(sticks), 90, axis=0).round(3).tolist()
            if len(sticks)
            else [],
            "frac_norm_gt_0.6": float((np.linalg.norm(sticks, axis=1) > 0.6).mean())
            if len(sticks)
            else 0.0,
        }
        log.info(
            "seed %d: %s, %d waypoints, d_bar %.1f m (max %.1f), alt err max %.1f m, bank max %.0f deg, %.0f s",
            seed, reason, len(passes), r["d_bar_m"], r["max_pass_m"], r["max_alt_err_m"], r["max_bank_deg"], r["sim_s"],
        )  # fmt: skip
        log.info("   passes: %s", r["passes_m"])
        log.info("   |stick| median %s, p90 %s, share ||u|| > 0.6: %.3f", r["stick_abs_median"],
                 r["stick_abs_p90"], r["frac_norm_gt_0.6"])  # fmt: skip
        results.append(r)
        trajs.append(traj)
    all_d = np.concatenate([np.array(r["passes_m"]) for r in results])
    summary = {
        "aircraft": args.aircraft,
        "track": track.name,
        "n_waypoints_requested": n_wp,
        "seeds": args.seeds,
        "all_completed": all(r["reason"] == "done" for r in results),
        "d_bar_m_all": mean_passing_distance(all_d),
        "runs": results,
    }
    log.info(
        "ALL: completed %s, d_bar over %d passes = %.1f m",
        summary["all_completed"],
        all_d.size,
        summary["d_bar_m_all"],
    )
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2))
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 7))
        wps = np.vstack([track.start_enu, track.waypoints_enu])
        ax.plot(wps[:, 0] / 1e3, wps[:, 1] / 1e3, "k--o", label="track")
        for seed, tr in zip(args.seeds, trajs, strict=True):
            ax.plot(tr[:, 1] / 1e3, tr[:, 2] / 1e3, lw=0.8, label=f"seed {seed}")
        ax.set_xlabel("east, km")
        ax.set_ylabel("north, km")
        ax.set_aspect("equal")
        ax.legend()
        ax.set_title(f"expert on {args.aircraft}, {track.name}")
        fig.savefig(args.plot, dpi=120)
    return 0 if summary["all_completed"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
