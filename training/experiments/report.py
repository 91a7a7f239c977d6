"""REPORT.md for a demo run: every figure beside the paper's, from the run's own files.

Nothing here is typed in except the paper's numbers (SPEC.md section 6-7),
which are labelled as the paper's. Every other number is read from the
stage outputs in the run folder (demos.json, dataset.npz, eval.json,
transfer.json, timings.json); the report names the command that made them.
"""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path

import numpy as np

from common.atomic import atomic_write
from common.jsonio import read_json

from . import fidelity, scoring
from .report_figures import make_figures, transfer_targets
from .study_config import task_label

#: The paper's figures (SPEC.md section 6), for comparison only.
PAPER = {
    "expert_d_bar_m": 43.95,
    "expert_loo_mean_m": 220.09,
    "expert_loo_range_m": (149.75, 376.90),
    "task1": {"d_bar_m": 152.49, "std_m": 8.84, "d_tau_m": 414.53, "laps": 9},
    "task2": {"d_bar_m": 129.21, "std_m": 4.65, "d_tau_m": 220.17, "laps": 9},
    "task3": {"d_bar_m": 215.85, "std_m": 15.72, "attempts": 3, "completed": 3},
    "raw_samples": 13644,
    "after_resample": 9506,
}


def _fmt(v, nd: int = 1) -> str:
    return "n/a" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.{nd}f}"


def _pm(agg: dict) -> str:
    return f"{_fmt(agg.get('d_bar_m'))} ± {_fmt(agg.get('d_bar_bootstrap_std_m'))} m"


def _task_row(task: str, res: dict | None) -> str:
    pp = PAPER[task]
    if res is None:
        return f"| {task} d̄ | not run | |"
    a = res["aggregate"]
    reached = scoring.count_reached([d for r in res["runs"] for d in r["passing_distances_m"]])
    laps = res["config"].get("laps")
    length = f"{laps} laps" if laps else f"{res['config'].get('waypoints')} waypoints"
    ours = f"{_pm(a)} / {_fmt(a.get('d_tau_m'))} m" if task != "task3" else _pm(a)
    paper = (
        f"{pp['d_bar_m']} ± {pp['std_m']} m / {pp['d_tau_m']} m, {pp['laps']} laps"
        if task != "task3"
        else f"{pp['d_bar_m']} ± {pp['std_m']} m, {pp['attempts']} attempts, all completed"
    )
    return (
        f"| {task} d̄{' / d̄τ*' if task != 'task3' else ''} | {paper} | {ours}; "
        f"{a['completed_runs']}/{a['runs']} runs of {length} completed, {a['waypoints_passed']} waypoints "
        f"passed, {reached} within {scoring.REACHED_M:.0f} m |"
    )


