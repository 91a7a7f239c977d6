"""The study's pieces that need no flights: seed ranges, statistics, failure classes, tables."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from common.errors import ConfigError
from training.experiments.stats import bootstrap_mean_interval, iqm, wilson_interval
from training.experiments.study import markdown_table, repeat_command
from training.experiments.study_config import Recipe, StudyConfig, load_study_config
from training.experiments.study_summary import failure_kind, summarise_task


def test_shipped_configs_load_and_keep_dev_and_report_apart():
    for name in ("default", "quick", "ablation"):
        cfg = load_study_config(f"configs/study/{name}.yaml")
        assert cfg.seeds.dev != cfg.seeds.report
    assert load_study_config("configs/study/default.yaml").seed_range == "report"
    assert load_study_config("configs/study/ablation.yaml").seed_range == "dev"


def test_every_shipped_study_config_loads_and_flies_the_seeds_its_name_says():
    configs = sorted(Path("configs/study").glob("*.yaml"))
    assert len(configs) > 3
    for path in configs:
        cfg = load_study_config(path)
        assert cfg.seeds.dev != cfg.seeds.report, path
        if path.stem.endswith("_dev"):
            assert cfg.seed_range == "dev", path
        if path.stem.endswith("_report"):
            assert cfg.seed_range == "report", path


def test_overlapping_seed_ranges_are_refused():
    with pytest.raises(ConfigError, match="overlap"):
        load_study_config("configs/study/default.yaml",
                          {"seeds": {"report": {"demo": 10000, "train": 0, "eval": 50000}}})  # fmt: skip


def test_seed_layout_of_sets():
    cfg = StudyConfig(sets=3, runs_per_task=2)
    assert [cfg.demo_seed0(j) for j in range(3)] == [20000, 20100, 20200]
    assert [cfg.train_seed(j) for j in range(3)] == [20000, 20001, 20002]
    assert cfg.eval_seeds() == [21000, 21001]
    assert cfg.flights_of(Recipe("x", demo_flights=6)) == 6 and cfg.flights_of(Recipe("y")) == 2


def test_a_selecting_dagger_recipe_asks_for_it_and_reserves_its_seeds(tmp_path):
    from training.experiments.study import StudyDir, train_commands
    from training.experiments.study_config import seeds_used

    cfg = load_study_config("configs/study/dev_fresh.yaml", {"sets": 2})
    recipe = next(r for r in cfg.recipes if r.name == "bcpilot_dagger_select")
    sd = StudyDir(tmp_path)
    demos = sd.demos(recipe, 1)
    demos.mkdir(parents=True)
    (demos / "demos.json").write_text('{"runs": [{"tlog": "a.tlog", "completed": true}]}')
    (cmd,) = train_commands(cfg, sd, recipe, 1)
    i = cmd.index("--select-candidates")
    assert cmd[i + 1 : i + 4] == ["3", "--select-flights", "2"]
    used = seeds_used(cfg, "dev")
    # set 1's selection flights come after its two rounds: dagger + 1000 + 100 * 3 + f
    assert {("flight", 31300), ("flight", 31301)} <= used
    assert {("train", 11501), ("train", 12501)} <= used  # candidates 1, 2 of set 1


def test_a_sampling_recipe_exports_its_noise_after_training_and_flies_in_process(tmp_path):
    """The likeness rows (configs/study/likeness_levers.yaml): the train job ends with the
    export that attaches the stick noise, fitted on the set's demonstrations; the DAgger
    command flies on the study's path and leaves the checks to the study's own stages."""
    from training.experiments.study import StudyDir, train_commands

    cfg = load_study_config("configs/study/likeness_levers.yaml")
    sd = StudyDir(tmp_path)
    rows = {r.name: r for r in cfg.recipes}
    for r in rows.values():
        demos = sd.demos(r, 0)
        demos.mkdir(parents=True, exist_ok=True)
        (demos / "demos.json").write_text('{"runs": [{"tlog": "a.tlog", "completed": true}]}')
    plain = train_commands(cfg, sd, rows["bcpilot"], 0)
    assert len(plain) == 1 and "export" not in plain[0]
    i = plain[0].index("--flight-path")
    assert plain[0][i : i + 4] == ["--flight-path", "inprocess", "--mavlink-check", "0"]
    own = Recipe(**{**rows["bcpilot_ar1_offset"].__dict__, "policy_of": None})
    learn, export = train_commands(cfg, sd, own, 0)  # a sampling row with its own training
    assert learn[:4] == plain[0][:4]
    assert export[2:] == ["training", "export", str(sd.policy(own, 0)),
                          "--stick-noise", str(sd.dataset(own, 0)),
                          "--noise-scale", "1.0", "--noise-offset"]  # fmt: skip
    (half,) = train_commands(cfg, sd, rows["bcpilot_ar1_half"], 0)  # shares bcpilot's
    assert half[-4:-2] == ["--noise-scale", "0.5"]
    with pytest.raises(ConfigError, match="noise_scale must be >= 0"):
        load_study_config("configs/study/likeness_levers.yaml",
                          {"recipes": [{"name": "x", "sampling": {"noise_scale": -1}}]})  # fmt: skip


def test_a_delay_range_row_exports_the_range_with_or_without_the_noise(tmp_path):
    """configs/study/likeness_delay_jitter_dev.yaml: rows that fly the 0.2 s policy with the
    delay drawn every frame; ``noise: false`` leaves the stick noise out of the export."""
    from training.experiments.study import StudyDir, train_commands

    cfg = load_study_config("configs/study/likeness_delay_jitter_dev.yaml")
    sd = StudyDir(tmp_path)
    rows = {r.name: r for r in cfg.recipes}
    base = rows["bcpilot_no_noise_rt1_delay02"]
    (jitter,) = train_commands(cfg, sd, rows["bcpilot_no_noise_rt1_delay02_jitter"], 0)
    assert jitter[2:] == ["training", "export", str(sd.checkpoint(base, 0)), "--out",
                          str(sd.policy_file(rows["bcpilot_no_noise_rt1_delay02_jitter"], 0)),
                          "--delay-range", "0.2", "0.3"]  # fmt: skip
    (both,) = train_commands(cfg, sd, rows["bcpilot_no_noise_rt1_delay02_ar1_offset_jitter"], 0)
    assert both[5:9] == ["--stick-noise", str(sd.dataset(base, 0)), "--noise-scale", "1.0"]
    assert both[-4:] == ["--noise-offset", "--delay-range", "0.2", "0.3"]
    for bad, why in (({"noise": False}, "needs member_per_segment, delay_range_s or hand_lag_s"),
                     ({"noise": False, "offset": True, "delay_range_s": [0.2, 0.3]}, "need noise"),
                     ({"delay_range_s": [0.3, 0.2]}, "lo <= hi")):  # fmt: skip
        with pytest.raises(ConfigError, match=why):
            load_study_config("configs/study/quick.yaml",
                              {"recipes": [{"name": "x", "sampling": bad}]})  # fmt: skip


def test_a_state_sized_noise_row_exports_with_noise_state(tmp_path):
    """configs/study/likeness_state_noise_dev.yaml: the row flies the 0.2 s policy with the
    noise sized by the state (``--noise-state`` after the offset); it needs the noise."""
    from training.experiments.study import StudyDir, train_commands

    cfg = load_study_config("configs/study/likeness_state_noise_dev.yaml")
    sd = StudyDir(tmp_path)
    rows = {r.name: r for r in cfg.recipes}
    base = rows["bcpilot_no_noise_rt1_delay02"]
    row = rows["bcpilot_no_noise_rt1_delay02_ar1s_offset"]
    (cmd,) = train_commands(cfg, sd, row, 0)
    assert cmd[2:] == ["training", "export", str(sd.checkpoint(base, 0)),
                       "--stick-noise", str(sd.dataset(base, 0)), "--noise-scale", "1.0",
                       "--out", str(sd.policy_file(row, 0)), "--noise-offset", "--noise-state"]  # fmt: skip
    (plain,) = train_commands(cfg, sd, rows["bcpilot_no_noise_rt1_delay02_ar1_offset"], 0)
    assert "--noise-state" not in plain
    with pytest.raises(ConfigError, match="need noise"):
        load_study_config("configs/study/quick.yaml",
                          {"recipes": [{"name": "x", "sampling": {
                              "noise": False, "noise_state": True, "member_per_segment": True}}]})  # fmt: skip


def test_a_hand_row_exports_the_lag_with_or_without_the_noise(tmp_path):
    """configs/study/likeness_hand_dev.yaml: rows that fly the 0.2 s policy through a hand lag
    (``--hand-lag``), alone (``noise: false``) or before the noise; a lag must be in (0, 2] s."""
    from training.experiments.study import StudyDir, train_commands

    cfg = load_study_config("configs/study/likeness_hand_dev.yaml")
    sd = StudyDir(tmp_path)
    rows = {r.name: r for r in cfg.recipes}
    base = rows["bcpilot_no_noise_rt1_delay02"]
    alone = rows["bcpilot_no_noise_rt1_delay02_hand01"]
    (cmd,) = train_commands(cfg, sd, alone, 0)
    assert cmd[2:] == ["training", "export", str(sd.checkpoint(base, 0)), "--out",
                       str(sd.policy_file(alone, 0)), "--hand-lag", "0.1"]  # fmt: skip
    (both,) = train_commands(cfg, sd, rows["bcpilot_no_noise_rt1_delay02_hand015_ar1s_offset"], 0)
    assert both[5:9] == ["--stick-noise", str(sd.dataset(base, 0)), "--noise-scale", "1.0"]
    assert both[-4:] == ["--noise-offset", "--noise-state", "--hand-lag", "0.15"]
    for bad in (0.0, -0.1, 2.5):
        with pytest.raises(ConfigError, match="hand_lag_s must be in"):
            load_study_config("configs/study/quick.yaml",
                              {"recipes": [{"name": "x", "sampling": {"hand_lag_s": bad}}]})  # fmt: skip


def test_a_row_that_shares_a_training_only_exports_its_sampling(tmp_path):
    """policy_of: the row flies the named recipe's checkpoint of each set, exported with its
    own sampling into its own folder; it must train exactly as that recipe does."""
    from training.experiments.study import StudyDir, train_commands
    from training.experiments.study_train import train_job

    cfg = load_study_config("configs/study/likeness_levers.yaml")
    sd = StudyDir(tmp_path)
    rows = {r.name: r for r in cfg.recipes}
    demos = sd.demos(rows["bcpilot"], 0)
    demos.mkdir(parents=True)
    (demos / "demos.json").write_text('{"runs": [{"tlog": "a.tlog", "completed": true}]}')
    row = rows["bcpilot_ar1_offset"]
    assert row.policy_of == "bcpilot" and cfg.trainer_of(row) is rows["bcpilot"]
    assert sd.checkpoint(row, 0) == sd.checkpoint(rows["bcpilot"], 0)
    assert sd.dataset(row, 0) == sd.dataset(rows["bcpilot"], 0)
    assert sd.policy_file(row, 0) == tmp_path / "bcpilot_ar1_offset" / "set0" / "policy.policy.npz"
    (export,) = train_commands(cfg, sd, row, 0)  # no training of its own
    assert export[2:] == ["training", "export", str(sd.checkpoint(rows["bcpilot"], 0)),
                          "--stick-noise", str(sd.dataset(rows["bcpilot"], 0)),
                          "--noise-scale", "1.0", "--out", str(sd.policy_file(row, 0)),
                          "--noise-offset"]  # fmt: skip
    job = train_job(cfg, sd, row, 0)
    assert job.inputs == [str(sd.checkpoint(row, 0)), str(sd.dataset(row, 0))]
    assert job.outputs == [str(tmp_path / "bcpilot_ar1_offset" / "set0")]
    base = {"name": "a", "train_config": "configs/train/bcpilot.yaml"}
    shared = {**base, "name": "b", "policy_of": "a", "sampling": {"noise_scale": 1.0}}
    ok = load_study_config("configs/study/quick.yaml", {"recipes": [base, shared]})
    assert ok.recipes[1].policy_of == "a"
    with pytest.raises(ConfigError, match=r"differs from it in \['epochs'\]"):
        load_study_config("configs/study/quick.yaml", {"recipes": [base, {**shared, "epochs": 3}]})
    with pytest.raises(ConfigError, match="must name a recipe"):
        load_study_config(
            "configs/study/quick.yaml", {"recipes": [base, {**shared, "policy_of": "c"}]}
        )
    with pytest.raises(ConfigError, match="without sampling"):
        load_study_config("configs/study/quick.yaml",
                          {"recipes": [base, {k: v for k, v in shared.items() if k != "sampling"}]})  # fmt: skip


def test_a_recipe_s_shadow_reaches_the_dagger_command(tmp_path):
    """Issue 19's label lever as a study row: dagger: {shadow: expert:no-tremor}."""
    from dagger_fakes import set0_train_commands

    row = {"name": "notremor", "train_config": "configs/train/bcpilot.yaml",
           "dagger": {"rounds": 1, "flights_per_round": 1, "laps_per_flight": 1,
                      "shadow": "expert:no-tremor"}}  # fmt: skip
    cfg = load_study_config("configs/study/quick.yaml", {"recipes": [row]})
    (cmd,) = set0_train_commands(tmp_path, cfg)
    assert cmd[cmd.index("--shadow") + 1] == "expert:no-tremor"
    with pytest.raises(ConfigError, match="shadow 'expret'"):
        load_study_config("configs/study/quick.yaml",
                          {"recipes": [{**row, "dagger": {"shadow": "expret"}}]})  # fmt: skip


