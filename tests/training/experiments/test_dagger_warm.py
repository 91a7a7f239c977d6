"""Warm-started DAgger rounds (``dagger.warm_start_epochs``, issue 18's recipe lever): round
r >= 1 trains from round r - 1's policy, its learning rate going on from the rounds before."""

from pathlib import Path

import pytest
from dagger_fakes import fake_flights, set0_train_commands

from common.config import ConfigError
from training.config import load_train_config
from training.experiments import dagger, evaluate
from training.experiments.dagger import DaggerSettings, warm_schedule
from training.experiments.study_config import load_study_config

BCPILOT = "configs/train/bcpilot.yaml"


def test_the_schedule_goes_on_from_the_rounds_before():
    cfg = load_train_config(BCPILOT)
    lr0, g = cfg.optim.lr, cfg.optim.lr_decay
    at = warm_schedule(BCPILOT, None, 20)
    # round 0 ran epochs 1..100 (lr0 g^0 .. lr0 g^99): round 1 starts at lr0 g^100
    assert at(1) == pytest.approx(lr0 * g**100)
    assert at(2) == pytest.approx(lr0 * g**120)
    assert warm_schedule(BCPILOT, 10, 5)(2) == pytest.approx(lr0 * g**15)


def test_warm_start_settings_are_checked():
    with pytest.raises(ValueError, match="too small"):
        DaggerSettings(warm_start_epochs=0)
    with pytest.raises(ValueError, match="select_candidates"):
        DaggerSettings(warm_start_epochs=10, select_candidates=2)
    assert DaggerSettings(warm_start_epochs=10).warm_start_epochs == 10
    with pytest.raises(ValueError, match="needs dagger.warm_start_epochs"):
        DaggerSettings(warm_start_lr=0.01)
    with pytest.raises(ValueError, match="must be > 0"):
        DaggerSettings(warm_start_epochs=10, warm_start_lr=0.0)


def test_a_given_warm_start_lr_starts_every_warm_round(tmp_path, monkeypatch):
    ran: list = []
    _fakes(monkeypatch, ran)
    demo = tmp_path / "demo.tlog"
    demo.write_bytes(b"demo")
    s = DaggerSettings(rounds=2, flights_per_round=1, laps_per_flight=1, warm_start_epochs=20,
                       warm_start_lr=0.01)  # fmt: skip
    dagger.run_dagger([str(demo)], tmp_path / "d", s, train_config=BCPILOT, bridge_config=None)
    trains = [c for c in ran if c[0] == "train"]
    assert "--lr" not in trains[0]
    assert [float(c[c.index("--lr") + 1]) for c in trains[1:]] == [0.01, 0.01]


def _fakes(monkeypatch, ran: list):
    def fake_run(cmd, _log):
        out = Path(cmd[cmd.index("--out") + 1])
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(b"x" + str(len(ran)).encode())
        if cmd[3] == "train":
            out.with_suffix(".policy.npz").write_bytes(b"npz")
        ran.append(cmd[3:])

    monkeypatch.setattr(dagger, "_run", fake_run)
    monkeypatch.setattr(evaluate, "run_many", fake_flights())


def test_warm_rounds_train_from_the_round_before(tmp_path, monkeypatch):
    """The commands (``_run`` and ``run_many`` replaced): round 0 from scratch for the
    config's epochs, rounds 1-2 from the round before for the warm epochs at the schedule's
    learning rate; a changed round-0 policy is new work for the rounds after it."""
    ran: list = []
    _fakes(monkeypatch, ran)
    demo = tmp_path / "demo.tlog"
    demo.write_bytes(b"demo")
    s = DaggerSettings(rounds=2, flights_per_round=1, laps_per_flight=1, warm_start_epochs=20)
    kw = dict(train_config=BCPILOT, seed=7, bridge_config=None)
    dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    trains = [c for c in ran if c[0] == "train"]
    assert len(trains) == 3
    assert "--init" not in trains[0] and "--epochs" not in trains[0]
    at = warm_schedule(BCPILOT, None, 20)
    for r, cmd in ((1, trains[1]), (2, trains[2])):
        assert cmd[cmd.index("--init") + 1] == str(tmp_path / "d" / f"round{r - 1}" / "policy.pt")
        assert cmd[cmd.index("--epochs") + 1] == "20"
        assert float(cmd[cmd.index("--lr") + 1]) == at(r)
    ran.clear()
    dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    assert ran == []  # all kept
    (tmp_path / "d" / "round1" / "policy.pt").write_bytes(b"another round-1 policy")
    dagger.run_dagger([str(demo)], tmp_path / "d", s, **kw)
    # round 2 starts from another policy: its training is new work (round 1's is kept)
    assert [(c[0], Path(c[c.index("--out") + 1]).parent.name) for c in ran] == [
        ("dataset", "round2"), ("train", "round2")]  # fmt: skip


def test_warm_start_with_a_base_policy_is_refused(tmp_path):
    from common.errors import BcpilotError

    base = tmp_path / "base.pt"
    base.write_bytes(b"base")
    demo = tmp_path / "demo.tlog"
    demo.write_bytes(b"demo")
    with pytest.raises(BcpilotError, match="warm_start_epochs with a base policy"):
        dagger.run_dagger([str(demo)], tmp_path / "d", DaggerSettings(warm_start_epochs=5),
                          train_config=BCPILOT, base_policy=base, bridge_config=None)  # fmt: skip


def test_a_warm_recipe_reaches_the_dagger_command(tmp_path):
    row = {"name": "warm", "train_config": BCPILOT,
           "dagger": {"rounds": 2, "flights_per_round": 1, "laps_per_flight": 1,
                      "warm_start_epochs": 25}}  # fmt: skip
    cfg = load_study_config("configs/study/quick.yaml", {"recipes": [row]})
    (cmd,) = set0_train_commands(tmp_path, cfg)
    assert cmd[cmd.index("--warm-start-epochs") + 1] == "25"
    assert "--warm-start-lr" not in cmd
    restart = load_study_config("configs/study/quick.yaml", {"recipes": [
        {**row, "dagger": {**row["dagger"], "warm_start_lr": 0.01}}]})  # fmt: skip
    (cmd,) = set0_train_commands(tmp_path, restart)
    assert cmd[cmd.index("--warm-start-lr") + 1] == "0.01"
    plain = load_study_config("configs/study/quick.yaml",
                              {"recipes": [{**row, "dagger": {"rounds": 2}}]})  # fmt: skip
    (cmd,) = set0_train_commands(tmp_path, plain)
    assert "--warm-start-epochs" not in cmd
    with pytest.raises(ConfigError, match="too small"):
        load_study_config("configs/study/quick.yaml",
                          {"recipes": [{**row, "dagger": {"warm_start_epochs": 0}}]})  # fmt: skip