def write_report(rd, cfg) -> Path:
    ev = read_json(rd.eval / "eval.json")
    tr = (
        read_json(rd.transfer / "transfer.json")
        if (rd.transfer / "transfer.json").exists()
        else None
    )
    with np.load(rd.dataset, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
    timings = read_json(rd.timings) if rd.timings.exists() else {}
    figs = make_figures(rd, ev, tr)
    ex = ev["expert"]
    c = meta["counts"]
    L: list[str] = []
    L += ["# bcpilot reproduction of *Fighter Pilot Behavior Cloning*", ""]
    L += [f"Run folder `{rd.root}`, written {time.strftime('%Y-%m-%d %H:%M:%S %Z')} on "
          f"{platform.node()} ({platform.machine()}, {platform.python_implementation()} {platform.python_version()}).", ""]  # fmt: skip
    L += _lead(rd)
    L += ["## How to reproduce", "",
          f"```sh\nmake demo            # or: python -m training demo --run-dir {rd.root}\n"
          f"python -m training demo --run-dir {rd.root} --stages report   # this report alone\n```", "",
          "Configuration: `demo_config.json` in this folder; every flight's tlog, companion summary and process logs "
          "are under `01_demos/`, `04_eval/`, `05_transfer/` and `06_study/`. Evaluation seeds start at "
          f"{cfg.eval_seed} and are never used for demonstrations or tuning.", ""]  # fmt: skip
    L += _study_section(rd)
    L += _ablation_section(cfg)
    L += _baselines_section(cfg)
    L += ["## Results beside the paper (one demonstration set)", "",
          "The rows below are one demonstration set (demo seeds "
          f"{cfg.demo_seed}+) and its one policy, as in the paper; the study above is the "
          "reliable figure. Our numbers come from this run only. The paper's aircraft, speed and pilots differ "
          "(see *Departures*), so agreement in kind, not in metres, is what can be expected.", "",
          "| quantity | paper | this run |", "|---|---|---|",
          f"| expert d̄ (task 1) | {PAPER['expert_d_bar_m']} m | {_fmt(ex['d_bar_m'])} ± {_fmt(ex['d_bar_bootstrap_std_m'])} m over {ex['waypoints_passed']} waypoints |",
          f"| expert lap-vs-laps d̄τ* | {PAPER['expert_loo_mean_m']} m mean ({PAPER['expert_loo_range_m'][0]}–{PAPER['expert_loo_range_m'][1]}) | "
          f"{_fmt(ex['lap_vs_laps_mean_m'])} m mean ({_fmt(ex['lap_vs_laps_min_m'])}–{_fmt(ex['lap_vs_laps_max_m'])}), {ex['laps']} laps |"]  # fmt: skip
    for task in ("task1", "task2", "task3"):
        L.append(_task_row(task, ev["tasks"].get(task)))
    L += ["", "± is the bootstrap 1σ of the mean over all passes of all runs (eq. 12); d̄τ* (eq. 13) is against the "
          "expert demonstrations (task 2: mirrored about the y-axis; task 3 has none).", ""]  # fmt: skip
    L += ["## Dataset", "", "| step | paper | this run |", "|---|---|---|",
          f"| raw samples (6 laps, 10 Hz) | {PAPER['raw_samples']} | {c['raw_samples']} |",
          f"| after resampling (‖u‖ > 0.6 kept, 50 % of the rest) | — | {c['after_resample']} |",
          f"| after mirroring (training rows) | {PAPER['after_resample']} (the paper's N) | {c['after_mirror']} |", "",
          "The paper reports N = 9,506 after preprocessing without saying whether that count includes the mirrored "
          "twins; both of our counts are shown.", ""]  # fmt: skip
    L += ["## Per-task runs", ""]
    for task, res in ev["tasks"].items():
        a = res["aggregate"]
        L += [
            f"### {task}",
            "",
            "| run | seed | waypoints | laps | d̄ m | d̄τ* m | altitude m | result |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in res["runs"]:
            L.append(f"| {r['name']} | {r['seed']} | {r['waypoints_passed']} | {r['laps']} | {_fmt(r['d_bar_m'])} | "
                     f"{_fmt(r.get('d_tau_m'))} | {_fmt(r.get('alt_min_m'), 0)}–{_fmt(r.get('alt_max_m'), 0)} | "
                     f"{r['exit_reason'] if r['completed'] else 'FAILED: ' + r.get('failure', r['exit_reason'])} |")  # fmt: skip
        L += [
            "",
            f"Per-run d̄: {_fmt(a['d_bar_per_run_mean_m'])} ± {_fmt(a['d_bar_per_run_std_m'])} m (mean ± std over runs).",
            "",
        ]
        if a["failures"]:
            L += [
                f"**{len(a['failures'])} run(s) did not complete** — this is a result, see the reasons above.",
                "",
            ]
    if tr:
        for t in transfer_targets(rd, tr).values():
            L += _transfer_section(t)
    L += ["## Figures", ""] + [
        f"![{cap}](figures/{name})\n\n*{cap}* (`figures/{name}`)\n" for name, cap in figs
    ]
    L += _departures()
    if timings:
        L += ["## Stage timings (wall clock, this machine)", "", "| stage | s |", "|---|---|"]
        L += [f"| {k} | {v:.1f} |" for k, v in timings.items()] + [""]
    with atomic_write(rd.report, "w") as fh:
        fh.write("\n".join(L) + "\n")
    return rd.report


def _demo_budget(res: dict) -> str:
    d = res.get("demo") or {}
    if not d:
        return "expert demonstrations"
    return (f"{d['flights']} x {d['laps_per_flight']} expert laps of {d['task']} each by default; "
            "a recipe may change that")  # fmt: skip


def _paper(task: str) -> str:
    p = PAPER[task]
    tail = (
        f"{p['laps']} laps"
        if "laps" in p
        else f"{p['completed']} of {p['attempts']} attempts completed"
    )
    return f"{p['d_bar_m']} ± {p['std_m']} m, {tail}"


def _study_section(rd) -> list[str]:
    """The headline: the reliability study's table beside the paper's figures."""
    path = rd.study / "study.json"
    if not path.is_file():
        return []
    from .study import markdown_table

    res = read_json(path)
    cmd = res.get("command") or "python -m training study"
    L = ["## Reliability over demonstration sets (the headline)", "",
         f"{res['sets']} independent demonstration sets ({_demo_budget(res)}) x "
         f"{res['runs_per_task']} evaluation seeds per task, **{res['seed_range']} seeds**; every "
         f"recipe is the documented record -> dataset -> train commands. Intervals: {res['interval_method']}. "
         f"Per-set tables and the figure: `{rd.study.name}/STUDY.md`, `{rd.study.name}/study.png`. "
         f"Repeat: `{cmd}`.", "",
         *markdown_table(res), "",
         f"The paper (one human dataset, one policy): task 1 {_paper('task1')}, task 2 "
         f"{_paper('task2')}, task 3 {_paper('task3')}.", "",
         f"![study]({rd.study.name}/study.png)", ""]  # fmt: skip
    lk = fidelity.markdown(
        res.get("likeness") or {}, {t["task"]: task_label(t) for t in res["tasks"]}
    )
    return L + [line.replace("](likeness_", f"]({rd.study.name}/likeness_") for line in lk]


def _lead(rd) -> list[str]:
    """The report's first lines: the default recipe's completion and likeness figures."""
    path = rd.study / "study.json"
    return fidelity.headline(read_json(path)) if path.is_file() else []


def _ablation_section(cfg) -> list[str]:
    """The ablation's rows (dev seeds), merged from the configured study folders."""
    from .study import markdown_table

    merged: dict = {}
    sources, absent = [], []
    for d in cfg.ablation_studies:
        p = Path(d) / "study.json"
        if not p.is_file():
            absent.append(d)
            continue
        res = read_json(p)
        sources.append(f"`{res.get('command') or 'python -m training study'}` ({d})")
        if not merged:
            merged = {**res, "recipes": {}}
        for name, row in res["recipes"].items():
            merged["recipes"].setdefault(name, row)
    gone = ([f"Not on this machine (so not in the table): {', '.join(f'`{d}`' for d in absent)}; "
             "their rows, and the commands that make them, are in docs/training.md, \"The ablation "
             "(dev seeds)\"."] if absent else [])  # fmt: skip
    if not merged:
        return ["## Ablation: one lever at a time (dev seeds)", "", *gone, ""] if gone else []
    return ["## Ablation: one lever at a time (dev seeds)", "", *gone, *([""] if gone else []),
            f"{merged['sets']} demonstration sets x {merged['runs_per_task']} seeds per task on the "
            "**dev** seeds (the seeds every choice was tuned on; the headline above uses the report "
            "seeds). Rows: docs/training.md, \"The bcpilot recipe\". From: " + "; ".join(sources) + ".", "",
            *markdown_table(merged), ""]  # fmt: skip


def _baselines_section(cfg) -> list[str]:
    """The imitation library's rows beside ours (``python -m baselines.compare``), if run."""
    path = Path(cfg.baselines) if cfg.baselines else None
    if path is None or not path.is_file():
        return []
    res = read_json(path)
    return ["## Baselines: the imitation library (one demonstration set)", "",
            f"HumanCompatibleAI's `imitation` (BC, DAgger with our expert) beside bcpilot's BC and "
            f"DAgger on one demonstration set ({res['demonstrations']}), evaluation seeds "
            f"{res['eval_seeds']}, flown by the companion; {res['date']}, {res['machine']}. "
            f"Not the K x N study. Repeat: `{res['command']}` (docs/training.md).", "",
            *res["table"], ""]  # fmt: skip


def _transfer_section(tr: dict) -> list[str]:
    fdm = tr["fdm_comparison"]
    L = [f"## Transfer to a second FDM: {tr.get('aircraft', 'the target')} (paper section VI)", "",
         "Same stick step on both aircraft (lockstep bridge, from the trimmed initial condition):", "",
         "| aircraft | peak roll rate after aileron step | roll after hold | peak load factor after elevator step |", "|---|---|---|---|"]  # fmt: skip
    for ac, r in fdm.items():
        L.append(f"| {ac} | {r['peak_roll_rate_deg_s']:.1f} deg/s (δa = {r['aileron_step']}) | {r['roll_after_hold_deg']:.1f} deg after {r['hold_s']} s | "
                 f"{r['peak_load_factor_g']:.2f} g (δe = {r['elevator_step']}) |")  # fmt: skip
    e = tr["expert"]["aggregate"]
    L += ["", f"Expert on the second FDM (its own practised gains): d̄ = {_pm(e)}, {e['completed_runs']}/{e['runs']} flights completed.", "",
          f"Each point: {tr['config']['runs']} seeded runs of at most {tr['max_waypoints']} waypoints.", "",
          f"A waypoint counts as reached when passed within {scoring.REACHED_M:.0f} m; a waypoint passed "
          "only by crossing its finish line farther away is a miss (the sequencer: docs/ARCHITECTURE.md).", "",
          "| policy | epoch | waypoints reached / passed / attempted | runs completed | d̄ m | d̄τ* m | train loss | val loss |", "|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for name in ("A", "B"):
        for p in tr["curves"][name]:
            a = p["aggregate"]
            reached = scoring.count_reached(
                [d for r in p["runs"] for d in r["passing_distances_m"]]
            )
            L.append(f"| {name} | {p['epoch']} | {reached} / {a['waypoints_passed']} / {a['runs'] * tr['max_waypoints']} | {a['completed_runs']}/{a['runs']} | "
                     f"{_pm(a)} | {_fmt(a.get('d_tau_m'))} | {_fmt(p.get('train_loss'), 4)} | {_fmt(p.get('val_loss'), 4)} |")  # fmt: skip
    cmp = tr.get("comparison")
    if cmp:
        L += ["", f"A's d̄ is lower than B's at {cmp['a_better_points']} of {cmp['points']} epochs "
              f"({', '.join(map(str, cmp['a_better_d_bar_at'])) or 'none'}); waypoints reached within "
              f"{scoring.REACHED_M:.0f} m over those epochs: A {cmp['waypoints_reached']['A']}, "
              f"B {cmp['waypoints_reached']['B']}. d̄ ± is the bootstrap 1σ over a point's passes."]  # fmt: skip
    zero, last = tr["curves"]["A"][0], tr["curves"]["A"][-1]
    L += ["", f"Zero-shot (A at epoch 0, the F-16 policy untouched): d̄ = {_pm(zero['aggregate'])}; "
          f"A at epoch {last['epoch']}: d̄ = {_pm(last['aggregate'])}. Retraining helps where A "
          "stays below the zero-shot line (issue 20)."]  # fmt: skip
    zs = tr.get("against_zero_shot")
    if zs and zs.get("points"):
        z0 = zs["zero_shot"]
        L += ["", f"Against zero-shot, on {zs['z']:g}-sigma bootstrap intervals of d̄ (zero-shot "
              f"{z0['low_m']:.1f}-{z0['high_m']:.1f} m): A is better at "
              f"{len(zs['better_at'])} of {len(zs['points'])} epochs "
              f"({', '.join(map(str, zs['better_at'])) or 'none'}), worse at "
              f"{', '.join(map(str, zs['worse_at'])) or 'none'}, and at its last epoch "
              f"**{zs['last_epoch_verdict']}** (issue 20's goals: never worse; better at the end). "
              f"Runs completed: zero-shot {z0.get('completed_runs')}/{z0.get('runs')}, A at the "
              f"flown epochs {sum(q.get('completed_runs') or 0 for q in zs['points'])}/"
              f"{sum(q.get('runs') or 0 for q in zs['points'])}."]  # fmt: skip
    ft = tr.get("final_tasks")
    if ft:
        L += ["", "The kept final policy on the target's evaluation tasks (issue 20: completion like the F-16's):", "",
              "| task | runs completed | waypoints reached / passed | d̄ m | failures |", "|---|---|---|---|---|"]  # fmt: skip
        for task, v in ft.items():
            a = v["aggregate"]
            fails = ", ".join(f"{f['name']}: {f['reason']}" for f in a.get("failures", [])) or "-"
            L.append(f"| {task} | {a['completed_runs']}/{a['runs']} | {a['waypoints_reached']} / {a['waypoints_passed']} | "
                     f"{_pm(a)} | {fails} |")  # fmt: skip
        done = sum(v["aggregate"]["completed_runs"] for v in ft.values())
        n = sum(v["aggregate"]["runs"] for v in ft.values())
        L += ["", f"In all: {done}/{n} runs completed ({100.0 * done / n:.0f} %)."]
    sel = tr.get("selection")
    if sel:
        L += ["", f"Closed-loop selection against zero-shot ({len(sel['seeds'])} flights each, seeds "
              f"{sel['seeds'][0]}+): kept **{sel['kept']}** (`{tr.get('final_policy', '')}`)."]  # fmt: skip
    rec = tr.get("recipe") or {}
    if rec.get("name"):
        L += ["", f"Recipe `{rec['name']}`: A fine-tunes `{rec['base_policy']}` ({rec['base_aircraft']}); "
              f"the second FDM's demonstrations use `{rec['demo_bridge_config']}`, `{rec['preprocess_config']}`; "
              f"A and B train with `{rec['train_config']}`."]  # fmt: skip
    L += ["", "The paper: A was better at every point but epochs 90 and 100; B failed to finish at epochs 5, 60 and 100; "
          "un-tuned A finished 33 of 45 waypoints; lower loss did not mean better flight.", ""]  # fmt: skip
    return L


def _departures() -> list[str]:
    return [
        "## Departures from the paper", "",
        "- **FDM.** JSBSim's `f16` instead of the VBS3 Jas 39 Gripen (not available); the transfer target is JSBSim's `f15`.",
        "- **Speed.** About 500 KCAS at 5000 ft (Mach ≈ 0.8) instead of Mach 1.3: JSBSim's F-16 oscillates above ~550 KCAS (JSBSim issue 674).",
        "- **Pilot.** Demonstrations come from a synthetic human-like pilot (reaction delay, stick noise, roll-pull-roll-out, "
        "overshoot), not from people. Human demonstrations can be recorded through any MAVLink ground station (README).",
        "- **Clock.** Lockstep simulation, many seeded runs per figure instead of a few real-time runs; runs differ by "
        "initial-condition jitter (and sensor noise when enabled), the paper's only source of run-to-run variation being the human/real-time loop.",
        "- **Transport.** Sticks travel as RC_CHANNELS_OVERRIDE PWM (1 µs resolution) over MAVLink, and labels are the "
        "sticks the vehicle reported in RC_CHANNELS, as they would be on a real ArduPlane.",
        "- **Open choices.** Inputs standardised with the training split's statistics; outputs clipped to [-1, 1] at inference "
        "(both recorded in every checkpoint).", "",
    ]  # fmt: skip


def print_summary(rd) -> None:
    study = rd.study / "study.json"
    if study.is_file():
        from .study import markdown_table

        print("\nreliability study (" + str(study) + ")")
        print("\n".join(markdown_table(read_json(study))))
    ev = read_json(rd.eval / "eval.json")
    ex = ev["expert"]
    print("\nsummary (this run vs the paper)")
    print(
        f"  expert d_bar task1   {_fmt(ex['d_bar_m']):>8} m   (paper {PAPER['expert_d_bar_m']} m)"
    )
    print(
        f"  expert lap-vs-laps   {_fmt(ex['lap_vs_laps_mean_m']):>8} m   (paper {PAPER['expert_loo_mean_m']} m)"
    )
    for task, res in ev["tasks"].items():
        a = res["aggregate"]
        print(f"  policy {task} d_bar   {_fmt(a['d_bar_m']):>8} m +- {_fmt(a['d_bar_bootstrap_std_m'])}"
              f"  d_tau* {_fmt(a.get('d_tau_m')):>7} m  {a['completed_runs']}/{a['runs']} runs completed"
              f"   (paper {PAPER[task]['d_bar_m']} m)")  # fmt: skip
