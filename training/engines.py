"""Optimiser loops for one epoch of minibatch Adam (SPEC.md section 5).

Three engines do the same maths on the same batches:

``AutogradEngine``  torch.autograd + torch.optim.Adam: the reference.
``StepEngine``      the MLP's backward pass written out, and Adam applied to
                    one flat parameter tensor, one Python call per batch. For a
                    12-20-20-20-20-3 network and batches of 16, per-op overhead
                    dominates; this removes most ops (~3x faster than autograd).
``FastEngine``      the default (``engine: fast``): StepEngine's ops, in the same
                    order on the same buffers, run for a whole epoch by one
                    TorchScript call (``_epoch``), with the batch losses reduced
                    once per epoch. It gives StepEngine's weights and losses bit
                    for bit (tests/training/test_training_engines.py).

All three see the epoch as pre-made tensors: standardised inputs already permuted
and noised, and the labels in the same order; batch i is rows [iB, (i+1)B).
For an ensemble of M members they are (M, N, 12) and (M, N, 3), each member its
own order and noise; the loss is each member's own loss, so the members train
independently (Adam is per parameter), and the reported loss is their mean.
The loss is taken on the network's training output: the raw output for the
``clip`` and ``linear`` bounds, tanh(raw) for ``tanh``.

L2-SP anchoring (``finetune.anchor_l2sp`` = alpha > 0; Li et al., ICML 2018) adds
``l2sp_penalty`` = alpha/2 * sum ||w - w0||^2 over the trained parameters to every
batch's loss, w0 being the weights the engine started from (the base policy's when
fine-tuning): autograd differentiates it, the other two add its gradient
alpha * (w - w0) to the loss gradient before Adam. The reported loss is the data
loss alone. With alpha = 0 no op is added.
"""

from __future__ import annotations

import functools
import logging
import math
import warnings

import numpy as np
import torch
from torch import Tensor

from .config import TrainConfig
from .model import PolicyNet

log = logging.getLogger("training.engines")


def l2sp_penalty(params, anchors, alpha: float) -> Tensor:
    """alpha/2 * sum over the tensors of ||p - p0||^2: zero at the anchor, growing with the
    squared distance from it (L2-SP, Li et al. 2018)."""
    total = torch.zeros(())
    for p, p0 in zip(params, anchors, strict=True):
        total = total + torch.sum((p - p0) ** 2)
    return total * (alpha / 2.0)


def _trainable_from(n_layers: int, freeze_all_but_last: int | None) -> int:
    if freeze_all_but_last is None:
        return 0
    return max(0, n_layers - freeze_all_but_last)


class AutogradEngine:
    def __init__(self, model: PolicyNet, cfg: TrainConfig) -> None:
        self.model = model
        self.cfg = cfg
        start = _trainable_from(model.n_layers, cfg.freeze_all_but_last)
        params = []
        for layers in model.member_layers:
            for i, layer in enumerate(layers):
                for p in layer.parameters():
                    p.requires_grad_(i >= start)
                    if i >= start:
                        params.append(p)
        o = cfg.optim
        self.opt = torch.optim.Adam(
            params, lr=o.lr, betas=(o.beta1, o.beta2), eps=o.eps, weight_decay=o.weight_decay,
            foreach=False,
        )  # fmt: skip
        self._tanh_out = model.args.output == "tanh"
        self._mae = cfg.loss == "mae"
        self.anchor = float(cfg.finetune.anchor_l2sp)
        self.params = params
        self.p0 = [p.detach().clone() for p in params] if self.anchor else []

    def train_epoch(self, z: torch.Tensor, y: torch.Tensor, lr: float) -> float:
        for group in self.opt.param_groups:
            group["lr"] = lr
        bs = self.cfg.batch_size
        total = torch.zeros(())
        n = z.shape[-2]
        members = z.shape[0] if z.dim() == 3 else 1
        for i in range(0, n, bs):
            zb, yb = z[..., i : i + bs, :], y[..., i : i + bs, :]  # ([M,] B, 12), ([M,] B, 3)
            out = self.model.raw_from_standardised(zb)
            if self._tanh_out:
                out = torch.tanh(out)
            diff = out - yb
            per = diff.abs() if self._mae else diff * diff
            loss = per.mean(dim=(-2, -1)).sum()  # each member's own loss
            objective = loss
            if self.anchor:
                objective = loss + l2sp_penalty(self.params, self.p0, self.anchor)
            self.opt.zero_grad(set_to_none=True)
            objective.backward()
            self.opt.step()
            total += loss.detach() / members * zb.shape[-2]
        return float(total) / max(n, 1)

    def sync_to_model(self) -> None:
        """The model's parameters are the optimised ones already."""


class StepEngine:
    def __init__(self, model: PolicyNet, cfg: TrainConfig) -> None:
        self.model = model
        self.cfg = cfg
        per = model.member_layers
        self.members = len(per)
        lead = () if self.members == 1 else (self.members,)
        self.n_layers = model.n_layers
        self.start = _trainable_from(self.n_layers, cfg.freeze_all_but_last)
        shapes = []
        for layer in per[0]:
            shapes += [lead + tuple(layer.weight.shape), lead + tuple(layer.bias.shape)]
        n = sum(math.prod(s) for s in shapes)
        self.flat = torch.empty(n, dtype=torch.float32)
        self.grad = torch.zeros(n, dtype=torch.float32)
        pv, gv, offsets, o = [], [], [], 0
        for s in shapes:
            k = math.prod(s)
            pv.append(self.flat[o : o + k].view(s))
            gv.append(self.grad[o : o + k].view(s))
            offsets.append(o)
            o += k
        self.W, self.b = pv[0::2], pv[1::2]
        self.gW, self.gb = gv[0::2], gv[1::2]
        with torch.no_grad():
            for i in range(self.n_layers):
                if self.members == 1:
                    self.W[i].copy_(per[0][i].weight)
                    self.b[i].copy_(per[0][i].bias)
                else:
                    self.W[i].copy_(torch.stack([m[i].weight for m in per]))
                    self.b[i].copy_(torch.stack([m[i].bias for m in per]))
        self.t0 = offsets[2 * self.start]  # Adam updates the trainable tail flat[t0:]
        self.p_tail = self.flat[self.t0 :]
        self.g_tail = self.grad[self.t0 :]
        self.m = torch.zeros_like(self.p_tail)
        self.v = torch.zeros_like(self.p_tail)
        self.anchor = float(cfg.finetune.anchor_l2sp)
        # L2-SP's anchor: the trainable tail as it starts (empty when off)
        self.p0 = self.p_tail.clone() if self.anchor else torch.empty(0)
        self.step_count = 0
        act = model.args.activation
        self._act = torch.tanh if act == "tanh" else torch.relu
        self._tanh_act = act == "tanh"
        self._tanh_out = model.args.output == "tanh"
        self._mae = cfg.loss == "mae"

    def _step(self, zb: torch.Tensor, yb: torch.Tensor, lr: float) -> torch.Tensor:
        W, b, L, start = self.W, self.b, self.n_layers, self.start
        hs = [zb]  # inputs of each layer, (B, width)
        h = zb
        for i in range(L - 1):
            h = self._act(torch.addmm(b[i], h, W[i].t()))
            hs.append(h)
        out = torch.addmm(b[L - 1], h, W[L - 1].t())  # (B, 3)
        if self._tanh_out:
            out = torch.tanh(out)
        diff = out - yb
        if self._mae:
            loss = diff.abs().mean()
            g = torch.sign(diff).mul_(1.0 / diff.numel())  # d mean|d| / d out
        else:
            loss = (diff * diff).mean()
            g = diff.mul(2.0 / diff.numel())
        if self._tanh_out:
            g.mul_(1.0 - out * out)
        for i in range(L - 1, start - 1, -1):
            torch.mm(g.t(), hs[i], out=self.gW[i])  # (out, in)
            torch.sum(g, 0, out=self.gb[i])
            if i > start:
                g = torch.mm(g, W[i])  # d loss / d h_i
                if self._tanh_act:
                    g.mul_(1.0 - hs[i] * hs[i])
                else:
                    g.mul_(hs[i] > 0)
        self._adam(lr)
        return loss

    def _step_members(self, zb: torch.Tensor, yb: torch.Tensor, lr: float) -> torch.Tensor:
        """_step for M members at once: (M, B, 12), (M, B, 3); batched matrix products."""
        W, b, L, start = self.W, self.b, self.n_layers, self.start
        hs = [zb]  # inputs of each layer, (M, B, width)
        h = zb
        for i in range(L - 1):
            h = self._act(torch.baddbmm(b[i].unsqueeze(1), h, W[i].transpose(1, 2)))
            hs.append(h)
        out = torch.baddbmm(b[L - 1].unsqueeze(1), h, W[L - 1].transpose(1, 2))  # (M, B, 3)
        if self._tanh_out:
            out = torch.tanh(out)
        diff = out - yb
        per_member = diff[0].numel()  # each member's loss is its own mean
        if self._mae:
            loss = diff.abs().mean()
            g = torch.sign(diff).mul_(1.0 / per_member)
        else:
            loss = (diff * diff).mean()
            g = diff.mul(2.0 / per_member)
        if self._tanh_out:
            g.mul_(1.0 - out * out)
        for i in range(L - 1, start - 1, -1):
            torch.bmm(g.transpose(1, 2), hs[i], out=self.gW[i])  # (M, out, in)
            torch.sum(g, 1, out=self.gb[i])
            if i > start:
                g = torch.bmm(g, W[i])
                if self._tanh_act:
                    g.mul_(1.0 - hs[i] * hs[i])
                else:
                    g.mul_(hs[i] > 0)
        self._adam(lr)
        return loss  # the members' mean loss

    def _adam(self, lr: float) -> None:
        # torch.optim.Adam's single-tensor update, on the trainable tail at once.
        o = self.cfg.optim
        self.step_count += 1
        g = self.g_tail
        if o.weight_decay:
            g = g.add(self.p_tail, alpha=o.weight_decay)
        if self.anchor:  # d/dw alpha/2 ||w - w0||^2
            g = g.add(torch.sub(self.p_tail, self.p0), alpha=self.anchor)
        self.m.lerp_(g, 1.0 - o.beta1)
        self.v.mul_(o.beta2).addcmul_(g, g, value=1.0 - o.beta2)
        bc1 = 1.0 - o.beta1**self.step_count
        bc2_sqrt = (1.0 - o.beta2**self.step_count) ** 0.5
        denom = (self.v.sqrt() / bc2_sqrt).add_(o.eps)
        self.p_tail.addcdiv_(self.m, denom, value=-lr / bc1)

    def train_epoch(self, z: torch.Tensor, y: torch.Tensor, lr: float) -> float:
        bs = self.cfg.batch_size
        total = torch.zeros(())
        if self.members == 1:
            for i in range(0, len(z), bs):
                zb, yb = z[i : i + bs], y[i : i + bs]
                total += self._step(zb, yb, lr) * len(zb)
            return float(total) / max(len(z), 1)
        n = z.shape[1]
        for i in range(0, n, bs):
            zb, yb = z[:, i : i + bs], y[:, i : i + bs]
            total += self._step_members(zb, yb, lr) * zb.shape[1]
        return float(total) / max(n, 1)

    def sync_to_model(self) -> None:
        with torch.no_grad():
            for m, layers in enumerate(self.model.member_layers):
                for i, layer in enumerate(layers):
                    layer.weight.copy_(self.W[i] if self.members == 1 else self.W[i][m])
                    layer.bias.copy_(self.b[i] if self.members == 1 else self.b[i][m])


