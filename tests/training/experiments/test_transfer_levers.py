"""The transfer study on several target aircraft with issue 20's levers: config units, and
one tiny real run on two targets (bridge + companion flights, torch trainings) with replay,
L2-SP, DAgger on the target from the base policy and closed-loop selection against it."""

import argparse
from pathlib import Path

import numpy as np
import pytest

from common.errors import ConfigError
from common.jsonio import read_json
from training.experiments.dagger import DaggerSettings
from training.experiments.demo_config import (
    DemoConfig,
    EvalTaskConfig,
    TransferConfig,
    TransferFinetuneConfig,
    load_demo_config,
)

REPO = Path(__file__).resolve().parents[3]


def test_targets_a_single_name_still_loads_and_the_demo_configs_name_two(tmp_path):
    assert TransferConfig(aircraft="f15").targets == ("f15",)
    assert TransferConfig().targets == ("f15", "f16_heavy_sluggish")
    for name in ("quick", "full"):
        cfg = load_demo_config(str(REPO / "configs" / "demo" / f"{name}.yaml"))
        assert cfg.transfer.targets == ("f15", "f16_heavy_sluggish"), name
    one = tmp_path / "one.yaml"
    one.write_text("transfer: {aircraft: f15, epochs: [2]}\n")
    assert load_demo_config(str(one)).transfer.targets == ("f15",)
    bad = tmp_path / "bad.yaml"
    bad.write_text("transfer: {finetune: {replay_fractoin: 0.3}}\n")
    with pytest.raises(ConfigError, match="transfer.finetune.replay_fractoin"):
        load_demo_config(str(bad))


def test_bad_transfer_settings_are_refused():
    with pytest.raises(ValueError, match="distinct"):
        TransferConfig(aircraft=("f15", "f15"))
    with pytest.raises(ValueError, match="overlap"):
        TransferConfig(seed=2000, runs=5, select_against_zero_shot=True, select_seed=2004)
    TransferConfig(seed=2000, runs=5, select_seed=2004)  # no selection: its seeds are unused
    with pytest.raises(ValueError, match="select_candidates"):
        TransferConfig(dagger=DaggerSettings(rounds=1, select_candidates=2))
    with pytest.raises(ValueError, match="rounds"):
        TransferConfig(dagger=DaggerSettings(rounds=0))
    with pytest.raises(ValueError, match="overlap"):
        TransferConfig(dagger=DaggerSettings(rounds=2), dagger_seed=1900, seed=2000)
    with pytest.raises(ValueError, match="overlap"):
        TransferConfig(seed=2000, runs=5, final_seed=2003)
    TransferConfig(seed=2000, runs=5, final_seed=2003, final_tasks=())  # no final flights
    with pytest.raises(ValueError, match="final_runs"):
        TransferConfig(final_runs=0)
    with pytest.raises(ValueError, match="replay_fraction"):
        TransferFinetuneConfig(replay_fraction=1.0)


def test_lever_flags_are_the_finetune_commands():
    assert TransferFinetuneConfig().args() == []  # off: the plain fine-tune's command
    levers = TransferFinetuneConfig(replay_fraction=0.3, anchor_l2sp=0.01, lr_scale=0.5,
                                    freeze_all_but_last=2)  # fmt: skip
    assert levers.args() == ["--replay", "base", "--replay-fraction", "0.3", "--anchor-l2sp",
                             "0.01", "--lr-scale", "0.5", "--freeze-all-but-last", "2"]  # fmt: skip
    import argparse

    from training import finetune

    p = argparse.ArgumentParser()
    finetune.add_arguments(p)
    args = p.parse_args(["b.pt", "d.npz", "--out", "o.pt", *levers.args()])
    assert finetune.levers_from_args(args) == {"finetune": {
        "replay": {"data": "base", "fraction": 0.3}, "anchor_l2sp": 0.01, "lr_scale": 0.5}}  # fmt: skip
    assert isinstance(DemoConfig().transfer, TransferConfig)


