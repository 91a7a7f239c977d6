"""The report's figures (PNG, matplotlib, no display needed).

fig_trajectory_TASK.png   top view of policy and expert flights (paper Fig. 6a/7a/9)
fig_attitude_TASK.png     roll/pitch/yaw and their rates over one lap, passes marked (Fig. 6b/7b)
fig_transfer.png          d-bar, d-bar tau* and train/val loss against epochs, A vs B (Fig. 8)
fig_fdm.png               the two aircraft's responses to the same stick step
study.png                 the reliability study: completion and d-bar per set and task
likeness_RECIPE.png       expert and clone tracks overlaid per task, and their stick histograms
calibration.png           the likeness figures of known pilots (training likeness-calibrate)
curve.png                 a lever's trade-off: completion and likeness figures per setting
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from common.atomic import atomic_write  # noqa: E402
from flightmath.frames import unwrap_yaw  # noqa: E402
from flightmath.tracks import Track  # noqa: E402

from .study_config import task_label  # noqa: E402

POLICY_STYLE = {"color": "tab:blue", "lw": 1.4}
EXPERT_STYLE = {"color": "tab:orange", "lw": 1.2, "ls": "--"}


def _save(fig, path: Path) -> Path:
    try:
        with atomic_write(path) as fh:
            fig.savefig(fh, format="png", dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return path


def _waypoints(ax, track: Track) -> None:
    w = track.waypoints_enu / 1000.0
    ax.plot(w[:, 0], w[:, 1], "kx", ms=9, mew=2, label="waypoints", zorder=5)
    s = track.start_enu / 1000.0
    ax.plot(s[0], s[1], "k*", ms=13, label="start", zorder=5)
    for i, p in enumerate(w):
        ax.annotate(str(i + 1), p[:2], textcoords="offset points", xytext=(6, 6), fontsize=9)


def trajectory_plot(
    path: Path, track: Track, title: str, policy: list[np.ndarray], expert: np.ndarray | None
) -> Path:
    """Top view; ``policy`` is a list of (N, 3) runs (first drawn solid, others faint)."""
    fig, ax = plt.subplots(figsize=(7.5, 7), layout="constrained")
    if expert is not None and len(expert):
        e = expert / 1000.0
        ax.plot(e[:, 0], e[:, 1], label="expert (demonstrations)", **EXPERT_STYLE)
    for i, p in enumerate(policy):
        q = p / 1000.0
        style = dict(POLICY_STYLE, alpha=1.0 if i == 0 else 0.35)
        ax.plot(q[:, 0], q[:, 1], label="policy" if i == 0 else None, **style)
    _waypoints(ax, track)
    ax.set_xlabel("x east [km]")
    ax.set_ylabel("y north [km]")
    ax.set_title(title)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    return _save(fig, path)


def attitude_plot(path: Path, title: str, flights: dict[str, dict]) -> Path:
    """flights: label -> {"t_s", "attitude_rad" (N,3), "euler_rates_rad_s" (N,3), "pass_t_s"}."""
    fig, axes = plt.subplots(3, 2, figsize=(12, 8), sharex=True, layout="constrained")
    names = ["roll", "pitch", "yaw"]
    styles = [POLICY_STYLE, EXPERT_STYLE]
    for (label, f), style in zip(flights.items(), styles, strict=False):
        t = f["t_s"] - f["t_s"][0]
        att = np.degrees(f["attitude_rad"].copy())
        att[:, 2] = np.degrees(unwrap_yaw(f["attitude_rad"][:, 2]))
        rates = np.degrees(f["euler_rates_rad_s"])
        for i in range(3):
            axes[i, 0].plot(t, att[:, i], label=label, **style)
            axes[i, 1].plot(t, rates[:, i], label=label, **style)
        for tp in f.get("pass_t_s", []):
            for ax in axes.ravel():
                ax.axvline(tp - f["t_s"][0], color=style["color"], alpha=0.35, lw=0.8, ls=":")
    for i, n in enumerate(names):
        axes[i, 0].set_ylabel(f"{n} [deg]")
        axes[i, 1].set_ylabel(f"{n} rate [deg/s]")
        for j in range(2):
            axes[i, j].grid(alpha=0.3)
    axes[2, 0].set_xlabel("time in lap [s]")
    axes[2, 1].set_xlabel("time in lap [s]")
    axes[0, 0].legend(fontsize=9, loc="best")
    fig.suptitle(f"{title} (dotted lines: waypoint passes)")
    return _save(fig, path)


def transfer_plot(
    path: Path, curves: dict[str, list[dict]], max_waypoints: int, zero_shot: dict | None = None
) -> Path:
    """Three panels against epochs for policies A and B; hollow markers = not all waypoints;
    d-bar with 95 % bootstrap intervals; ``zero_shot`` (A at epoch 0: the untouched policy) as
    a horizontal line with its band (d-bar: 95 %, d-bar tau*: 1 sigma over runs), the bar
    that retraining has to beat (issue 20)."""
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.8), layout="constrained")
    if zero_shot is not None:
        z = zero_shot["aggregate"]
        for ax, key in ((axes[0], "d_bar_m"), (axes[1], "d_tau_m")):
            y = _f(z.get(key))
            if np.isfinite(y):
                ax.axhline(y, color="tab:green", ls=":", label="zero-shot A (epoch 0)")
                sd = _f(z.get("d_bar_bootstrap_std_m" if key == "d_bar_m" else "d_tau_std_m"))
                if np.isfinite(sd):  # d-bar: its 95 % interval, as transfer.compare_zero_shot
                    half = 1.96 * sd if key == "d_bar_m" else sd
                    ax.axhspan(y - half, y + half, color="tab:green", alpha=0.12)
    colors = {"A": "tab:blue", "B": "tab:red"}
    labels = {"A": "A (fine-tuned from F-16 policy)", "B": "B (random init)"}
    for name, pts in curves.items():
        ep = np.array([p["epoch"] for p in pts])
        d = np.array([_f(p["aggregate"].get("d_bar_m")) for p in pts])
        tau = np.array([_f(p["aggregate"].get("d_tau_m")) for p in pts])
        runs = np.array([p["aggregate"]["runs"] for p in pts])
        wp = np.array([p["aggregate"].get("waypoints_reached", 0) for p in pts])
        full = np.array([p["aggregate"]["completed_runs"] == p["aggregate"]["runs"] for p in pts])
        c = colors.get(name, "k")
        sd = np.array([_f(p["aggregate"].get("d_bar_bootstrap_std_m")) for p in pts])
        axes[0].errorbar(
            ep, d, yerr=1.96 * np.nan_to_num(sd), fmt="none", ecolor=c, alpha=0.6, capsize=2
        )  # 95 % bootstrap intervals over each point's passes
        for ax, y in ((axes[0], d), (axes[1], tau)):
            ax.plot(ep, y, "-", color=c, label=labels.get(name, name))
            ax.plot(ep[full], y[full], "o", color=c)
            ax.plot(ep[~full], y[~full], "o", mfc="white", color=c)
        tl = np.array([_f(p.get("train_loss")) for p in pts])
        vl = np.array([_f(p.get("val_loss")) for p in pts])
        axes[2].plot(ep, tl, "-o", color=c, ms=4, label=f"{name} train")
        axes[2].plot(ep, vl, "--s", color=c, ms=4, label=f"{name} validation")
        for e, y, w, r in zip(ep, d, wp, runs, strict=True):
            if np.isfinite(y):
                axes[0].annotate(
                    f"{w}/{r * max_waypoints}",
                    (e, y),
                    fontsize=7,
                    xytext=(3, 4),
                    textcoords="offset points",
                )
    axes[0].set_ylabel("d-bar, mean min passing distance [m]")
    axes[1].set_ylabel("d-bar tau*, deviation from expert [m]")
    for ax in axes[:2]:
        ys = np.concatenate([line.get_ydata() for line in ax.get_lines()]).astype(float)
        ys = ys[np.isfinite(ys) & (ys > 0)]
        if ys.size and ys.max() / ys.min() > 20:  # failed runs pass waypoints kilometres away
            ax.set_yscale("log")
    axes[2].set_ylabel("MAE loss [stick units]")
    for ax in axes:
        ax.set_xlabel("epoch")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[2].legend(fontsize=8)
    fig.suptitle(
        "Transfer to the second FDM (filled marker: every run completed without departing; "
        "labels: waypoints reached within 1 km / attempted)"
    )
    return _save(fig, path)


def fdm_plot(path: Path, fdm: dict[str, dict]) -> Path:
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    for ac, r in fdm.items():
        s = r["series"]
        axes[0].plot(s["t_s"], s["roll_rate_deg_s"], label=ac)
        axes[1].plot(s["pitch_t_s"], s["load_factor_g"], label=ac)
        for ax in axes:
            ax.axvline(s["step_start_s"], color="gray", ls=":", lw=0.8)
    some = next(iter(fdm.values()))
    axes[0].set_title(f"aileron step {some['aileron_step']:+.1f}")
    axes[1].set_title(f"elevator step {some['elevator_step']:+.1f}")
    axes[0].set_ylabel("roll rate p [deg/s]")
    axes[1].set_ylabel("load factor n [g]")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.grid(alpha=0.3)
        ax.legend()
    return _save(fig, path)


#: The paper's d-bar per task (SPEC.md section 6), drawn for comparison.
PAPER_D_BAR_M = {"task1": 152.49, "task2": 129.21, "task3": 215.85}


def study_plot(path: Path, result: dict, flights: list[dict]) -> Path:
    """Top: share of runs completed per demonstration set; bottom: each run's d-bar
    (filled: completed, hollow: not), per set, one colour per recipe, for each task."""
    tasks = [t["task"] for t in result["tasks"]]
    recipes = list(result["recipes"])
    sets = result["sets"]
    fig, axes = plt.subplots(2, len(tasks), figsize=(5.2 * len(tasks), 7.5), squeeze=False,
                             layout="constrained", sharex=True)  # fmt: skip
    width = 0.8 / max(1, len(recipes))
    cmap = plt.get_cmap("tab10")
    for c, task in enumerate(tasks):
        top, bottom = axes[0, c], axes[1, c]
        for r, name in enumerate(recipes):
            per_set = result["recipes"][name]["tasks"][task]["per_set"]
            x = np.arange(sets) + (r - (len(recipes) - 1) / 2) * width
            frac = [ps["completed"] / ps["runs"] if ps["runs"] else 0.0 for ps in per_set]
            top.bar(x, frac, width=width * 0.9, color=cmap(r), label=name)
            for j in range(sets):
                mine = [
                    f
                    for f in flights
                    if f["recipe"] == name and f["task"] == task and f["set"] == j
                ]
                d = np.array([_f(f["d_bar_m"]) for f in mine])
                done = np.array([bool(f["completed"]) for f in mine], dtype=bool)
                jit = x[j] + np.linspace(-0.3, 0.3, max(1, len(mine))) * width
                ok = np.isfinite(d) & (d > 0)
                bottom.plot(jit[ok & done], d[ok & done], "o", color=cmap(r), ms=5)
                bottom.plot(jit[ok & ~done], d[ok & ~done], "o", mfc="white", color=cmap(r), ms=5)
        if task in PAPER_D_BAR_M:
            bottom.axhline(PAPER_D_BAR_M[task], color="k", ls="--", lw=0.8, label="paper")
        top.set_ylim(0, 1.05)
        top.set_title(task_label(result["tasks"][c]))
        top.set_ylabel("runs completed (share)")
        bottom.set_ylabel("d-bar per run [m]")
        ys = np.concatenate(
            [np.asarray(line.get_ydata(), float) for line in bottom.get_lines()] or [np.zeros(0)]
        )
        ys = ys[np.isfinite(ys) & (ys > 0)]
        if ys.size and ys.max() / ys.min() > 20:
            bottom.set_yscale("log")
        bottom.set_xlabel("demonstration set")
        bottom.set_xticks(np.arange(sets))
        for ax in (top, bottom):
            ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=8)
    axes[1, 0].legend(fontsize=8)
    fig.suptitle(
        f"Reliability over {sets} demonstration sets x {result['runs_per_task']} seeds "
        f"({result['seed_range']} seeds); hollow: run not completed"
    )
    return _save(fig, path)


def likeness_plot(path: Path, recipe: str, per_task: dict[str, tuple]) -> Path:
    """Per task (columns): top view of the expert's and the clone's flights overlaid, and
    histograms of their aileron and elevator sticks. ``per_task``: task -> (track, clone
    reads, expert reads), each read a dict with ``pos`` (N, 3) m and ``u`` (N, 3)."""
    tasks = list(per_task)
    fig, axes = plt.subplots(3, len(tasks), figsize=(5.2 * len(tasks), 12), squeeze=False,
                             layout="constrained")  # fmt: skip
    bins = np.linspace(-1, 1, 41)
    for c, task in enumerate(tasks):
        track, clone, expert = per_task[task]
        ax = axes[0, c]
        for i, r in enumerate(expert):
            q = r["pos"] / 1000.0
            ax.plot(q[:, 0], q[:, 1], label="expert" if i == 0 else None, **EXPERT_STYLE)
        for i, r in enumerate(clone):
            q = r["pos"] / 1000.0
            ax.plot(q[:, 0], q[:, 1], label=recipe if i == 0 else None,
                    **dict(POLICY_STYLE, lw=0.9, alpha=0.6))  # fmt: skip
        _waypoints(ax, track)
        ax.set_title(f"{task}: {len(clone)} clone, {len(expert)} expert flights (completed)")
        ax.set_xlabel("x east [km]")
        ax.set_ylabel("y north [km]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        for row, (axis, name) in enumerate(((0, "aileron"), (1, "elevator")), start=1):
            ax = axes[row, c]
            for reads, label, style in (
                (expert, "expert", EXPERT_STYLE),
                (clone, recipe, POLICY_STYLE),
            ):
                if reads:
                    u = np.concatenate([r["u"][:, axis] for r in reads])
                    ax.hist(u, bins=bins, density=True, histtype="step", label=label,
                            color=style["color"], lw=1.4)  # fmt: skip
            ax.set_xlabel(f"{name} stick [-1, 1]")
            ax.set_ylabel("density")
            ax.set_yscale("log")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.suptitle(f"Flies like its pilot? {recipe} against the expert on the same flights")
    return _save(fig, path)


def calibration_plot(path: Path, result: dict, tasks: list[str]) -> Path:
    """``likeness-calibrate``: per variant, the discriminator's AUC (pooled, with its 95 %
    interval, and per task) and the like-for-like d-bar tau* ratio per task."""
    names = list(result["variants"])
    y = np.arange(len(names))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 0.55 * len(names) + 2), sharey=True,
                                 layout="constrained")  # fmt: skip
    for i, n in enumerate(names):
        r = result["variants"][n]
        lo, hi = r["all_tasks"]["auc_ci95"]
        a1.errorbar(_f(r["all_tasks"]["auc"]), i, xerr=[[_f(r["all_tasks"]["auc"]) - _f(lo)],
                    [_f(hi) - _f(r["all_tasks"]["auc"])]], fmt="o", color="k",
                    label="pooled (95 % CI)" if i == 0 else None)  # fmt: skip
        for j, t in enumerate(tasks):
            a1.plot(_f(r["tasks"][t]["discriminator"]["auc"]), i + 0.15 * (j - 1), "x",
                    color=f"C{j}", label=t if i == 0 else None)  # fmt: skip
            a2.plot(_f(r["tasks"][t]["d_tau_ratio"]), i + 0.15 * (j - 1), "o", color=f"C{j}",
                    label=t if i == 0 else None)  # fmt: skip
    a1.axvline(0.5, color="grey", lw=0.8)
    a1.axvline(0.65, color="tab:red", lw=0.8, ls="--", label="issue 19's goal (0.65)")
    a1.set_xlabel("discriminator AUC, variant against the reference expert")
    a1.set_xlim(0.3, 1.02)
    a2.axvline(1.0, color="grey", lw=0.8)
    a2.set_xlabel("d-bar tau* ratio (like for like)")
    a1.set_yticks(y, names)
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(f"The likeness figures on known pilots ({result['seed_range']} seeds)")
    return _save(fig, path)


def curve_plot(path: Path, curve: dict) -> Path:
    """``likeness-curve``: per task, completion, the d-bar ratio, the d-bar tau* ratio and the
    discriminator's AUC (pooled with its 95 % interval) against the lever's setting, with
    issue 19's goals drawn in."""
    pts, tasks = curve["points"], curve["tasks"]
    x = [p["setting"] for p in pts] if curve["numeric"] else list(range(len(pts)))
    fig, axes = plt.subplots(1, 4, figsize=(16, 3.8), layout="constrained")
    panels = [("completion", "completion", [curve["goals"]["completion"]]),
              ("d_bar_ratio", "d-bar ratio (clone / expert)", curve["goals"]["d_bar_ratio"]),
              ("d_tau_ratio", "d-bar tau* ratio (like for like)", [curve["goals"]["d_tau_ratio"]]),
              ("auc", "discriminator AUC", [curve["goals"]["auc"]])]  # fmt: skip
    for ax, (key, label, goals) in zip(axes, panels, strict=True):
        for j, t in enumerate(tasks):
            ax.plot(x, [_f(p["tasks"][t][key]) for p in pts], "o-", color=f"C{j}", label=t)
        if key == "auc":
            y = np.array([_f(p["auc_pooled"]) for p in pts])
            ci = np.array([[_f(v) for v in p["auc_pooled_ci95"]] for p in pts])
            ax.errorbar(x, y, yerr=[y - ci[:, 0], ci[:, 1] - y], fmt="s-", color="k",
                        label="pooled (95 % CI)")  # fmt: skip
            ax.axhline(0.5, color="grey", lw=0.8)
        if key == "completion":
            ax.set_ylim(-0.02, 1.05)
        for g in goals:
            ax.axhline(g, color="tab:red", lw=0.8, ls="--")
        ax.set_title(label, fontsize=10)
        ax.set_xlabel(curve["lever"])
        if not curve["numeric"]:
            ax.set_xticks(x, [str(p["setting"]) for p in pts], rotation=20)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[3].legend(fontsize=8)
    fig.suptitle(
        f"Trade-off: {curve['lever']} ({curve['seed_range']} seeds; red: issue 19's goals)"
    )
    return _save(fig, path)


def task_title(t: dict) -> str:
    return (
        f"{t['task']}, {t['laps']} laps"
        if t.get("laps")
        else f"{t['task']}, {t['waypoints']} waypoints"
    )


def _f(v) -> float:
    return float("nan") if v is None else float(v)
