"""Issue 20's fine-tuning levers: replay of the source data, L2-SP anchoring and a
learning-rate scale (``training finetune``). Real torch training on tiny synthetic
datasets; the base policy is trained on one synthetic flight and fine-tuned on another."""

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

import training.fit as fit_module
from training import finetune, train
from training.checkpoint import load_checkpoint
from training.config import DatasetConfig, FinetuneConfig, ReplayConfig, TrainConfig
from training.datafile import Dataset, load_dataset, save_dataset
from training.dataset import build_dataset
from training.engines import FastEngine, l2sp_penalty
from training.fit import ReplayRows, fit, replay_rows_per_epoch, set_determinism, split_dataset
from training.synthlog import write_synthetic_log
from training.train import new_model

REPO = Path(__file__).resolve().parents[2]
PAPER = str(REPO / "configs" / "train" / "paper.yaml")
BCPILOT = str(REPO / "configs" / "train" / "bcpilot.yaml")


def _finetune(*argv) -> int:
    p = argparse.ArgumentParser()
    finetune.add_arguments(p)
    return finetune.run(p.parse_args([str(a) for a in argv]))


def _train(*argv) -> int:
    p = argparse.ArgumentParser()
    train.add_arguments(p)
    return train.run(p.parse_args([str(a) for a in argv]))


@pytest.fixture(scope="module")
def new_data(tmp_path_factory, task1) -> Path:
    """The "new aircraft's" dataset: another synthetic flight, 60 s."""
    track, origin = task1
    d = tmp_path_factory.mktemp("new")
    write_synthetic_log(d / "new.tlog", track, origin, episode_s=(60.0,),
                        rng=np.random.default_rng(7))  # fmt: skip
    cols, meta = build_dataset([d / "new.tlog"], DatasetConfig(), progress=False)
    return save_dataset(d / "new.npz", cols, meta)


@pytest.fixture(scope="module", params=["paper", "bcpilot"])
def base(request, tmp_path_factory, synth_dataset) -> tuple[Path, str]:
    """A base policy trained 2 epochs on the source data (one network; an ensemble of 5)."""
    data, _ = synth_dataset
    cfg = PAPER if request.param == "paper" else BCPILOT
    out = tmp_path_factory.mktemp(f"base_{request.param}") / "base.pt"
    assert _train(data, "--out", out, "--config", cfg, "--epochs", 2, "--no-plot",
                  "--no-progress") == 0  # fmt: skip
    return out, cfg


def _weights(path) -> torch.Tensor:
    model, _ = load_checkpoint(path)
    return torch.cat([p.detach().flatten() for p in model.parameters()])


# --- the penalty ----------------------------------------------------------------------


def test_l2sp_penalty_is_zero_at_the_anchor_and_grows_away_from_it():
    g = torch.Generator().manual_seed(0)
    w0 = [torch.randn(20, 12, generator=g), torch.randn(20, generator=g)]
    d = [torch.randn(20, 12, generator=g), torch.randn(20, generator=g)]
    assert float(l2sp_penalty(w0, w0, 0.1)) == 0.0
    sq = sum(float((x * x).sum()) for x in d)
    vals = []
    for t in (0.01, 0.1, 0.5, 1.0, 2.0):
        w = [a + t * b for a, b in zip(w0, d, strict=True)]
        vals.append(float(l2sp_penalty(w, w0, 0.1)))
        assert vals[-1] == pytest.approx(0.1 / 2 * t * t * sq, rel=1e-5)  # alpha/2 ||w-w0||^2
    assert all(a < b for a, b in zip(vals, vals[1:], strict=False))
    assert float(l2sp_penalty([w0[0] + d[0]], [w0[0]], 0.0)) == 0.0  # alpha 0: off


def test_l2sp_gradient_of_the_fast_engine_is_autograds(synth_dataset):
    """With anchoring on, the hand-written engine (which adds alpha (w - w0) to the
    gradient) trains like torch.autograd on loss + penalty, one epoch, to rounding."""
    _, ds = synth_dataset
    out = {}
    for engine in ("fast", "autograd"):
        cfg = TrainConfig(epochs=1, engine=engine, finetune=FinetuneConfig(anchor_l2sp=2.0))
        set_determinism(cfg.threads)
        split = split_dataset(ds, cfg)
        gen = torch.Generator().manual_seed(cfg.seed)
        model = new_model(cfg, split, gen)
        hist = fit(model, split, cfg, generator=gen, progress=False)
        out[engine] = (torch.cat([p.detach().flatten() for p in model.parameters()]), hist)
    torch.testing.assert_close(out["fast"][0], out["autograd"][0], atol=1e-5, rtol=1e-4)
    pen = out["fast"][1]["l2sp_penalty"]
    assert pen[0] == 0.0 and pen[1] > 0.0  # recorded: zero at the start, then away from it
    assert pen[1] == pytest.approx(out["autograd"][1]["l2sp_penalty"][1], rel=1e-3)


