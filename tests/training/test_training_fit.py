"""Model, schedule, engines, training, checkpoints and the numpy export."""

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import torch

import training.fit as fit_module
from common.errors import CheckpointError
from common.policy_file import load_policy_file
from training.checkpoint import load_checkpoint, policy_path_for, save_checkpoint
from training.config import OptimConfig, SplitConfig, TrainConfig, load_train_config
from training.fit import PolicyScorer, fit, lr_at, policy_loss, set_determinism, split_dataset
from training.model import ModelArgs, PolicyNet
from training.train import new_model

REPO = Path(__file__).resolve().parents[2]

PAPER = REPO / "configs" / "train" / "paper.yaml"


def _setup(ds, cfg):
    set_determinism(cfg.threads)
    split = split_dataset(ds, cfg)
    gen = torch.Generator().manual_seed(cfg.seed)
    return split, gen, new_model(cfg, split, gen)


def test_paper_config_is_the_paper():
    cfg = load_train_config(str(PAPER))
    assert cfg.model.hidden == (20, 20, 20, 20) and cfg.model.activation == "tanh"
    assert cfg.model.init.startswith("xavier") and cfg.loss == "mae"
    o = cfg.optim
    assert (o.lr, o.lr_decay, o.beta1, o.beta2, o.eps, o.weight_decay) == (
        0.01,
        0.98,
        0.9,
        0.999,
        1e-8,
        0.0,
    )
    assert (cfg.epochs, cfg.batch_size) == (100, 16)
    assert cfg.split == SplitConfig(mode="random", train_fraction=0.8)
    assert cfg.noise.enabled and cfg.noise.scale == pytest.approx(1 / 20)
    sizes = PolicyNet(ModelArgs(hidden=cfg.model.hidden)).args.sizes
    assert sizes == [12, 20, 20, 20, 20, 3]


def test_lr_schedule_values():
    o = OptimConfig()
    assert lr_at(1, o) == 0.01
    assert lr_at(2, o) == pytest.approx(0.0098)
    assert lr_at(11, o) == pytest.approx(0.01 * 0.98**10)
    assert lr_at(100, o) == pytest.approx(0.01 * 0.98**99)  # ~0.00135


def test_xavier_init_and_zero_bias():
    net = PolicyNet(ModelArgs())
    net.init_weights(kind="xavier_uniform", gain=1.0, generator=torch.Generator().manual_seed(0))
    for layer in net.layers:
        fan_out, fan_in = layer.weight.shape
        bound = (6.0 / (fan_in + fan_out)) ** 0.5
        assert layer.weight.abs().max() <= bound and layer.weight.abs().max() > 0.8 * bound
        assert torch.all(layer.bias == 0)


def test_loss_decreases_and_beats_neutral_stick(synth_dataset):
    _, ds = synth_dataset
    # A faster lr decay than the paper's so that 10 epochs converge on this small set.
    cfg = TrainConfig(epochs=10, optim=OptimConfig(lr_decay=0.7))
    split, gen, model = _setup(ds, cfg)
    hist = fit(model, split, cfg, generator=gen, progress=False)
    assert hist["epoch"] == list(range(11))
    assert hist["val_loss"][-1] < 0.7 * hist["val_loss"][0]
    assert hist["train_clean_loss"][-1] < hist["train_clean_loss"][0]
    neutral = float(np.abs(split.u_val).mean())  # the do-nothing policy's MAE
    assert hist["val_loss"][-1] < 0.7 * neutral


def test_fast_engine_matches_autograd(synth_dataset):
    """Same batches, same noise: the hand-written backward + Adam equals torch's.

    Compared over one epoch (~210 Adam steps): beyond that, MAE's sign gradient
    amplifies float32 rounding differences chaotically, as between any two
    mathematically equal implementations.
    """
    _, ds = synth_dataset
    out = {}
    for engine in ("fast", "autograd"):
        cfg = TrainConfig(epochs=1, engine=engine)
        split, gen, model = _setup(ds, cfg)
        hist = fit(model, split, cfg, generator=gen, progress=False)
        out[engine] = (hist, [p.detach().clone() for p in model.parameters()])
    (hf, pf), (ha, pa) = out["fast"], out["autograd"]
    moved = sum(float((a - b).abs().max()) for a, b in zip(pf, [p.detach() for p in
                _setup(ds, TrainConfig())[2].parameters()], strict=True))  # fmt: skip
    assert moved > 0.1  # training did change the weights
    for a, b in zip(pf, pa, strict=True):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-4)
    np.testing.assert_allclose(hf["train_loss"][1:], ha["train_loss"][1:], rtol=1e-5)