def test_a_randomised_recipe_trains_on_the_family_and_is_evaluated_on_the_aircraft(tmp_path):
    """Issue 20's dynamics randomisation as a study row: train_aircraft: f16_randomised flies
    the demonstrations and DAgger flights on the family, its own expert flights (not the
    plain row's), and the evaluation on the study's F-16."""
    from training.experiments.study import StudyDir, demo_specs, eval_specs, train_commands

    dag = {"rounds": 1, "flights_per_round": 1, "laps_per_flight": 1}
    rows = [{"name": "plain", "train_config": "configs/train/bcpilot.yaml", "dagger": dag},
            {"name": "rand", "train_config": "configs/train/bcpilot.yaml", "dagger": dag,
             "train_aircraft": "f16_randomised"}]  # fmt: skip
    cfg = load_study_config("configs/study/quick.yaml", {"recipes": rows})
    plain, rand = cfg.recipes
    sd = StudyDir(tmp_path)
    assert sd.demos(plain, 0) != sd.demos(rand, 0)
    jobs = demo_specs(cfg, sd)
    assert {s.aircraft for s in jobs[sd.demos(rand, 0)]} == {"f16_randomised"}
    assert {s.aircraft for s in jobs[sd.demos(plain, 0)]} == {"f16"}
    for r in (plain, rand):
        d = sd.demos(r, 0)
        d.mkdir(parents=True)
        (d / "demos.json").write_text('{"runs": [{"tlog": "a.tlog", "completed": true}]}')
    (cmd,) = train_commands(cfg, sd, rand, 0)
    assert cmd[cmd.index("--aircraft") + 1] == "f16_randomised"
    (cmd,) = train_commands(cfg, sd, plain, 0)
    assert cmd[cmd.index("--aircraft") + 1] == "f16"
    assert {s.aircraft for w, s, _ in eval_specs(cfg, sd) if w["recipe"] == "rand"} == {"f16"}