def test_anchoring_keeps_the_weights_near_the_base(base, new_data, tmp_path):
    base_pt, cfg = base
    w0 = _weights(base_pt)
    dist = {}
    for alpha in (0.0, 1.0, 100.0):
        out = tmp_path / f"a{alpha}.pt"
        assert _finetune(base_pt, new_data, "--out", out, "--config", cfg, "--epochs", 2,
                         "--anchor-l2sp", alpha, "--no-plot", "--no-progress") == 0  # fmt: skip
        dist[alpha] = float((_weights(out) - w0).norm())
    assert dist[0.0] > dist[1.0] > dist[100.0] > 0.0


# --- replay ---------------------------------------------------------------------------


def test_replay_rows_per_epoch():
    assert replay_rows_per_epoch(100, 0.0) == 0
    assert replay_rows_per_epoch(100, 0.5) == 100
    assert replay_rows_per_epoch(300, 0.25) == 100
    with pytest.raises(ValueError, match="fraction"):
        ReplayConfig(fraction=1.0)


def test_replayed_rows_are_standardised_with_the_models_normalisation(synth_dataset, new_data,
                                                                      monkeypatch):  # fmt: skip
    """Every epoch holds the new training rows and round(N F / (1 - F)) source rows, each
    standardised with the model's (the base's) statistics, not the new data's."""
    _, src = synth_dataset
    cfg = TrainConfig(epochs=2, noise=replace(TrainConfig().noise, enabled=False),
                      finetune=FinetuneConfig(replay=ReplayConfig(data="x", fraction=0.25)))  # fmt: skip
    set_determinism(cfg.threads)
    split = split_dataset(load_dataset(new_data), cfg)
    gen = torch.Generator().manual_seed(0)
    model = new_model(cfg, split_dataset(src, cfg), gen)  # normalised on the source data
    rows = src.kept()
    seen = []

    class Recording(FastEngine):
        def train_epoch(self, z, y, lr):
            seen.append((z.clone(), y.clone()))
            return super().train_epoch(z, y, lr)

    monkeypatch.setattr(fit_module, "make_engine", lambda m, c: Recording(m, c))
    fit(model, split, cfg, generator=gen, progress=False, replay=ReplayRows(rows["x"], rows["u"]))
    n_new = len(split.x_train)
    n_rep = replay_rows_per_epoch(n_new, 0.25)
    with torch.no_grad():
        z_new = model.standardise(torch.as_tensor(split.x_train, dtype=torch.float32))
        z_src = model.standardise(torch.as_tensor(rows["x"], dtype=torch.float32))
    new_keys = {tuple(r) for r in z_new.numpy().round(5)}
    src_keys = {tuple(r) for r in z_src.numpy().round(5)}
    assert len(seen) == 2
    for z, _ in seen:
        assert len(z) == n_new + n_rep
        keys = [tuple(r) for r in z.numpy().round(5)]
        assert sum(k in new_keys for k in keys) == n_new
        assert sum(k in src_keys and k not in new_keys for k in keys) == n_rep
    assert not torch.equal(seen[0][0], seen[1][0])  # drawn and shuffled afresh each epoch


def test_finetune_with_replay_and_anchoring_end_to_end(base, synth_dataset, new_data, tmp_path):
    """The CLI path with every lever on, at tiny counts: checkpoints, export, provenance."""
    base_pt, cfg = base
    src, _ = synth_dataset
    out = tmp_path / "ft" / "a.pt"
    assert _finetune(base_pt, new_data, "--out", out, "--config", cfg, "--epochs", 3,
                     "--save-every", "0,2", "--replay", src, "--replay-fraction", 0.3,
                     "--anchor-l2sp", 0.05, "--lr-scale", 0.5, "--no-plot",
                     "--no-progress") == 0  # fmt: skip
    for name in ("a.pt", "a.policy.npz", "a.epoch000.pt", "a.epoch002.pt", "a.history.json"):
        assert (out.parent / name).is_file(), name
    assert torch.equal(_weights(out.with_name("a.epoch000.pt")), _weights(base_pt))
    assert not torch.equal(_weights(out), _weights(base_pt))
    _, ck = load_checkpoint(out)
    ft = ck["train_config"]["finetune"]
    assert ft == {"replay": {"data": str(src), "fraction": 0.3}, "anchor_l2sp": 0.05,
                  "lr_scale": 0.5}  # fmt: skip
    assert ck["data"]["replay"]["rows"] == int(load_dataset(src).columns["kept"].sum())
    hist = json.loads(out.with_name("a.history.json").read_text())
    assert hist["lr"][1:] == pytest.approx([0.01 * 0.5 * 0.98**e for e in range(3)])
    assert hist["l2sp_penalty"][0] == 0.0 and hist["l2sp_penalty"][-1] > 0.0
    base_model, _ = load_checkpoint(base_pt)
    model, _ = load_checkpoint(out)
    assert torch.equal(model.input_mean, base_model.input_mean)  # the base's normalisation
    assert torch.equal(model.input_std, base_model.input_std)


# --- all levers off: what it was ----------------------------------------------------------


def test_levers_off_give_the_old_weights_bit_for_bit(base, new_data, tmp_path):
    """No lever flag, the levers given as off, and the pre-lever path (load, split, fit
    without replay): the same weights and losses, bit for bit."""
    base_pt, cfg = base
    a, b = tmp_path / "a.pt", tmp_path / "b.pt"
    common = ["--config", cfg, "--epochs", 2, "--no-plot", "--no-progress"]
    assert _finetune(base_pt, new_data, "--out", a, *common) == 0
    assert _finetune(base_pt, new_data, "--out", b, *common, "--replay-fraction", 0,
                     "--anchor-l2sp", 0, "--lr-scale", 1) == 0  # fmt: skip
    assert torch.equal(_weights(a), _weights(b))
    model, _ = load_checkpoint(base_pt)
    model.train()
    tcfg = train.load_train_config(cfg, {"epochs": 2})
    set_determinism(tcfg.threads)
    split = split_dataset(load_dataset(new_data), tcfg)
    hist = fit(model, split, tcfg, generator=torch.Generator().manual_seed(tcfg.seed),
               progress=False)  # fmt: skip
    assert torch.equal(torch.cat([p.detach().flatten() for p in model.parameters()]), _weights(a))
    _, ck = load_checkpoint(a)
    assert ck["history"]["train_loss"][1:] == hist["train_loss"][1:]
    assert "l2sp_penalty" not in ck["history"]


# --- bad input ------------------------------------------------------------------------


def _copy_dataset(src: Dataset, path: Path, *, x=None, meta=None) -> Path:
    cols = dict(src.columns)
    if x is not None:
        cols["x"] = x
    return save_dataset(path, cols, meta if meta is not None else src.meta)


def test_a_replay_dataset_the_base_was_not_normalised_for_is_refused(
    base, synth_dataset, new_data, tmp_path, caplog
):
    base_pt, cfg = base
    _, src = synth_dataset
    common = ["--out", tmp_path / "m.pt", "--config", cfg, "--epochs", 1, "--no-plot",
              "--no-progress", "--replay-fraction", 0.5]  # fmt: skip
    names = src.meta["feature_spec"]["names"]
    x = src.columns["x"].copy()
    x[:, 3] *= 1000.0  # one feature in other units
    scaled = _copy_dataset(src, tmp_path / "scaled.npz", x=x)
    assert _finetune(base_pt, new_data, *common, "--replay", scaled) == 1
    assert "does not match the base checkpoint's normalisation" in caplog.text
    assert names[3] in caplog.text and names[0] not in caplog.text.split("normalisation:")[1]
    caplog.clear()
    narrow = _copy_dataset(src, tmp_path / "narrow.npz", x=src.columns["x"][:, :11])
    assert _finetune(base_pt, new_data, *common, "--replay", narrow) == 1
    assert ", 11); its feature spec (bcpilot-state-v1) has 12 inputs" in caplog.text
    caplog.clear()
    meta = json.loads(json.dumps(src.meta))
    meta["feature_spec"]["version"] = -1
    other = _copy_dataset(src, tmp_path / "other.npz", meta=meta)
    assert _finetune(base_pt, new_data, *common, "--replay", other) == 1
    assert "feature spec mismatch" in caplog.text and "version" in caplog.text
    assert not (tmp_path / "m.pt").exists()


def test_incomplete_lever_settings_are_refused(base, synth_dataset, new_data, tmp_path, caplog):
    base_pt, cfg = base
    src, _ = synth_dataset
    common = ["--out", tmp_path / "m.pt", "--config", cfg, "--epochs", 1, "--no-plot",
              "--no-progress"]  # fmt: skip
    assert _finetune(base_pt, new_data, *common, "--replay", src) == 1
    assert "--replay-fraction" in caplog.text
    assert _finetune(base_pt, new_data, *common, "--replay-fraction", 0.2) == 1
    assert "--replay SOURCE.npz" in caplog.text
    assert _finetune(base_pt, new_data, *common, "--anchor-l2sp", -1) == 1
    assert "anchor_l2sp must be >= 0" in caplog.text
    assert _finetune(base_pt, new_data, *common, "--lr-scale", 0) == 1
    assert "lr_scale must be > 0" in caplog.text
    cfg_file = tmp_path / "levers.yaml"
    cfg_file.write_text("epochs: 1\nfinetune: {anchor_l2sp: 0.1}\n")
    caplog.clear()
    assert _train(new_data, "--out", tmp_path / "t.pt", "--config", cfg_file, "--no-plot",
                  "--no-progress") == 1  # fmt: skip
    assert "finetune.anchor_l2sp" in caplog.text and "from scratch" in caplog.text
    cfg_file.write_text("finetune: {replay: {fraction: 0.2, dta: x}}\n")
    caplog.clear()
    assert _finetune(base_pt, new_data, "--out", tmp_path / "m.pt", "--config", cfg_file) == 1
    assert "unknown key 'finetune.replay.dta'" in caplog.text


def test_finetune_help_describes_the_levers(capsys):
    p = argparse.ArgumentParser(prog="finetune")
    finetune.add_arguments(p)
    with pytest.raises(SystemExit):
        p.parse_args(["--help"])
    text = capsys.readouterr().out
    for flag in ("--replay", "--replay-fraction", "--anchor-l2sp", "--lr-scale",
                 "--freeze-all-but-last", "L2-SP", "dagger --base"):  # fmt: skip
        assert flag in text, flag


def test_replay_base_is_the_dataset_the_base_learned_from(
    base, synth_dataset, new_data, tmp_path, caplog
):
    base_pt, cfg = base
    src, _ = synth_dataset
    out = tmp_path / "b.pt"
    common = ["--config", cfg, "--epochs", 1, "--no-plot", "--no-progress"]
    replay = ["--replay", "base", "--replay-fraction", 0.2]
    assert _finetune(base_pt, new_data, "--out", out, *common, *replay) == 0
    _, ck = load_checkpoint(out)
    assert ck["data"]["replay"]["dataset"] == str(src)
    # a base whose training dataset is not where its checkpoint says: refused, named
    moved = tmp_path / "moved.npz"
    Path(new_data).rename(moved)
    try:
        assert _finetune(out, moved, "--out", tmp_path / "d.pt", *common, *replay) == 1
        assert "--replay base" in caplog.text and "not a file here" in caplog.text
        assert str(new_data) in caplog.text
    finally:
        moved.rename(new_data)


def test_replay_base_finds_a_relative_dataset_beside_the_checkpoint(tmp_path, monkeypatch, caplog):
    """A checkpoint trained in another folder names its dataset relative to that folder:
    the dataset is found above the checkpoint by the recorded tail and content."""
    from common.errors import ConfigError
    from common.tlogcols import file_sha256

    run = tmp_path / "project" / "runs" / "study" / "set0" / "dagger"
    (run / "round2").mkdir(parents=True)
    data = run / "round2" / "dataset.npz"
    data.write_bytes(b"the rows")
    ckpt = run / "policy.pt"
    rec = {"data": {"dataset": "runs/study/set0/dagger/round2/dataset.npz",
                    "dataset_sha256": file_sha256(data)}}  # fmt: skip
    (tmp_path / "elsewhere").mkdir()
    monkeypatch.chdir(tmp_path / "elsewhere")
    assert finetune.replay_source("base", rec, ckpt) == str(data)
    assert finetune.replay_source("mine.npz", rec, ckpt) == "mine.npz"  # a path is a path
    # another content under that name is not the base's dataset
    wrong = {"data": {**rec["data"], "dataset_sha256": "0" * 64}}
    with pytest.raises(ConfigError, match="nor beside the checkpoint"):
        finetune.replay_source("base", wrong, ckpt)
    # as named from here, but changed since: replayed as named, with a warning
    monkeypatch.chdir(tmp_path / "project")
    with caplog.at_level("WARNING"):
        assert finetune.replay_source("base", wrong, ckpt) == wrong["data"]["dataset"]
    assert "sha256 differs" in caplog.text
    with pytest.raises(ConfigError, match="names no training dataset"):
        finetune.replay_source("base", {"data": {}}, ckpt)