@pytest.mark.parametrize("variant", [{"loss": "mse"}, {"output": "tanh"}, {"activation": "relu"}])
def test_fast_engine_matches_autograd_variants(synth_dataset, variant):
    _, ds = synth_dataset
    loss = variant.get("loss", "mae")
    mcfg = {k: v for k, v in variant.items() if k != "loss"}
    params = {}
    for engine in ("fast", "autograd"):
        base = TrainConfig(epochs=1, engine=engine, loss=loss)
        cfg = replace(base, model=replace(base.model, **mcfg))
        split, gen, model = _setup(ds, cfg)
        fit(model, split, cfg, generator=gen, progress=False)
        params[engine] = [p.detach().clone() for p in model.parameters()]
    for a, b in zip(params["fast"], params["autograd"], strict=True):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-4)


def test_same_seed_same_weights_other_seed_differs(synth_dataset):
    _, ds = synth_dataset
    runs = []
    for seed in (3, 3, 4):
        cfg = TrainConfig(epochs=2, seed=seed)
        split, gen, model = _setup(ds, cfg)
        fit(model, split, cfg, generator=gen, progress=False)
        runs.append(torch.cat([p.detach().flatten() for p in model.parameters()]))
    assert torch.equal(runs[0], runs[1])
    assert not torch.equal(runs[0], runs[2])


def test_freeze_all_but_last(synth_dataset):
    _, ds = synth_dataset
    for engine in ("fast", "autograd"):
        cfg = TrainConfig(epochs=1, freeze_all_but_last=2, engine=engine)
        split, gen, model = _setup(ds, cfg)
        before = [layer.weight.detach().clone() for layer in model.layers]
        fit(model, split, cfg, generator=gen, progress=False)
        after = [layer.weight.detach() for layer in model.layers]
        assert all(torch.equal(a, b) for a, b in zip(before[:3], after[:3], strict=True))
        assert not torch.equal(before[3], after[3]) and not torch.equal(before[4], after[4])


def test_checkpoint_round_trip_and_numpy_parity(tmp_path, synth_dataset):
    _, ds = synth_dataset
    cfg = TrainConfig(epochs=2)
    split, gen, model = _setup(ds, cfg)
    fit(model, split, cfg, generator=gen, progress=False)
    info = {"feature_spec": ds.meta["feature_spec"], "epoch": 2, "kind": "train",
            "normalisation": {"standardize": True}, "data": {"split": split.info}}  # fmt: skip
    path = save_checkpoint(tmp_path / "m.pt", model, info)
    loaded, ckpt = load_checkpoint(path)
    x = torch.as_tensor(ds.columns["x"], dtype=torch.float32)
    with torch.no_grad():
        assert torch.equal(model(x), loaded(x))
    assert ckpt["epoch"] == 2 and ckpt["model_args"] == model.args.to_dict()
    # The export the companion flies gives the same actions in float64 numpy.
    net, meta = load_policy_file(policy_path_for(path))
    with torch.no_grad():
        ref = loaded.double()(torch.as_tensor(ds.columns["x"])).numpy()
    np.testing.assert_allclose(net(ds.columns["x"]), ref, atol=1e-9)
    assert meta["model_args"]["hidden"] == [20, 20, 20, 20] and meta["output"] == "clip"
    assert np.all(np.abs(net(ds.columns["x"] * 50)) <= 1.0)  # bounded even far out


