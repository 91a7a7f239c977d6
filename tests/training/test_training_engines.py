"""The fast engine (one TorchScript call per epoch) against the per-step engine it replaced.

FastEngine runs StepEngine's ops, in the same order on the same values, so a seed must
give the same weights and the same loss history bit for bit: these tests compare with
``torch.equal`` and ``==``, no tolerance. (Both are held to torch.autograd, to rounding,
in test_training_fit.py.)
"""

from dataclasses import replace
from pathlib import Path

import pytest
import torch

import training.fit as fit_module
from training.config import load_train_config
from training.engines import FastEngine, StepEngine
from training.fit import fit, set_determinism, split_dataset
from training.train import new_model

REPO = Path(__file__).resolve().parents[2]
RECIPES = {name: REPO / "configs" / "train" / f"{name}.yaml" for name in ("paper", "bcpilot")}


def _train(ds, cfg, engine, monkeypatch, *, scripted=True):
    """(flat weights, history) of fit() with ``engine`` for the optimiser."""

    def make(model, c):
        e = engine(model, c)
        if isinstance(e, FastEngine):
            e.scripted = scripted
        return e

    monkeypatch.setattr(fit_module, "make_engine", make)
    set_determinism(cfg.threads)
    split = split_dataset(ds, cfg)
    gen = torch.Generator().manual_seed(cfg.seed)
    model = new_model(cfg, split, gen)
    hist = fit(model, split, cfg, generator=gen, progress=False)
    return torch.cat([p.detach().flatten() for p in model.parameters()]), hist, split


def _assert_same(a, b):
    (wa, ha, _), (wb, hb, _) = a, b
    assert torch.equal(wa, wb)
    for key in ("train_loss", "train_clean_loss", "val_loss"):
        assert ha[key][1:] == hb[key][1:], key  # epoch 0 has no train_loss (NaN)
    assert ha["val_loss"][0] == hb["val_loss"][0]


@pytest.mark.parametrize("scripted", [True, False], ids=["torchscript", "python"])
@pytest.mark.parametrize("recipe", sorted(RECIPES))
def test_fast_engine_is_the_step_engine_bit_for_bit(synth_dataset, monkeypatch, recipe, scripted):
    """The paper recipe (one network) and the default recipe (an ensemble of 5, clipped
    inputs), 3 epochs of the recipe as configured: identical weights and losses."""
    _, ds = synth_dataset
    cfg = load_train_config(str(RECIPES[recipe]), {"epochs": 3})
    step = _train(ds, cfg, StepEngine, monkeypatch)
    fast = _train(ds, cfg, FastEngine, monkeypatch, scripted=scripted)
    _assert_same(step, fast)
    init = _train(ds, replace(cfg, epochs=0), StepEngine, monkeypatch)[0]
    assert float((step[0] - init).abs().max()) > 0.1  # training moved the weights


VARIANTS = {
    "mse": {"loss": "mse"},
    "tanh-output": {"model": {"output": "tanh"}},
    "relu": {"model": {"activation": "relu"}},
    "frozen": {"freeze_all_but_last": 2},
    "weight-decay": {"optim": {"weight_decay": 1e-3}},
    "tail-batch": {"batch_size": 24},  # the last batch of each epoch is shorter
    "other-widths": {"model": {"hidden": [16, 24]}},
    "anchor-l2sp": {"finetune": {"anchor_l2sp": 0.5}},  # L2-SP's gradient in both engines
    "anchor-frozen": {"finetune": {"anchor_l2sp": 0.5}, "freeze_all_but_last": 2},
}


@pytest.mark.parametrize("members", [1, 3])
@pytest.mark.parametrize("variant", sorted(VARIANTS))
def test_fast_engine_variants_bit_for_bit(synth_dataset, monkeypatch, variant, members):
    _, ds = synth_dataset
    over = {"epochs": 2, **VARIANTS[variant]}
    over["model"] = {"members": members, **over.get("model", {})}
    cfg = load_train_config(str(RECIPES["paper"]), over)
    step = _train(ds, cfg, StepEngine, monkeypatch)
    fast = _train(ds, cfg, FastEngine, monkeypatch)
    _assert_same(step, fast)
    if variant == "tail-batch":
        assert fast[2].info["train"] % cfg.batch_size != 0
