"""The dashboard's first table: per environment and configuration the final score with its
interval, and how it was made (command, budget, network, seeds), then what a good score is
and what the figures' quantities mean. Every string from a run is escaped."""
from __future__ import annotations

import html
from typing import Dict, List

import pandas as pd

from discor_platform import metrics as m

# What a reader needs to judge a score, per env label (the facts are in tests/test_learning.py
# and the envs' definitions), then per metric.
GOOD_SCORE = {
    "pendulum": "Pendulum: a random policy scores about -1200 to -1500; about -150 to -200 swings up and holds",
    "cartpole": "CartPole-v1: 500 is the maximum (every step balanced); a random policy scores about 22",
}
METRIC_MEANING = {
    "return_mean": "the undiscounted evaluation return (higher is better)",
    "success_rate": "the fraction of evaluation episodes that succeed (MetaWorld; 1 is every one)",
    "normalized_return": "(R − R_random) / (R_optimal − R_random): 1 is the optimal policy, 0 a random one",
    "value_error": "Σ d^π |Q − Q*|, the value error of the paper's analysis (lower is better)",
}
# Captions for what a reader cannot guess (mc_*: the Monte-Carlo check of the critics).
GLOSSARY = [
    (m.MC_Q_ABS_ERROR, "mean |Q(s, a) − G| over evaluation episodes of the policy the critic evaluates, G the "
                       "discounted return-to-go (SAC's with its entropy bonus, the soft value its critic learns): "
                       "the critic's true error, measured"),
    (m.MC_RETURN_TO_GO_MEAN, "the mean of those returns-to-go G"),
    (m.MC_DELTA_MEAN, "DisCor's error estimate Δ(s, a) on the same pairs"),
    (m.MC_DELTA_COVERS_FRAC, "Δ covers: the fraction of pairs with Δ ≥ |Q − G|, the paper's claim that Δ "
                             "upper-bounds the error"),
    (m.MC_DELTA_SPEARMAN, "Spearman: the rank correlation of Δ with |Q − G| (1: Δ orders the errors rightly)"),
    ("ESS", f"{m.WEIGHT_ESS}: the effective sample size of a batch's weights, (Σw)² / Σw², as a fraction of the batch "
            "(1: uniform)"),
    ("τ", "DisCor's temperature in its weights w ∝ exp(−γ Σ Δ̄(s′, a′) / τ): by default a moving average of the "
          "error model's estimates (App. H.2; algo.weighting.tau_rule and fixed_tau change it); in a performance "
          "profile, τ is the normalised score on the x axis"),
]


def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _command(run) -> str:
    """The run's command line without its seed (the seeds are their own column)."""
    from discor_platform.rundir import without_seed

    if run.overrides is None:
        return "(no .hydra/overrides.yaml)"
    return "python -m discor_platform " + " ".join(without_seed(run.overrides))


def setup(runs) -> Dict[tuple, dict]:
    """(env, configuration name) -> command, budget, network and seeds of its runs."""
    from discor_platform.analysis.collect import config_names
    from discor_platform.analysis.style import x_unit

    names, out = config_names(runs), {}
    for r in sorted(runs, key=lambda r: int(r.label["seed"])):
        key = (r.label["env"], names[r.config_id])
        unit = x_unit(r.label["suite"], str(r.config.get("trainer.source", "online")))
        row = out.setdefault(key, {"command": _command(r), "seeds": [],
                                   "budget": f"{int(r.config.get('trainer.total_steps', 0)):,} {unit}",
                                   "network": str(r.config.get("algo.hidden_sizes", "—"))})
        row["seeds"].append(int(r.label["seed"]))
    return out


def to_html(summ: pd.DataFrame, metric: str, how: Dict[tuple, dict]) -> str:
    if summ is None or summ.empty:
        return "<p>No finished evaluations yet.</p>"
    rows = []
    for r in summ.sort_values(["env", "config"], kind="stable").itertuples():  # as a reader looks them up
        partial = f" ({r.partial_runs} partial)" if r.partial_runs else ""
        interval = f"[{r.ci_low:.3g}, {r.ci_high:.3g}]" if r.n_seeds > 1 else "(n = 1, no interval)"
        h = how.get((r.env, r.config), {})
        seeds = ", ".join(map(str, h.get("seeds", [])))
        rows.append(f"<tr><td>{_e(r.env)}</td><td>{_e(r.config)}</td><td>{_e(f'{r.mean:.3g}')} {_e(interval)}</td>"
                    f"<td>{_e(f'{r.iqm:.3g}')}</td><td>{_e(r.n_seeds)}{_e(partial)}: {_e(seeds)}</td>"
                    f"<td>{_e(h.get('budget', ''))}</td><td>{_e(h.get('network', ''))}</td>"
                    f"<td><code>{_e(h.get('command', ''))}</code></td></tr>")
    good = [GOOD_SCORE[env] for env in sorted(set(summ["env"])) if env in GOOD_SCORE]
    meaning = METRIC_MEANING.get(metric, "")
    notes = f"<p class=\"note\"><b>{_e(metric)}</b>: {_e(meaning)}. " if meaning else "<p class=\"note\">"
    notes += " ".join(_e(g) + "." for g in good) + " Intervals: 95% bootstrap over seeds; IQM: interquartile mean.</p>"
    return (f'<table id="summary"><thead><tr><th>env</th><th>configuration</th><th>final {_e(metric)} '
            f"(mean [95% CI])</th><th>IQM</th><th>seeds</th><th>budget</th><th>network</th><th>command</th></tr>"
            f"</thead><tbody>{''.join(rows)}</tbody></table>{notes}")


def glossary_html(present: List[str]) -> str:
    """The glossary entries whose quantity the report shows (``present``: its metric names)."""
    discor = m.DISCOR_TAU1 in present
    present = set(present) | ({"ESS"} if m.WEIGHT_ESS in present else set()) | ({"τ"} if discor else set())
    shown = [(k, v) for k, v in GLOSSARY if k in present]
    return '<dl id="glossary">' + "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in shown) + "</dl>"