def test_clip_inputs_to_the_training_range_round_trip(tmp_path, synth_dataset):
    """clip_inputs: the checkpoint and its numpy export read a state beyond the training
    range as the nearest demonstrated one; inside the range nothing changes."""
    _, ds = synth_dataset
    cfg = TrainConfig(epochs=1)
    cfg = replace(cfg, model=replace(cfg.model, clip_inputs=True))
    split, gen, model = _setup(ds, cfg)
    fit(model, split, cfg, generator=gen, progress=False)
    lo, hi = split.x_train.min(axis=0), split.x_train.max(axis=0)
    np.testing.assert_allclose(model.input_low.double().numpy(), lo, rtol=1e-6)
    path = save_checkpoint(tmp_path / "c.pt", model, {"feature_spec": ds.meta["feature_spec"]})
    loaded, _ = load_checkpoint(path)
    net, _ = load_policy_file(policy_path_for(path))
    far = split.x_train[:50].copy()
    far[:, 11] = 2.4  # task 3's distance input, beyond the pentagon's
    at_edge = far.copy()
    at_edge[:, 11] = np.float32(hi[11])  # the bound as the checkpoint stores it (float32)
    np.testing.assert_allclose(net(far), net(at_edge), atol=1e-12)
    with torch.no_grad():
        ref = loaded.double()(torch.as_tensor(far)).numpy()
        unclipped = (
            loaded.double()
            .bound(
                loaded.double().raw_from_standardised(
                    loaded.double().standardise(torch.as_tensor(far))
                )
            )
            .numpy()
        )
    np.testing.assert_allclose(net(far), ref, atol=1e-9)
    assert not np.allclose(ref, unclipped)  # clipping changed the answer out there
    np.testing.assert_allclose(net.reference(far), net(far), atol=1e-12)
    inside = split.x_train[:50]
    plain, _ = load_policy_file(policy_path_for(path))
    plain.input_range = None
    np.testing.assert_allclose(net(inside), plain(inside), atol=1e-12)


def test_mismatched_feature_spec_is_refused(tmp_path, synth_dataset):
    _, ds = synth_dataset
    model = PolicyNet(ModelArgs())
    spec = dict(ds.meta["feature_spec"], names=list(reversed(ds.meta["feature_spec"]["names"])))
    path = save_checkpoint(tmp_path / "old.pt", model, {"feature_spec": spec}, export=False)
    with pytest.raises(CheckpointError, match="feature spec mismatch.*names"):
        load_checkpoint(path)
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="not a readable checkpoint"):
        load_checkpoint(tmp_path / "junk.pt")


def test_policy_loss_of_bounded_output():
    model = PolicyNet(ModelArgs(hidden=(4,)))
    with torch.no_grad():
        model.layers[-1].bias.fill_(5.0)  # raw output 5 -> clipped to 1
        model.layers[-1].weight.zero_()
    x = np.zeros((7, 12))
    assert policy_loss(model, x, np.ones((7, 3)), "mae") == pytest.approx(0.0)
    assert np.isnan(policy_loss(model, x[:0], np.ones((0, 3)), "mae"))


@pytest.mark.parametrize("members", [1, 3])
@pytest.mark.parametrize(
    ("activation", "output", "clip_inputs"),
    [("tanh", "clip", True), ("tanh", "tanh", False), ("relu", "linear", True)],
)
def test_policy_scorer_is_policy_loss(members, activation, output, clip_inputs):
    """The epochs' numpy scorer gives torch's deployed-policy loss to float32 rounding, for
    every activation, output bound and loss, inputs beyond the clipping range included."""
    gen = torch.Generator().manual_seed(7)
    args = ModelArgs(members=members, activation=activation, output=output,
                     clip_inputs=clip_inputs)  # fmt: skip
    model = PolicyNet(args)
    model.init_weights(kind="xavier_uniform", gain=1.5, generator=gen)
    with torch.no_grad():
        for layers in model.member_layers:
            for layer in layers:
                layer.bias.uniform_(-0.5, 0.5, generator=gen)
    rng = np.random.default_rng(3)
    x = rng.normal(2.0, 3.0, (4001, 12))
    u = rng.uniform(-1, 1, (4001, 3))
    model.set_normalisation(x.mean(axis=0) + 0.1, x.std(axis=0) * 0.7)
    if clip_inputs:
        model.set_input_range(np.quantile(x, 0.1, axis=0), np.quantile(x, 0.9, axis=0))
    for loss in ("mae", "mse"):
        want = policy_loss(model, x, u, loss)
        got = PolicyScorer(model, x, u, loss)()
        assert got == pytest.approx(want, rel=2e-6, abs=0)
        assert got != pytest.approx(want * (1 + 1e-4), rel=2e-6)  # the check can fail
    # the scorer reads the weights as they are when called (every epoch's, not the first's)
    scorer = PolicyScorer(model, x, u, "mae")
    with torch.no_grad():
        model.member_layers[-1][-1].bias.add_(0.3)
    assert scorer() == pytest.approx(policy_loss(model, x, u, "mae"), rel=2e-6)
    assert np.isnan(PolicyScorer(model, x[:0], u[:0], "mae")())


