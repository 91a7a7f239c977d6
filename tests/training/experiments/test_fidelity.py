"""The study's expert row and "flies like its pilot" figures (training.experiments.fidelity)."""

from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from training.experiments import fidelity
from training.experiments.demo_config import EvalTaskConfig
from training.experiments.study import StudyDir, eval_specs
from training.experiments.study_config import Recipe, StudyConfig

ROOT = Path(__file__).resolve().parents[3]


def _cfg(**kw) -> StudyConfig:
    return StudyConfig(
        sets=2, runs_per_task=3, seed_range="dev",
        eval_tasks=(EvalTaskConfig("task1", laps=1), EvalTaskConfig("task3", waypoints=3)),
        recipes=(Recipe("a"), Recipe("b", train_config="configs/train/bcpilot.yaml")), **kw,
    )  # fmt: skip


def test_the_expert_row_flies_the_clones_seeds_and_starts(tmp_path, monkeypatch):
    """One expert flight per (task, seed) the clones fly, with the clones' spec in every
    field but the pilot and the folder: same track, length, seed, bridge config, limits."""
    monkeypatch.chdir(ROOT)
    cfg = _cfg()
    items = eval_specs(cfg, StudyDir(tmp_path))
    experts = fidelity.expert_items(items, tmp_path)
    assert len(items) == 2 * 2 * 2 * 3 and len(experts) == 2 * 3
    by = {(w["task"], s.seed): s for w, s, _ in experts}
    assert set(by) == {(w["task"], s.seed) for w, s, _ in items}
    assert {seed for _, seed in by} == set(cfg.eval_seeds())
    for where, spec, _ in items:
        e = asdict(by[(where["task"], spec.seed)])
        c = asdict(spec)
        assert e.pop("pilot") == "expert" and c.pop("pilot").startswith("bc:")
        assert Path(e.pop("out_dir")).parent.parent.name == "expert"
        c.pop("out_dir")
        assert e == c
    assert all(w["recipe"] == "expert" for w, _, _ in experts)


def test_no_expert_row_no_section(tmp_path):
    from dataclasses import replace

    sd = StudyDir(tmp_path)
    fidelity.expert_store(tmp_path).write_text('{"flights": []}')
    assert fidelity.summarise(replace(_cfg(), expert_row=False), sd, [], []) == {}


def test_a_recipe_on_another_aircraft_gets_its_own_expert_flights(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    cfg = _cfg()
    cfg = StudyConfig(**{**cfg.__dict__, "recipes": (Recipe("a"), Recipe("s", aircraft="f15"))})
    experts = fidelity.expert_items(eval_specs(cfg, StudyDir(tmp_path)), tmp_path)
    assert sorted({s.aircraft for _, s, _ in experts}) == ["f15", "f16"]
    assert len(experts) == 2 * 2 * 3


def _cols(seed: int, tremor: float, offset_m: float = 0.0) -> dict:
    """A synthetic 60-s flight along x with a turn, white stick tremor of ``tremor``."""
    rng = np.random.default_rng(seed)
    n = 600
    t = np.arange(n) * 0.1
    u = np.c_[0.2 * np.sin(0.1 * t), np.full(n, 0.1), np.zeros(n)]
    u += tremor * rng.standard_normal((n, 3))
    bank = np.radians(np.where((t > 20) & (t < 40), 45.0, 0.0))
    att = np.c_[bank, np.zeros(n), np.zeros(n)]
    pos = np.c_[250.0 * t, np.full(n, 10.0 * seed), np.full(n, 1500.0 + offset_m)]
    k = (t > 15).astype(int)
    return {"t_s": t, "u": u, "attitude_rad": att, "euler_rates_rad_s": np.zeros((n, 3)),
            "x": rng.normal(size=(n, 12)) * 0.01, "position_enu_m": pos, "waypoint_k": k}  # fmt: skip


def _reads(tremor: float, offset_m: float = 0.0, seeds=(0, 1, 2, 3)) -> list[dict]:
    return [fidelity.from_columns({"seed": s, "task": "task1", "d_bar_m": 40.0 + s},
                                  _cols(s, tremor, offset_m)) for s in seeds]  # fmt: skip


def test_a_clone_identical_to_its_pilot():
    """Identical flights: d-bar tau* 0 against the same seed's expert flight, ratio 0, and a
    discriminator that cannot tell them apart (AUC 0.5)."""
    s = fidelity.task_figures(_reads(0.06), _reads(0.06), seed=0)
    assert s["d_tau_clone_expert_m"] == 0.0
    assert s["d_tau_expert_expert_m"] > 0  # different seeds' flights are not the same
    assert s["d_tau_ratio_same_seed"] == 0.0
    # Against the other seeds' flights the clone is exactly as far as the expert itself.
    assert s["d_tau_ratio"] == pytest.approx(1.0)
    assert s["discriminator"]["auc"] == pytest.approx(0.5)
    np.testing.assert_allclose(s["stick_w1"], 0.0)
    assert s["clone"] == s["expert"]
    assert s["clone_d_bar_m"] == s["expert_d_bar_m"] == [40.0, 41.0, 42.0, 43.0]
    assert s["d_bar_ratio"] == 1.0


def test_the_ratio_measures_clone_and_expert_against_the_same_flights():
    """Expert flights of seeds 0-3 lie at y = 0, 10, 20, 30 m, the clone's at y = 10 s + 5 m.
    The baseline for seed s is the expert's flights of the other seeds: 10 m for every s.
    The clone's flight of seed s against the same flights: 5 m for s = 0, 1, 2 (the next
    seed's flight) and 15 m for s = 3 (its own seed's flight is left out), so 7.5 m. Against
    its own seed's flight alone it is 5 m away: the same-seed ratio, 0.5, divides a figure
    against one flight by a baseline against three."""
    clone = _reads(0.06, seeds=(0, 1, 2, 3))
    for r in clone:
        r["pos"] = r["pos"] + np.array([0.0, 5.0, 0.0])
    s = fidelity.task_figures(clone, _reads(0.06), seed=0)
    assert s["d_tau_expert_expert_m"] == pytest.approx(10.0)
    assert s["d_tau_clone_expert_others_m"] == pytest.approx(7.5)
    assert s["d_tau_clone_expert_m"] == pytest.approx(5.0)
    assert s["d_tau_ratio"] == pytest.approx(0.75)
    assert s["d_tau_ratio_same_seed"] == pytest.approx(0.5)
    # One other seed's flight each: 10 m x |i - j| over the 12 ordered pairs, 200 / 12 m.
    assert s["d_tau_expert_one_other_m"] == pytest.approx(200.0 / 12)


def test_a_smooth_clone_30_m_high():
    s = fidelity.task_figures(_reads(0.003, offset_m=30.0), _reads(0.06), seed=0)
    assert s["d_tau_clone_expert_m"] == pytest.approx(30.0)
    assert s["discriminator"]["auc"] > 0.9
    assert s["stick_w1"][2] > 0.0
    rough = s["clone"]["aileron_roughness"]["median"], s["expert"]["aileron_roughness"]["median"]
    assert rough[0] < rough[1] / 10


def test_the_section_and_the_headline_show_the_figures():
    fig = fidelity.task_figures(_reads(0.003, 30.0), _reads(0.06), seed=0)
    lk = {"expert_flights": 4, "recipes": {"bcpilot": {"tasks": {"task1": {**fig, "runs": 4}},
                                                       "all_tasks": fig["discriminator"]}}}  # fmt: skip
    text = "\n".join(fidelity.markdown(lk, {"task1": "task1, 1 lap"}))
    assert "## Flies like its pilot" in text and "| bcpilot | task1, 1 lap | 4/4 / 4 |" in text
    assert "| expert | task1, 1 lap |" in text and "likeness_bcpilot.png" in text
    # The cues: the smooth clone's aileron texture gives it away (larger in the expert).
    assert "What still tells them apart" in text and fig["cues"][0]["auc"] > 0.9
    task = {"completed": 3, "runs": 4}
    result = {"recipes": {"paper": {"tasks": {"task1": task}}, "bcpilot": {"tasks": {"task1": task}}},
              "tasks": [{"task": "task1", "laps": 1}], "seed_range": "dev", "sets": 2,
              "runs_per_task": 2, "likeness": lk}  # fmt: skip
    lead = " ".join(fidelity.headline(result))
    assert "`bcpilot`" in lead and "task1 3/4" in lead and "AUC task1" in lead
    assert fidelity.markdown({}, {}) == []
