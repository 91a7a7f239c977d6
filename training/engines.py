"""Optimiser loops for one epoch of minibatch Adam (SPEC.md section 5).

Two engines do the same maths on the same batches:

``AutogradEngine``  torch.autograd + torch.optim.Adam: the reference.
``FastEngine``      the MLP's backward pass written out, and Adam applied to
                    one flat parameter tensor. For a 12-20-20-20-20-3 network
                    and batches of 16, per-op overhead dominates; this removes
                    most ops (~3x faster). Tests check it against the reference.

Both see the epoch as pre-made tensors: standardised inputs already permuted
and noised, and the labels in the same order; batch i is rows [iB, (i+1)B).
For an ensemble of M members they are (M, N, 12) and (M, N, 3), each member its
own order and noise; the loss is each member's own loss, so the members train
independently (Adam is per parameter), and the reported loss is their mean.
The loss is taken on the network's training output: the raw output for the
``clip`` and ``linear`` bounds, tanh(raw) for ``tanh``.
"""

from __future__ import annotations

import math

import torch

from .config import TrainConfig
from .model import PolicyNet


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
            self.opt.zero_grad(set_to_none=True)
            loss.backward()
            self.opt.step()
            total += loss.detach() / members * zb.shape[-2]
        return float(total) / max(n, 1)

    def sync_to_model(self) -> None:
        """The model's parameters are the optimised ones already."""


class FastEngine:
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


def make_engine(model: PolicyNet, cfg: TrainConfig):
    return FastEngine(model, cfg) if cfg.engine == "fast" else AutogradEngine(model, cfg)