def test_scorer_leaves_the_training_alone(synth_dataset, monkeypatch):
    """The trained weights are bit for bit those of a fit scored by torch's policy_loss, and
    the history's clean losses agree with torch's to float32 rounding."""
    _, ds = synth_dataset

    class TorchScorer:
        def __init__(self, model, x, u, loss):
            self.args = (model, x, u, loss)

        def __call__(self):
            return policy_loss(*self.args)

    runs = []
    for scorer in (PolicyScorer, TorchScorer):
        monkeypatch.setattr(fit_module, "PolicyScorer", scorer)
        cfg = TrainConfig(epochs=3, model=replace(TrainConfig().model, members=2))
        split, gen, model = _setup(ds, cfg)
        hist = fit(model, split, cfg, generator=gen, progress=False)
        runs.append((hist, [p.detach().clone() for p in model.parameters()]))
    (h_np, w_np), (h_t, w_t) = runs
    assert all(torch.equal(a, b) for a, b in zip(w_np, w_t, strict=True))
    np.testing.assert_array_equal(h_np["train_loss"], h_t["train_loss"])
    for k in ("train_clean_loss", "val_loss"):
        np.testing.assert_allclose(h_np[k], h_t[k], rtol=2e-6, atol=0)


@pytest.mark.slow
def test_train_finetune_export_cli(tmp_path, synth_dataset):
    data, _ = synth_dataset
    py = [sys.executable, "-m", "training"]
    out = tmp_path / "m.pt"

    def run(*a):
        return subprocess.run([*py, *a], cwd=REPO, capture_output=True, text=True, timeout=300)

    r = run("train", str(data), "--out", str(out), "--epochs", "6", "--save-every", "0,3",
            "--no-progress", "--split", "lap")  # fmt: skip
    assert r.returncode == 0, r.stderr
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["m.epoch000.policy.npz", "m.epoch000.pt", "m.epoch003.policy.npz",
                     "m.epoch003.pt", "m.history.json", "m.loss.png", "m.policy.npz", "m.pt"]  # fmt: skip
    hist = json.loads((tmp_path / "m.history.json").read_text())
    assert hist["epoch"] == list(range(7)) and hist["lr"][0] is None  # strict JSON: NaN -> null
    _, c3 = load_checkpoint(tmp_path / "m.epoch003.pt")
    assert c3["epoch"] == 3 and len(c3["history"]["epoch"]) == 4
    assert c3["data"]["split"]["mode"] == "lap" and c3["data"]["split"]["val_laps"] >= 1
    ft = tmp_path / "ft" / "f.pt"
    r = run("finetune", str(out), str(data), "--out", str(ft), "--epochs", "2", "--save-every", "0",
            "--freeze-all-but-last", "1", "--no-progress", "--no-plot")  # fmt: skip
    assert r.returncode == 0, r.stderr
    base, _ = load_checkpoint(out)
    f0, c0 = load_checkpoint(ft.with_name("f.epoch000.pt"))
    f2, c2 = load_checkpoint(ft)
    assert all(
        torch.equal(a, b)
        for a, b in zip(base.state_dict().values(), f0.state_dict().values(), strict=True)
    )
    assert torch.equal(base.layers[0].weight, f2.layers[0].weight)  # frozen
    assert not torch.equal(base.layers[-1].weight, f2.layers[-1].weight)
    assert (
        c2["kind"] == "finetune"
        and c2["base"]["epoch"] == 6
        and c2["train_config"]["freeze_all_but_last"] == 1
    )
    r = run("export", str(ft), "--out", str(tmp_path / "again.npz"))
    assert r.returncode == 0, r.stderr
    a, _ = load_policy_file(tmp_path / "again.npz")
    b, _ = load_policy_file(policy_path_for(ft))
    x = np.random.default_rng(0).normal(size=(5, 12))
    np.testing.assert_array_equal(a(x), b(x))
    r = run("train", str(data), "--out", str(out), "--save-every", "7,x")
    assert r.returncode == 1 and "--save-every" in r.stderr


def _ensemble_cfg(members=3, **kw):
    base = TrainConfig(**kw)
    return replace(base, model=replace(base.model, members=members))