def test_unknown_keys_and_bad_names_are_refused():
    with pytest.raises(ConfigError, match="unknown key"):
        load_study_config("configs/study/default.yaml", {"setz": 3})
    with pytest.raises(ValueError, match="recipe name"):
        Recipe("no spaces")


def test_wilson_interval_matches_the_formula():
    lo, hi = wilson_interval(12, 20)
    p, n, z = 0.6, 20, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    assert lo == pytest.approx(centre - half) and hi == pytest.approx(centre + half)
    assert wilson_interval(0, 20)[0] == 0.0 and wilson_interval(20, 20)[1] == 1.0
    assert all(math.isnan(v) for v in wilson_interval(0, 0))


def test_bootstrap_interval_brackets_the_mean_and_handles_edges():
    v = [60.0, 70.0, 80.0, 90.0, 200.0]
    lo, hi = bootstrap_mean_interval(v, seed=1)
    assert lo < np.mean(v) < hi and lo >= 60 and hi <= 200
    assert bootstrap_mean_interval(v, seed=1) == (lo, hi)  # seeded
    assert bootstrap_mean_interval([5.0, float("nan")], seed=0) == (5.0, 5.0)
    assert all(math.isnan(x) for x in bootstrap_mean_interval([], seed=0))
    assert iqm([1, 2, 3, 100]) == pytest.approx(2.5)


@pytest.mark.parametrize(("run", "kind"), [
    ({"completed": False, "failure": "crash: below the 30 m floor at t = 5 s"}, "crash"),
    ({"completed": False, "failure": "missed 2 of 45 waypoints (passed more than 1000 m away)"}, "missed waypoints"),
    ({"completed": False, "failure": "left the altitude band (more than 600 m ...)"}, "left the altitude band"),
    ({"completed": False, "exit_reason": "time limit before the track was complete"}, "time limit"),
    ({"completed": False, "exit_code": 3, "exit_reason": "link lost"}, "link lost"),
    ({"completed": True}, "completed"),
])  # fmt: skip
def test_failure_kinds(run, kind):
    assert failure_kind(run) == kind


def _flight(j, done, d):
    return {"set": j, "seed": 1, "completed": done, "d_bar_m": d, "waypoints_passed": 45,
            "passing_distances_m": [d] * 45, "exit_reason": "completed" if done else "x",
            "failure": None if done else "crash: floor"}  # fmt: skip


def test_summary_draws_d_bar_over_sets_and_counts_runs():
    flights = [_flight(0, True, 50.0), _flight(0, True, 70.0), _flight(1, False, 900.0),
               _flight(1, True, 100.0), _flight(2, False, 3000.0), _flight(2, False, 10.0)]  # fmt: skip
    s = summarise_task(flights, 3, seed=0)
    assert (s["runs"], s["completed"]) == (6, 3)
    assert [p["d_bar_completed_m"] for p in s["per_set"]][:2] == [60.0, 100.0]
    assert math.isnan(s["per_set"][2]["d_bar_completed_m"])
    assert s["d_bar_completed_m"] == pytest.approx(80.0)  # mean of the set means, not of runs
    assert s["d_bar_completed_pooled_m"] == pytest.approx((50 + 70 + 100) / 3)
    assert s["failure_kinds"] == {"crash": 3} and s["sets_all_completed"] == 1
    res = {
        "recipes": {"paper": {"tasks": {"task1": s}}},
        "tasks": [{"task": "task1", "laps": 9}],
        "sets": 3,
    }
    (row,) = markdown_table(res)[2:]
    assert row.startswith("| paper | task1, 9 laps | 3/6 (50 %) |") and "crash 3" in row


def test_study_cli_help():
    out = subprocess.run([sys.executable, "-m", "training", "study", "--help"],
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    assert out.returncode == 0 and "--seeds" in out.stdout and "--fresh" in out.stdout


def test_a_set_whose_training_failed_gets_specs_not_an_error(tmp_path, monkeypatch):
    """A DAgger set with no policy (its training failed or was stopped) must not stop the
    eval stage: its flights are specified, and stage_eval records them as "no policy"."""
    from pathlib import Path

    from training.experiments.dagger import DaggerSettings
    from training.experiments.demo_config import EvalTaskConfig
    from training.experiments.study import StudyDir, eval_specs

    monkeypatch.chdir(Path(__file__).resolve().parents[3])
    dagger = DaggerSettings(rounds=1, flights_per_round=1, laps_per_flight=1)
    cfg = StudyConfig(
        sets=2,
        runs_per_task=2,
        seed_range="dev",
        eval_tasks=(EvalTaskConfig("task3", waypoints=2),),
        recipes=(Recipe("dg", dagger=dagger),),
    )
    items = eval_specs(cfg, StudyDir(tmp_path))
    assert len(items) == 4
    assert all(s.pilot.startswith("bc:") and s.pilot.endswith("policy.policy.npz")
               for _, s, _ in items)  # fmt: skip
    assert not any(Path(s.pilot[3:]).is_file() for _, s, _ in items)


def test_the_reports_ablation_section_merges_present_folders_and_names_absent_ones(tmp_path):
    from types import SimpleNamespace

    from training.experiments.report import _ablation_section

    s = summarise_task([_flight(0, True, 50.0), _flight(1, True, 70.0)], 2, seed=0)
    res = {"recipes": {"dart": {"tasks": {"task1": s}}}, "tasks": [{"task": "task1", "laps": 9}],
           "sets": 2, "runs_per_task": 1, "command": "python -m training study X"}  # fmt: skip
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "study.json").write_text(json.dumps(res))
    cfg = SimpleNamespace(ablation_studies=[str(tmp_path / "a"), str(tmp_path / "gone")])
    text = "\n".join(_ablation_section(cfg))
    assert "| dart | task1, 9 laps | 2/2" in text and "python -m training study X" in text
    assert "Not on this machine" in text and "gone" in text
    only_absent = "\n".join(
        _ablation_section(SimpleNamespace(ablation_studies=[str(tmp_path / "gone")]))
    )
    assert "Not on this machine" in only_absent and "| dart" not in only_absent
    assert _ablation_section(SimpleNamespace(ablation_studies=[])) == []


def test_the_repeat_command_is_the_whole_study():
    argv = ["--config", "c.yaml", "--stages", "eval,summary", "--run-dir", "r", "--stages=x"]
    assert repeat_command(argv) == "python -m training study --config c.yaml --run-dir r"
    assert repeat_command([]) == "python -m training study"


def test_a_summary_alone_reads_this_configs_flights_from_a_shared_folder(tmp_path, monkeypatch):
    """``--stages summary`` (or diagnose) in a folder another config flew in last: the
    store's ``flights`` are the other config's; this config's are found by their keys."""
    from pathlib import Path

    from common.errors import BcpilotError
    from common.jsonio import write_json_atomic
    from training.experiments import kept
    from training.experiments.dagger import DaggerSettings
    from training.experiments.demo_config import EvalTaskConfig
    from training.experiments.study import StudyDir, _eval_flights, eval_specs

    monkeypatch.chdir(Path(__file__).resolve().parents[3])
    dagger = DaggerSettings(rounds=1, flights_per_round=1, laps_per_flight=1)
    cfg = StudyConfig(sets=2, runs_per_task=1, seed_range="dev",
                      eval_tasks=(EvalTaskConfig("task3", waypoints=2),),
                      recipes=(Recipe("dg", dagger=dagger),))  # fmt: skip
    sd = StudyDir(tmp_path)
    items = eval_specs(cfg, sd)
    pol = Path(items[0][1].pilot[3:])  # set 0 has a policy; set 1's training failed
    pol.parent.mkdir(parents=True)
    pol.write_bytes(b"weights")
    mine = {"where": items[0][0], "name": items[0][1].name, "completed": True,
            "key": kept.flight_key(items[0][1])}  # fmt: skip
    other = {"recipe": "other", "name": "x", "completed": False, "key": "0" * 16}
    write_json_atomic(sd.flights, {"flights": [other], "other_flights": [mine]})
    got = _eval_flights(cfg, sd)
    assert [f.get("name") for f in got] == [items[0][1].name, items[1][1].name]
    assert got[0]["completed"] and got[1]["exit_reason"] == "no policy"
    write_json_atomic(sd.flights, {"flights": [other], "other_flights": []})
    with pytest.raises(BcpilotError, match="not flown yet"):
        _eval_flights(cfg, sd)
