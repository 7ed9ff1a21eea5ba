"""Exact fitted Q-iteration (Fu et al. 2019's ``WeightedExactFQI``, tabular.md section 5).

One ``fit`` is one FQI iteration k (exact_fqi.py runs them):
  y_k = T Q_k, the exact soft Bellman backup of the current table for every (s, a);
  project: up to ``max_project_steps`` full-batch Adam steps on
      mean_{(s,a)} w(s, a) (f(s, a) - y_k(s, a))^2 over the whole table,   sum w = 1,
  stopping (from step ``min_project_steps`` on) when the loss <= atol or its relative change
  <= rtol; fit-dependent weights (exact PER) are recomputed every ``weight_refresh_every``
  steps from the current fit;
  Q_{k+1} = min(f(all states), 1e5).
The network and Adam's state are warm-started across iterations, never re-initialised.
``fit`` returns q = Q_{k+1} and target = T Q_k over the table, so td_error is the Bellman
error *after* the fit, which is what DisCor's Delta recursion needs.
"""
from __future__ import annotations

from typing import Dict, Tuple

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from discor_platform.agents.flat import FlatOptimizer
from discor_platform.agents.networks import mlp
from discor_platform.tabular.mdp import backup

Q_CLIP = 1e5


class FQI:
    # what it supports (config/validate.py reads these before any compute)
    action_types = ("discrete",)
    fusable = False          # one seed a process: exact mode's fits are not stacked
    compilable = False
    mixed_precision = False  # computes in fp32
    n_critics = 1
    flush_subnormals = True  # False: IEEE throughout (benchmarks/tabular_exact.py's baseline)

    @classmethod
    def build(cls, cfg, spec, device, *, mdp, **parts):
        return cls(cfg, spec, device, mdp)

    def __init__(self, cfg, spec, device: torch.device, mdp):
        self.cfg, self.mdp, self.device = cfg, mdp, device
        self.gamma, self.temperature, self.q_lr = float(cfg.gamma), float(cfg.alpha), float(cfg.lr)
        S, A = mdp.n_states, mdp.n_actions
        if cfg.network == "tabular":  # a linear layer on a one-hot of the state: no generalisation
            self.inputs = torch.eye(S, device=device)
            self.q = nn.Linear(S, A).to(device)
        else:  # the network sees the precomputed observations of all states
            self.inputs = torch.as_tensor(mdp.features, device=device)
            self.q = mlp(mdp.features.shape[1], list(cfg.hidden_sizes), A).to(device)
        # One flat buffer (agents/flat.py): Adam is one fused kernel called without torch's
        # Python wrapper around it, the same element-wise maths as over the separate tensors.
        if cfg.optimizer == "adam":
            self.opt = FlatOptimizer(self.q, lr=cfg.lr)
        else:
            self.opt = FlatOptimizer(self.q, optimizer=torch.optim.RMSprop, lr=cfg.lr, foreach=True)
        self.rtol_latched = False  # Fu et al.'s RtolStop never resets (legacy_rtol_latch)
        self.table = self._fit_table()  # Q_0: the freshly initialised network, not zero

    @torch.no_grad()
    def _fit_table(self) -> np.ndarray:
        return np.minimum(self.q(self.inputs).double().cpu().numpy(), Q_CLIP)

    def q_table(self, features=None) -> np.ndarray:
        return self.table

    def act(self, obs, deterministic: bool, step: int = 0):
        raise RuntimeError("exact-mode FQI does not act; its data source is the MDP's model")

    def _stop(self, t: int, loss: float, prev: float | None) -> bool:
        c = self.cfg
        if t < c.min_project_steps:
            return False
        if loss <= c.atol:
            return True
        if self.rtol_latched and c.legacy_rtol_latch:
            return True
        if prev is not None and prev > 0 and abs(loss - prev) / prev <= c.rtol:
            self.rtol_latched = True
            return True
        return False

    def targets(self) -> torch.Tensor:
        """y_k = T Q_k for every (s, a), row s * A + a (float32, as the fit sees it)."""
        y = backup(self.mdp, self.table, self.gamma, self.temperature)
        return torch.as_tensor(y, dtype=torch.float32, device=self.device).reshape(-1)

    @torch.no_grad()
    def predict(self) -> torch.Tensor:
        """The network's current values f(s, a) for every (s, a), row s * A + a (unclipped)."""
        return self.q(self.inputs).reshape(-1)

    def fit(self, y: torch.Tensor, weights: torch.Tensor, refit=None) -> Tuple[Dict[str, torch.Tensor], torch.Tensor]:
        """One FQI iteration: project onto ``y`` under ``weights`` (sum 1), then Q_{k+1}.
        ``refit(f, y) -> weights``: fit-dependent weights (exact PER), recomputed from the
        current fit every ``weight_refresh_every`` steps. Returns (metrics, the last weights)."""
        # A converged full-batch fit drives Adam's second moments subnormal, many times slower
        # on x86: flush them to zero during the projection only (evaluation stays IEEE).
        torch.set_flush_denormal(self.flush_subnormals)
        try:
            value, steps, w = self._project(y, weights.reshape(-1), refit)
        finally:
            torch.set_flush_denormal(False)  # torch's default
        self.table = self._fit_table()
        q = torch.as_tensor(self.table, dtype=torch.float32, device=self.device).reshape(-1)
        info = {"project_loss": torch.tensor(value), "fit_steps": torch.tensor(float(steps)),
                "q_mean": q.mean(), "target_mean": y.mean(), "abs_td_mean": (q - y).abs().mean(),
                "td_error": (q - y)[None], "q": q[None], "target": y}
        return info, w

    def _project(self, y, w, refit) -> Tuple[float, int, torch.Tensor]:
        """The projection's full-batch steps: (last loss, steps taken, last weights)."""
        prev, steps = None, 0
        for t in range(self.cfg.max_project_steps):
            pred = self.q(self.inputs).reshape(-1)
            if refit is not None and t > 0 and t % self.cfg.weight_refresh_every == 0:
                w = refit(pred.detach(), y)
            err = F.smooth_l1_loss(pred, y, reduction="none", beta=1.0) if self.cfg.huber else (pred - y) ** 2
            loss = (w * err).mean()
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            steps += 1
            value = loss.item()
            if self._stop(t, value, prev):
                break
            prev = value
        return value, steps, w

    def state_dict(self) -> dict:
        return {"q": self.q.state_dict(), "opt": self.opt.state_dict(), "rtol_latched": self.rtol_latched}

    def load_state_dict(self, state: dict) -> None:
        self.q.load_state_dict(state["q"])
        self.opt.load_state_dict(state["opt"])
        self.rtol_latched = bool(state["rtol_latched"])
        self.table = self._fit_table()