@pytest.mark.parametrize("variant", [{}, {"loss": "mse"}, {"freeze_all_but_last": 2}])
def test_ensemble_fast_engine_matches_autograd(synth_dataset, variant):
    """The batched (bmm) engine equals autograd on an ensemble: same batches, same noise."""
    _, ds = synth_dataset
    params, hists = {}, {}
    for engine in ("fast", "autograd"):
        cfg = _ensemble_cfg(epochs=1, engine=engine, **variant)
        split, gen, model = _setup(ds, cfg)
        hists[engine] = fit(model, split, cfg, generator=gen, progress=False)
        params[engine] = [p.detach().clone() for p in model.parameters()]
    assert len(params["fast"]) == 3 * 2 * 5  # 3 members x (weight, bias) x 5 layers
    for a, b in zip(params["fast"], params["autograd"], strict=True):
        torch.testing.assert_close(a, b, atol=1e-5, rtol=1e-4)
    np.testing.assert_allclose(hists["fast"]["train_loss"][1:], hists["autograd"]["train_loss"][1:],
                               rtol=1e-5)  # fmt: skip


def test_ensemble_members_train_independently(synth_dataset):
    """Each member is trained on its own loss: member m of an ensemble ends where a lone
    network would with m's initial weights and m's batches; the members differ; the
    deployed policy is their mean; frozen layers stay frozen in every member."""
    _, ds = synth_dataset
    cfg = _ensemble_cfg(members=2, epochs=2, engine="autograd")
    split, gen, model = _setup(ds, cfg)
    init = [[la.weight.detach().clone() for la in m] for m in model.member_layers]
    fit(model, split, cfg, generator=gen, progress=False)
    w = [m[-1].weight.detach() for m in model.member_layers]
    assert not torch.equal(w[0], w[1]) and not torch.equal(init[0][0], init[1][0])
    x = torch.as_tensor(split.x_val, dtype=torch.float32)
    with torch.no_grad():
        per = model.bound(model.raw_from_standardised(model.standardise(x)))
        torch.testing.assert_close(model(x), per.mean(0))
    frozen = _ensemble_cfg(members=2, epochs=1, freeze_all_but_last=1)
    split, gen, model = _setup(ds, frozen)
    before = [m[0].weight.detach().clone() for m in model.member_layers]
    fit(model, split, frozen, generator=gen, progress=False)
    assert all(
        torch.equal(b, m[0].weight) for b, m in zip(before, model.member_layers, strict=True)
    )


def test_ensemble_checkpoint_and_export_round_trip(tmp_path, synth_dataset):
    _, ds = synth_dataset
    cfg = _ensemble_cfg(members=4, epochs=1)
    cfg = replace(cfg, model=replace(cfg.model, clip_inputs=True))
    split, gen, model = _setup(ds, cfg)
    fit(model, split, cfg, generator=gen, progress=False)
    path = save_checkpoint(tmp_path / "e.pt", model, {"feature_spec": ds.meta["feature_spec"]})
    loaded, ckpt = load_checkpoint(path)
    assert ckpt["model_args"]["members"] == 4 and loaded.args.members == 4
    x = ds.columns["x"]
    with torch.no_grad():
        torch.testing.assert_close(loaded(torch.as_tensor(x, dtype=torch.float32)),
                                   model(torch.as_tensor(x, dtype=torch.float32)))  # fmt: skip
        ref = loaded.double()(torch.as_tensor(x)).numpy()
        far = loaded.double()(torch.as_tensor(x * 40)).numpy()
    net, meta = load_policy_file(policy_path_for(path))
    assert net.members == 4 and meta["model_args"]["members"] == 4
    np.testing.assert_allclose(net(x), ref, atol=1e-9)
    np.testing.assert_allclose(net(x * 40), far, atol=1e-9)


def test_single_network_checkpoints_without_members_still_load(tmp_path, synth_dataset):
    """A checkpoint written before ensembles (no ``members`` in model_args) rebuilds."""
    _, ds = synth_dataset
    model = PolicyNet(ModelArgs())
    path = save_checkpoint(tmp_path / "old.pt", model, {"feature_spec": ds.meta["feature_spec"]},
                           export=False)  # fmt: skip
    ckpt = torch.load(path, weights_only=True)
    del ckpt["model_args"]["members"]
    torch.save(ckpt, path)
    loaded, _ = load_checkpoint(path)
    assert loaded.args.members == 1 and len(loaded.member_layers) == 1