# ---------------------------------------------------------------------------
# FastEngine: StepEngine's ops for a whole epoch in one TorchScript call
# ---------------------------------------------------------------------------


def _epoch(
    zs: list[Tensor], ys: list[Tensor], diffs: list[Tensor],
    W: list[Tensor], Wt: list[Tensor], bias: list[Tensor], gW: list[Tensor], gb: list[Tensor],
    acts: list[Tensor], act_flat: Tensor, ders: list[Tensor], der_flat: Tensor, one: Tensor,
    p: Tensor, grad: Tensor, m: Tensor, v: Tensor, denom: Tensor, eps: Tensor,
    step_size: list[float], bc2_sqrt: list[Tensor], beta1c: float, beta2: float, beta2c: float,
    weight_decay: float, grad_scale: float, start: int,
    batched: bool, tanh_act: bool, tanh_out: bool, mae: bool, anchor: float, p0: Tensor,
) -> None:  # fmt: skip
    """Minibatch Adam over batches ``zs[k]`` ([M,] B, 12) -> ``ys[k]`` ([M,] B, 3), all of
    one size B; writes each batch's output error into ``diffs[k]``. Exactly StepEngine's
    ops: ``Wt``/``bias`` are views of the weights (transposed, bias broadcastable), ``acts``
    views of ``act_flat`` (each hidden layer's output), ``ders`` views of ``der_flat``
    (1 - act^2, all layers in two ops); ``step_size[k]`` = -lr / (1 - beta1^t) and
    ``bc2_sqrt[k]`` = (1 - beta2^t)^0.5 at batch k's Adam step t. ``anchor`` > 0 adds
    L2-SP's gradient anchor * (p - p0) after the weight decay, as StepEngine does.
    """
    L = len(W)
    for k in range(len(zs)):
        zb, yb = zs[k], ys[k]
        h = zb
        for i in range(L - 1):  # forward: acts[i] is layer i+1's input
            if batched:
                pre = torch.baddbmm(bias[i], h, Wt[i])
            else:
                pre = torch.addmm(bias[i], h, Wt[i])
            if tanh_act:
                torch.tanh(pre, out=acts[i])
            else:
                torch.clamp_min(pre, 0.0, out=acts[i])  # relu: ATen clamps at 0; out= in eager
            h = acts[i]
        if batched:
            out = torch.baddbmm(bias[L - 1], h, Wt[L - 1])  # (M, B, 3)
        else:
            out = torch.addmm(bias[L - 1], h, Wt[L - 1])  # (B, 3)
        if tanh_out:
            out = torch.tanh(out)
        diff = torch.sub(out, yb, out=diffs[k])
        if mae:
            g = torch.sign(diff).mul_(grad_scale)  # d mean|d| / d out
        else:
            g = diff.mul(grad_scale)
        if tanh_out:
            g.mul_(torch.sub(one, out * out))
        if tanh_act:  # 1 - h^2 of every hidden layer in two ops
            torch.sub(one, torch.mul(act_flat, act_flat, out=der_flat), out=der_flat)
        for i in range(L - 1, start - 1, -1):  # backward
            inp = zb if i == 0 else acts[i - 1]
            if batched:
                torch.bmm(g.transpose(1, 2), inp, out=gW[i])  # (M, out, in)
                torch.sum(g, 1, out=gb[i])
            else:
                torch.mm(g.t(), inp, out=gW[i])  # (out, in)
                torch.sum(g, 0, out=gb[i])
            if i > start:
                g = torch.bmm(g, W[i]) if batched else torch.mm(g, W[i])  # d loss / d h_i
                if tanh_act:
                    g.mul_(ders[i - 1])
                else:
                    g.mul_(acts[i - 1] > 0)
        gr = grad  # Adam: torch.optim.Adam's single-tensor update, on the trainable tail
        if weight_decay != 0.0:
            gr = gr.add(p, alpha=weight_decay)
        if anchor != 0.0:
            gr = gr.add(torch.sub(p, p0), alpha=anchor)
        m.lerp_(gr, beta1c)
        v.mul_(beta2).addcmul_(gr, gr, value=beta2c)
        torch.addcdiv(eps, torch.sqrt(v, out=denom), bc2_sqrt[k], out=denom)  # sqrt(v)/bc2 + eps
        p.addcdiv_(m, denom, value=step_size[k])