@pytest.mark.slow
def test_two_targets_with_replay_anchoring_dagger_and_selection(tmp_path, synth_dataset):
    """At tiny counts on f16_heavy_sluggish and f15: one expert lap each, DAgger round 1
    flown from the base with that aircraft's expert as the shadow, A fine-tunes the base
    with replay of the base's own dataset and L2-SP, and the selection against epoch 0
    keeps one of the two and says which."""
    import torch

    from training import train
    from training.checkpoint import load_checkpoint
    from training.experiments import transfer

    # The base: a policy of a synthetic F-16 log (3 epochs; it need not fly well)
    base_data, _ = synth_dataset
    base = tmp_path / "base" / "policy.pt"
    p = argparse.ArgumentParser()
    train.add_arguments(p)
    assert train.run(p.parse_args([str(base_data), "--out", str(base), "--epochs", "3",
                                   "--config", str(REPO / "configs/train/paper.yaml"),
                                   "--no-plot", "--no-progress"])) == 0  # fmt: skip
    cfg = TransferConfig(
        aircraft=("f16_heavy_sluggish", "f15"), demo_flights=1, demo_laps_per_flight=1,
        epochs=(2,), runs=1, max_waypoints=1, seed=60, demo_seed=50,
        finetune=TransferFinetuneConfig(replay_fraction=0.3, anchor_l2sp=0.01),
        dagger=DaggerSettings(rounds=1, flights_per_round=1, laps_per_flight=1),
        dagger_seed=100, select_against_zero_shot=True, select_flights=1, select_seed=70,
        final_tasks=(EvalTaskConfig("task3", waypoints=1),), final_runs=1, final_seed=80,
    )  # fmt: skip
    out = tmp_path / "transfer"
    res = transfer.run_transfer(
        cfg, base_policy=base, base_aircraft="f16", out_dir=out,
        train_config="configs/train/paper.yaml", preprocess_config="configs/train/preprocess.yaml",
        workers=2,
    )  # fmt: skip
    assert set(res["targets"]) == {"f16_heavy_sluggish", "f15"}
    assert res["aircraft"] == "f16_heavy_sluggish"  # the top level is the first target's
    for ac in cfg.targets:
        rec = read_json(out / ac / "transfer.json")
        assert rec["aircraft"] == ac and rec["config"]["aircraft"] == ac
        assert [p["epoch"] for p in rec["curves"]["A"]] == [0, 2]
        assert [p["epoch"] for p in rec["curves"]["B"]] == [2]
        assert set(rec["fdm_comparison"]) == {"f16", ac}
        # DAgger on the target: round 0 is the base itself, round 1 flew it with the shadow
        dg = rec["dagger"]
        assert dg["rounds"][0]["policy"] == str(base) and dg["base_policy"] == str(base)
        assert len(dg["rounds"][1]["flights"]) == 1
        assert dg["finetune_args"][:4] == ["--replay", "base", "--replay-fraction", "0.3"]
        model_a = Path(dg["rounds"][1]["policy"])
        _, ck = load_checkpoint(model_a)
        assert ck["kind"] == "finetune" and ck["base"]["path"] == str(base)
        assert ck["data"]["replay"]["dataset"] == str(base_data)
        assert ck["train_config"]["finetune"]["anchor_l2sp"] == 0.01
        a0, _ = load_checkpoint(model_a.with_name("policy.epoch000.pt"))
        b0, _ = load_checkpoint(base)
        assert all(torch.equal(x, y) for x, y in
                   zip(a0.state_dict().values(), b0.state_dict().values(), strict=True))  # fmt: skip
        ds = np.load(Path(dg["rounds"][1]["policy"]).with_name("dataset.npz"))
        assert len(np.unique(ds["log_id"])) == 2  # the demonstration and the round's flight
        # selection against epoch 0
        sel = rec["selection"]
        assert [c["policy"] for c in sel["candidates"]] == ["zero-shot", "A"]
        assert sel["kept"] in ("zero-shot", "A") and sel["seeds"] == [70]
        kept = sel["candidates"][["zero-shot", "A"].index(sel["kept"])]["path"]
        kept_npz = Path(kept).with_name(Path(kept).stem + ".policy.npz")
        assert (out / ac / "final.policy.npz").read_bytes() == kept_npz.read_bytes()
        assert res["targets"][ac]["selection"]["kept"] == sel["kept"]
        # the kept policy flew the final tasks on the target, and the goals are compared
        ft = rec["final_tasks"]["task3"]
        assert ft["aggregate"]["runs"] == 1 and ft["runs"][0]["seed"] == 80
        assert Path(ft["runs"][0]["tlog"]).parent == out / ac / "final_tasks" / "task3"
        assert ft["runs"][0]["tlog"].endswith(".tlog")
        assert res["targets"][ac]["final_tasks"]["task3"]["runs"] == 1
        assert [q["epoch"] for q in rec["against_zero_shot"]["points"]] == [2]
