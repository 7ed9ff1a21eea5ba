"""What every figure of one report shares: short configuration labels, one colour per
configuration, and each environment's own x-axis unit."""
from __future__ import annotations

import re
from typing import Dict, Iterable, List

import matplotlib

matplotlib.use("Agg")
from matplotlib import colormaps  # noqa: E402

_NAME = re.compile(r"^(?:(?P<exp>[^:\[]+): )?(?P<algo>[^\[]+?)(?: \[(?P<inner>.*)\])?$")


def short_labels(configs: Iterable[str]) -> Dict[str, str]:
    """'fqi [weighting=per]' -> 'per'; 'fqi [weighting=discor, algo.weighting.exact_base=replay]'
    -> 'discor, exact_base=replay'; the algorithm stays only where the report holds several."""
    configs = sorted(set(configs))
    parsed = {c: _NAME.match(c) for c in configs}
    algos = {m.group("algo") if m else c for c, m in parsed.items()}
    out = {}
    for c, m in parsed.items():
        if m is None:
            out[c] = c
            continue
        parts = []
        for item in (m.group("inner") or "").split(", "):
            if not item:
                continue
            key, _, value = item.partition("=")
            parts.append(value if key == "weighting" else f"{key.rsplit('.', 1)[-1]}={value}" if value else key)
        inner = ", ".join(parts)
        algo, exp = m.group("algo"), f"{m.group('exp')}: " if m.group("exp") else ""  # config_names' experiment
        out[c] = exp + ((f"{algo}: {inner}" if inner else algo) if len(algos) > 1 else (inner or algo))
    if len(set(out.values())) < len(out):  # shortening merged two names: keep them whole
        return {c: c for c in configs}
    return out


def colours(configs: Iterable[str]) -> Dict[str, tuple]:
    """One colour per configuration, the same in every figure of a report."""
    configs = sorted(set(configs))
    cmap = colormaps["tab10" if len(configs) <= 10 else "tab20"]
    return {c: cmap(i % cmap.N) for i, c in enumerate(configs)}


def x_unit(suite: str, source: str) -> str:
    """The x axis of an environment's curves, in the experiment's own unit."""
    if source == "exact":
        return "FQI iterations"
    if suite == "atari":
        return "agent steps (4 frames each)"
    return "environment steps"


def plain(text: str) -> str:
    """A name as matplotlib should print it: a '$' of a config string (env.task='$x$') is a
    character, not the start of mathtext (which fails on an unknown command and took the whole
    report down)."""
    return text.replace("$", r"\$")


class Style:
    """Labels, colours and x units of one report (figures.py and panels.py read it)."""

    def __init__(self, configs: List[str], x_units: Dict[str, str]):
        self.label = {c: plain(name) for c, name in short_labels(configs).items()}
        self.colour, self.x_units = colours(configs), x_units

    def xlabel(self, env: str) -> str:
        return self.x_units.get(env, "environment steps")