@functools.cache
def _epoch_scripted():
    """``_epoch`` under TorchScript (no Python between its ops), compiled once per process
    (~0.2 s); ``_epoch`` itself where TorchScript is unavailable. Same ops either way."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # torch.jit.script is deprecated (torch 2.5+)
            return torch.jit.script(_epoch)
    except Exception as exc:  # noqa: BLE001 - any failure: run the same function in Python
        # torch 2.16 removed torch.jit.script: the same ops, the same bits, about 3 % slower
        # at batch 64 (docs/training.md)
        log.info("TorchScript unavailable (%s): the fast engine runs in Python", exc)
        return _epoch


class FastEngine(StepEngine):
    scripted = True
    """Run ``_epoch`` under TorchScript (False: the same function in Python)."""

    def __init__(self, model: PolicyNet, cfg: TrainConfig) -> None:
        super().__init__(model, cfg)
        bat = self.members > 1
        self.Wt = [w.transpose(1, 2) if bat else w.t() for w in self.W]
        self.bias = [b.unsqueeze(1) if bat else b for b in self.b]
        self.denom = torch.empty_like(self.v)
        self.one = torch.ones(())
        self.eps = torch.tensor(cfg.optim.eps, dtype=torch.float32)
        self._work: dict[int, tuple] = {}

    def _workspace(self, rows: int) -> tuple:
        """Hidden activations and their derivatives for batches of ``rows``: a list of
        ([M,] rows, width) views of one flat tensor, and that tensor, for each."""
        if rows not in self._work:
            lead = (self.members,) if self.members > 1 else ()
            shapes = [(*lead, rows, w.shape[-2]) for w in self.W[:-1]]
            sizes = [math.prod(s) for s in shapes]
            work = []
            for _ in range(2):
                flat = torch.empty(sum(sizes))
                work += [[a.view(s) for a, s in zip(flat.split(sizes), shapes, strict=True)], flat]
            self._work[rows] = tuple(work)
        return self._work[rows]

    def _run(self, zs: list, ys: list, lr: float) -> torch.Tensor:
        """``_epoch`` over batches of one size; returns their errors (k, [M,] B, 3)."""
        o = self.cfg.optim
        diffs = torch.empty((len(zs), *ys[0].shape))
        steps, bc2 = [], []
        for _ in zs:  # the bias corrections in Python floats, as StepEngine computes them
            self.step_count += 1
            steps.append(-lr / (1.0 - o.beta1**self.step_count))
            bc2.append((1.0 - o.beta2**self.step_count) ** 0.5)
        acts, act_flat, ders, der_flat = self._workspace(ys[0].shape[-2])
        grad_scale = (1.0 if self._mae else 2.0) / (ys[0].shape[-2] * ys[0].shape[-1])
        fn = _epoch_scripted() if self.scripted else _epoch
        with torch.no_grad():
            fn(list(zs), list(ys), list(diffs.unbind(0)), self.W, self.Wt, self.bias,
               self.gW, self.gb, acts, act_flat, ders, der_flat, self.one, self.p_tail,
               self.g_tail, self.m, self.v, self.denom, self.eps, steps,
               list(torch.tensor(bc2, dtype=torch.float32).unbind(0)), 1.0 - o.beta1, o.beta2,
               1.0 - o.beta2, float(o.weight_decay), grad_scale, self.start, self.members > 1,
               self._tanh_act, self._tanh_out, self._mae, self.anchor, self.p0)  # fmt: skip
        return diffs

    def train_epoch(self, z: torch.Tensor, y: torch.Tensor, lr: float) -> float:
        bs = self.cfg.batch_size
        n = z.shape[-2]
        zs, ys = z.split(bs, dim=-2), y.split(bs, dim=-2)
        full = n // bs
        contrib = []  # each batch's loss times its rows, as StepEngine sums them
        for lo, hi in ((0, full), (full, len(zs))):
            if hi > lo:
                d = self._run(zs[lo:hi], ys[lo:hi], lr)
                per = (d.abs() if self._mae else d * d).mean(dim=tuple(range(1, d.dim())))
                contrib.append(per * ys[lo].shape[-2])
        if not contrib:
            return 0.0
        total = np.add.accumulate(torch.cat(contrib).numpy(), dtype=np.float32)[-1]
        return float(total) / max(n, 1)


def make_engine(model: PolicyNet, cfg: TrainConfig):
    return FastEngine(model, cfg) if cfg.engine == "fast" else AutogradEngine(model, cfg)
