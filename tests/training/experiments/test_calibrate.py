"""``training likeness-calibrate``: the expert against known variants of itself, scored as a
study scores a clone (training/experiments/calibrate.py)."""

import json
from pathlib import Path

import pytest
import yaml

from common.config import load_config
from common.errors import ConfigError
from training.experiments import calibrate
from training.experiments.study_config import load_study_config

ROOT = Path(__file__).resolve().parents[3]


def _study(tmp_path, **over) -> Path:
    cfg = yaml.safe_load((ROOT / "configs/study/quick.yaml").read_text())
    cfg.update({"eval_tasks": [{"task": "task1", "waypoints": 2}, {"task": "task2", "waypoints": 2}],
                "runs_per_task": 2, "workers": 2, **over})  # fmt: skip
    p = tmp_path / "study.yaml"
    p.write_text(yaml.safe_dump(cfg))
    return p


def _config(tmp_path, variants, **over) -> Path:
    p = tmp_path / "calibration.yaml"
    p.write_text(
        yaml.safe_dump({"study_config": str(_study(tmp_path)), "variants": variants, **over})
    )
    return p


def test_bad_configs_are_refused(tmp_path):
    for variants, match in [
        ([], "at least one"),
        ([{"name": "a"}, {"name": "a"}], "repeat"),
        ([{"name": "expert"}], "reference"),
        ([{"name": "a b"}], "letters"),
        ([{"name": "a", "tremor": [0.1, 0.1, 0.1]}], "unknown key"),
    ]:
        with pytest.raises(ConfigError, match=match):
            load_config(calibrate.CalibrationConfig, _config(tmp_path, variants))
    cfg = load_config(
        calibrate.CalibrationConfig,
        _config(tmp_path, [{"name": "a", "human": {"tremr": [0, 0, 0]}}]),
    )
    with pytest.raises(ConfigError, match="tremr"):  # the practice's own type, before any flight
        calibrate.practice_files(cfg, "f16", tmp_path / "practice")
    study = load_study_config(str(_study(tmp_path)))
    cfg = load_config(
        calibrate.CalibrationConfig, _config(tmp_path, [{"name": "a"}], seed_offset=1)
    )
    with pytest.raises(ConfigError, match="reference seed"):
        calibrate.check_seeds(cfg, study)
    report_eval = study.seeds.report.eval - study.seeds.dev.eval
    cfg = load_config(
        calibrate.CalibrationConfig, _config(tmp_path, [{"name": "a"}], seed_offset=report_eval)
    )
    with pytest.raises(ConfigError, match="report range"):
        calibrate.check_seeds(cfg, study)


def test_practice_files_are_named_by_their_content(tmp_path):
    variants = [{"name": "same"}, {"name": "shaky", "human": {"tremor": [0.3, 0.1, 0.01]}}]
    cfg = load_config(calibrate.CalibrationConfig, _config(tmp_path, variants))
    files = calibrate.practice_files(cfg, "f16", tmp_path / "practice")
    base = yaml.safe_load((ROOT / "configs/companion/expert_f16.yaml").read_text())
    same = yaml.safe_load(files["same"].read_text())
    shaky = yaml.safe_load(files["shaky"].read_text())
    assert same == base
    assert shaky["human"]["tremor"] == [0.3, 0.1, 0.01]
    assert {k: v for k, v in shaky["human"].items() if k != "tremor"} == {
        k: v for k, v in base["human"].items() if k != "tremor"}  # fmt: skip
    assert files == calibrate.practice_files(
        cfg, "f16", tmp_path / "practice"
    )  # same content, same file


@pytest.mark.slow
def test_a_shakier_pilot_is_told_apart_and_the_same_pilot_is_not_the_reference(tmp_path):
    """Real in-process flights of two waypoints: the variants fly the reference's flights at
    other seeds; a pilot with five times the tremor has the rougher aileron."""
    variants = [{"name": "same"}, {"name": "shaky", "human": {"tremor": [0.3, 0.15, 0.025]}}]
    cfg = load_config(calibrate.CalibrationConfig, _config(tmp_path, variants))
    out = calibrate.run_calibration(cfg, tmp_path / "run", "test")
    flights = json.loads((tmp_path / "run/flights.json").read_text())["flights"]
    assert len(flights) == 3 * 2 * 2  # reference + 2 variants, 2 tasks, 2 seeds
    ref = sorted({f["seed"] for f in flights if f["recipe"] == "expert"})
    assert sorted({f["seed"] for f in flights if f["recipe"] == "shaky"}) == [s + 500 for s in ref]
    assert all(f["completed"] for f in flights), [f.get("exit_reason") for f in flights]
    for t in ("task1", "task2"):
        same, shaky = (
            out["variants"][n]["tasks"][t]["aileron_roughness"] for n in ("same", "shaky")
        )
        assert shaky[0] > 2 * same[0]  # the variant's own aileron [0]; the reference's [1]
        assert shaky[1] == same[1]  # one reference for both
        assert 0.0 <= out["variants"]["shaky"]["tasks"][t]["discriminator"]["auc"] <= 1.0
    for name in ("CALIBRATION.md", "calibration.json", "calibration.png"):
        assert (tmp_path / "run" / name).stat().st_size > 0
    assert "| shaky |" in (tmp_path / "run/CALIBRATION.md").read_text()


@pytest.mark.parametrize("path", sorted((ROOT / "configs/likeness").glob("*.yaml")), ids=str)
def test_every_shipped_calibration_config_loads_with_its_practices(path, tmp_path, monkeypatch):
    """Every configs/likeness file loads, its variants' practices are valid expert configs,
    and its seeds keep away from the reference's and the other seed range's."""
    monkeypatch.chdir(ROOT)
    cfg = load_config(calibrate.CalibrationConfig, path)
    study = load_study_config(cfg.study_config)
    calibrate.check_seeds(cfg, study)
    files = calibrate.practice_files(cfg, study.aircraft, tmp_path / "practice")
    assert {v.name for v in cfg.variants} <= set(files)
