"""What every online training distribution is (the protocol of weighting/__init__.py), with its
defaults: a distribution from outside the package derives from ``Weighting`` (or from one of
ours, e.g. ``Uniform``) and is built, like ours, by its ``build``. Exact mode's are
weighting/exact.py's ``ExactWeighting``."""
from __future__ import annotations

from typing import Dict

import numpy as np
import torch

# what a class can do that its subclasses do not inherit (Weighting.__init_subclass__)
CLAIMS = ("on_device", "fusable")


class Weighting:
    # What it needs and supports, read by config/validate.py before any compute. A need is
    # inherited; a "can" (on_device, fusable) is each class's own claim, False unless the class
    # itself says so (__init_subclass__): a subclass that changes the weights may break it.
    sources = ("online",)   # trainer.source it runs under (a plug-in's; the package's: its schema's)
    needs_model = False     # it reads a tabular MDP's exact model
    on_device = False       # replay/device.py can sample it on the learner's device
    fusable = False         # seeds= can train it for several seeds in one process
    keys = None             # the keys its yaml may hold besides _target_ and name (None: not checked)
    # What the loop reads of every distribution
    equal_weights = False   # all weights 1/B: the loop logs equal weights' statistics, uncomputed
    fuse = None             # classmethod(singles, agent) fusing K seeds' (agents/fused.py), or None
    error_values = None     # (obs, action) -> Delta(s, a): the Monte-Carlo check's error column
    error_table = None      # features -> Delta over a tabular MDP's (s, a), for its evaluator

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        for claim in CLAIMS:
            setattr(cls, claim, cls.__dict__.get(claim, False))

    @classmethod
    def check(cls, w, source: str) -> None:
        """Its own keys' ranges: ConfigError in one line (config/validate.py calls it before any compute)."""

    @classmethod
    def build(cls, cfg, **parts) -> "Weighting":
        """``parts``: agent, replay, total_steps, device, mdp (None off the tabular MDPs)."""
        return cls(cfg, **parts)

    def on_add(self, idx: np.ndarray) -> None:
        pass

    def sample(self, replay, batch_size: int, rng: np.random.Generator, step: int) -> np.ndarray:
        return replay.sample_uniform(rng, batch_size)

    def observe(self, idx, batch, info, agent, carry=None) -> Dict[str, torch.Tensor]:
        """``carry``: what this weighting's ``weights`` handed on in its Weighed (None if nothing)."""
        return {}

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass
