"""The verdicts of results/README.md, by the rule written at its top (never typed by hand):
`python results/verdicts.py > results/verdicts.md`. Each row of the record is a list of the
orderings the paper's claim states, each judged from per-seed values by Welch's t interval of the
difference (analysis/compare.py); the row's verdict follows from the outcomes. Runs are chosen by
their configuration values (their .hydra/config.yaml), not by report labels."""
from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, List, Optional

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from discor_platform.analysis.compare import censored_slower, welch  # noqa: E402
from discor_platform.analysis.solve import solved_at  # noqa: E402
from record_runs import DISCOR, FQI, K0, MDPS, ORACLE, _matches, per_seed, runs_of, w  # noqa: E402
from replication_table import replication  # noqa: E402


@dataclass
class Ordering:
    text: str            # "DisCor > uniform"
    exp: str
    a: dict
    op: str              # '>', '<', '>=', 'bound', 'slower'
    b: Optional[dict]    # None: against 0 (or the bound's level)
    metric: str
    stat: str
    envs: List[str]
    ours: bool = False   # a diagnostic ordering the paper does not state: not part of the verdict
    level: float = 0.0   # 'bound': the level the interval must clear
    exp_b: Optional[str] = None  # B's runs from another experiment (default: exp)

    def judge(self):
        if self.op == "slower":
            return self._judge_censored()
        va = per_seed(self.exp, self.a, self.metric, self.stat, self.envs)
        vb = per_seed(self.exp_b or self.exp, self.b, self.metric, self.stat, self.envs) if self.b is not None else None
        if len(va) == 0 or (vb is not None and len(vb) == 0):
            self.outcome = "not run"
            return "| " + self.text + " | " + self.describe() + " | — | — | — | not run |"
        d = welch(va - self.level if self.op == "bound" else va, vb)
        outcome = d.outcome(">" if self.op == "bound" else self.op)
        b_cell = f"{vb.mean():.2f} (n={len(vb)})" if vb is not None else f"{self.level:g}"
        diff = f"{d.diff + self.level:.2f} [{d.lo + self.level:.2f}, {d.hi + self.level:.2f}]" if self.op == "bound" \
            else f"{d}"
        self.outcome = outcome
        return f"| {self.text} | {self.describe()} | {va.mean():.2f} (n={len(va)}) | {b_cell} | {diff} | {outcome} |"

    def _judge_censored(self):
        def iters(selector):
            out = []
            for r in runs_of(self.exp):
                if _matches(r, selector) and str(r.config.get("env.depth")) == self.envs[0]:
                    ev = r.eval[r.eval[self.metric].notna()].sort_values("step")
                    out.append(solved_at(ev["step"].to_numpy(), ev[self.metric].to_numpy(float), ">=", 0.9))
            return out
        a, b = iters(self.a), iters(self.b)
        if not a or not b:
            self.outcome = "not run"
            return f"| {self.text} | {self.describe()} | — | — | — | not run |"
        c = censored_slower(a, b)
        self.outcome = c.outcome()

        def fmt(x):  # the median with never counted as beyond the budget, and how many solved
            x = np.asarray(x, float)
            med = np.median(np.minimum(x, 301))
            return f"{'>300' if med > 300 else f'{med:.0f}'} ({np.isfinite(x).sum()}/{len(x)} solved)"
        return f"| {self.text} | {self.describe()} | {fmt(a)} | {fmt(b)} | p = {c.p_slower:.3f} | {self.outcome} |"

    def describe(self) -> str:
        what = {"final": "final", "mean": "mean over iterations", "late": f"mean over k >= {K0}"}[self.stat]
        where = "mean over 8 MDPs" if len(self.envs) == 8 else ", ".join(self.envs)
        if self.op == "slower":
            return (f"iterations until normalized_return stays >= 0.9, depth {self.envs[0]}"
                    + (" (ours)" if self.ours else ""))
        return f"{self.metric}, {what}, {where}" + (" (ours)" if self.ours else "")


@dataclass
class Row:
    number: str
    claim: str
    orderings: List[Ordering]
    as_stated: Optional[str] = None  # why the row does not test the claim as stated
    notes: List[str] = field(default_factory=list)

    def verdict(self) -> str:
        if all(o.ours for o in self.orderings):
            return "no verdict: a sensitivity row of ours, not a claim of the paper"
        stated = [o for o in self.orderings if not o.ours and o.outcome != "not run"]
        held = [o for o in stated if o.outcome == "holds"]
        contradicted = [o for o in stated if o.outcome == "contradicted"]
        if not stated:
            v = "not run"
        elif len(held) == len(stated):
            v = "reproduced"
        elif held:
            v = "partly"
        else:
            v = "not reproduced"
        summary = f"{v} ({len(held)} of {len(stated)} stated orderings hold, {len(contradicted)} contradicted)"
        return (f"not tested as stated: {self.as_stated}; by the orderings alone, {summary}" if self.as_stated
                else summary)


def _exact(entropy: float) -> Callable[..., Ordering]:
    def o(text, a, op, b, metric="normalized_return_smoothed", stat="final", envs=MDPS, **kw):
        a = {**a, "algo.alpha": entropy}
        b = {**b, "algo.alpha": entropy} if b is not None else None
        return Ordering(f"{text} (entropy {entropy})", "tabular_exact", a, op, b, metric, stat, envs, **kw)
    return o


def rows() -> List[Row]:
    out = []
    r1, r2, r3, r5, r7 = [], [], [], [], []
    for e in (0.01, 0.1):
        o = _exact(e)
        r1 += [o("oracle >= DisCor", ORACLE, ">=", DISCOR),
               o("DisCor > replay", DISCOR, ">", w("replay")), o("DisCor > uniform", DISCOR, ">", w("uniform")),
               o("DisCor > PER", DISCOR, ">", w("per")),
               o("replay > on-policy", w("replay"), ">", w("onpolicy")),
               o("uniform > on-policy", w("uniform"), ">", w("onpolicy")),
               o("PER > on-policy", w("per"), ">", w("onpolicy")),
               o("DisCor (Delta_0 from the reward bound) > uniform",
                 {**DISCOR, "algo.weighting.delta_init": "reward_bound"}, ">", w("uniform"), ours=True),
               o("DisCor (tau_rule=mean_exponent) > uniform",
                 {**DISCOR, "algo.weighting.tau_rule": "mean_exponent"}, ">", w("uniform"), ours=True)]
        for name, sel in (("DisCor", DISCOR), ("oracle", ORACLE)):
            for other in ("onpolicy", "replay"):
                r2.append(o(f"E_k: {name} < {other}", sel, "<", w(other), metric="value_error"))
        for env in ("grid16smoothsparse", "grid16randomsparse"):
            r3.append(o("uniform > PER", w("uniform"), ">", w("per"), stat="mean", envs=[env]))
        r3.append(o("uniform > PER, the 6 other MDPs", w("uniform"), ">", w("per"), stat="mean",
                    envs=[m for m in MDPS if m not in ("grid16smoothsparse", "grid16randomsparse")], ours=True))
        r5 += [o("corr(d^pi, change of |Q - Q*|) < 0 for on-policy", w("onpolicy"), "<", None,
                 metric="corr_visitation_value_error_change", stat="mean"),
               o("on-policy's corr below uniform's", w("onpolicy"), "<", w("uniform"),
                 metric="corr_visitation_value_error_change", stat="mean"),
               o("corr(d^pi, Bellman error after the update) < 0 for on-policy", w("onpolicy"), "<", None,
                 metric="corr_visitation_bellman_error", stat="mean", ours=True)]
        r7 += [o(f"Delta_k >= |Q_k - Q*| on {env}", DISCOR, "bound", None, metric="delta_covers_frac", stat="late",
                 envs=[env], level=0.95) for env in MDPS]
    out.append(Row("1", "Tabular exact, final smoothed normalised return: oracle >= DisCor > replay, uniform, PER "
                        "> on-policy (Fig. 5, 9)", r1))
    three = ["grid16randomobs", "grid16randomsparse", "cliffwalk"]
    eta = _exact(0.01)
    out.append(Row("1 (eta)", "Sensitivity of row 1 to the temperature's rate eta (per FQI iteration; the paper gives "
                              "none for the tabular runs): DisCor against uniform on 3 MDPs",
                   [eta(f"DisCor, eta = {rate} > uniform", {**DISCOR, "algo.weighting.tau_rate": rate}, ">",
                        w("uniform"), envs=three, ours=True) for rate in (0.005, 0.05, 0.5)]))
    # the rtol latch off (every fit runs until its own rtol or 300 steps), on the subset it was run on
    unlatched = {"algo.legacy_rtol_latch": False, "algo.network": "mlp"}
    off = lambda sel: {**sel, **unlatched}  # noqa: E731
    latch = []
    for e in (0.01,):
        def lo(text, a, op, b, exp_b=None, e=e):
            return Ordering(f"{text} (entropy {e})", "tabular_latch_off", {**a, "algo.alpha": e}, op,
                            {**b, "algo.alpha": e}, "normalized_return_smoothed", "final", three, ours=True,
                            exp_b=exp_b)
        latch += [lo("latch off: oracle >= DisCor", off(ORACLE), ">=", off(DISCOR)),
                  lo("latch off: DisCor > uniform", off(DISCOR), ">", off(w("uniform"))),
                  lo("latch off: oracle > uniform", off(ORACLE), ">", off(w("uniform"))),
                  lo("uniform: latch off > latched", off(w("uniform")), ">", w("uniform"), exp_b="tabular_exact"),
                  lo("DisCor: latch off > latched", off(DISCOR), ">", DISCOR, exp_b="tabular_exact"),
                  lo("oracle: latch off > latched", off(ORACLE), ">", ORACLE, exp_b="tabular_exact")]
    out.append(Row("1 (latch off)", "Sensitivity of row 1 to Fu et al.'s rtol latch (on in every other row, as in "
                                    "their code): with it off each fit runs to its own rtol or 300 Adam steps; "
                                    "uniform, DisCor and the oracle on 3 MDPs at entropy 0.01", latch))
    out.append(Row("2", "Value error E_k falls for DisCor and the oracle, stalls for on-policy and replay "
                        "(Fig. 4, 11, 12): final E_k lower", r2))
    out.append(Row("3", "PER is slow on the sparse-reward grids (captions of Figs. 11, 12): its normalised return, "
                        "averaged over the iterations, below uniform's", r3))
    mot = lambda text, a, b: Ordering(text, "tabular_motivation", {**a, "algo.alpha": 0.01}, "<",  # noqa: E731
                                      {**b, "algo.alpha": 0.01}, "value_error", "final", ["grid16randomobs"])
    tab = {"algo.legacy_rtol_latch": True, "algo.network": "tabular"}
    out.append(Row("4", "Fig. 3 (grid16randomobs, entropy 0.01): on-policy and replay stall with the MLP; Unif(s, a) "
                        "and the tabular representation reduce E_k", [
        mot("E_k: Unif(s,a) MLP < on-policy MLP", w("uniform"), w("onpolicy")),
        mot("E_k: Unif(s,a) MLP < replay MLP", w("uniform"), w("replay")),
        mot("E_k: on-policy tabular < on-policy MLP", {"algo.weighting.name": "onpolicy", **tab}, w("onpolicy")),
        mot("E_k: replay tabular < replay MLP", {"algo.weighting.name": "replay", **tab}, w("replay"))]))
    out.append(Row("5", "Section 2: on-policy data gives no corrective feedback: visitation uncorrelated with, or "
                        "opposite to, the reduction of the value error", r5))
    tree = []
    for oracle, ours, name in ((ORACLE, False, "the oracle"),
                               ({**ORACLE, "algo.weighting.tau_rule": "mean_exponent"}, True,
                                "the oracle with tau = mean exponent (the record's earlier rule)")):
        for depth in ("6", "7", "8"):
            for slow in ("onpolicy", "replay"):
                tree.append(Ordering(f"{slow} slower than {name}", "tabular_tree", {**FQI, "algo.weighting.name": slow},
                                     "slower", oracle, "normalized_return", "final", [depth], ours=ours))
    out.append(Row("6", "Theorem 2.1 (tree MDP): without corrective feedback the iterations needed grow exponentially "
                        "with depth; with the oracle's distribution they do not", tree))
    out.append(Row("7", "Theorem 3.2: Delta_k bounds |Q_k - Q*| for k >= k0 (here: coverage under d^pi_k, the mean "
                        f"over k >= {K0}, above 0.95)", r7,
                   notes=["Theorem 3.2's additive term sum_i gamma^(k-i) alpha_i is not added: this tests the "
                          "stricter Delta_k >= |Q_k - Q*|"]))
    samp = lambda text, a, b: Ordering(text, "tabular_sampled", {"algo.weighting.name": a, "algo.alpha": 0.1}, ">",  # noqa: E731
                                       {"algo.weighting.name": b, "algo.alpha": 0.1}, "normalized_return_smoothed",
                                       "final", ["grid16randomobs"])
    out.append(Row("8", "Tabular sampled mode: DisCor > PER, uniform (Fig. 5, 10); at entropy 0.1 on grid16randomobs, "
                        "the one MDP where sampled FQI learns here", [samp("DisCor > uniform", "discor", "uniform"),
                                                                       samp("DisCor > PER", "discor", "per")]))
    gym = lambda exp, text, a, op, b: Ordering(text, exp, {"algo.weighting.name": a}, op,  # noqa: E731
                                               {"algo.weighting.name": b}, "return_mean", "final", ["halfcheetah"])
    out.append(Row("9", "Gym MuJoCo with reward noise N(0, 1): DisCor > SAC, PER (Fig. 15); clean rewards comparable",
                   [gym("gym_noisy", "noisy: DisCor-SAC > SAC", "discor", ">", "uniform"),
                    gym("gym_noisy", "noisy: DisCor-SAC > PER-SAC", "discor", ">", "per"),
                    gym("gym", "clean: DisCor-SAC >= SAC", "discor", ">=", "uniform"),
                    Ordering("Delta >= |Q - G| (Monte Carlo, the earlier check: the deterministic policy's "
                             "returns, truncated tails), noisy", "gym_noisy", {"algo.weighting.name": "discor"},
                             "bound", None, "mc_delta_covers_frac", "final", ["halfcheetah"], ours=True, level=0.95)],
                   as_stated="100k of the paper's 1M environment steps (10%, under the rule's 25%), HalfCheetah only"))
    return out


def main() -> None:
    out = ["# Verdicts of the results record", "",
           "Generated by `python results/verdicts.py` from the record's run files, by the rule at the top of "
           "[README.md](README.md): per ordering, the per-seed statistic (for \"mean over 8 MDPs\", each seed's "
           "mean over the MDPs), A's and B's means, Welch's 95% t interval of A - B (for a bound, the one-sample "
           "t interval of the coverage against its level; for the tree, the exact one-sided permutation test of "
           "the rank sums, censored at 300 iterations), and the outcome. Rows marked (ours) are diagnostics "
           "the paper does not state; they do not enter the verdict.", ""]
    for row in rows():
        lines = [o.judge() for o in row.orderings]
        out += [f"## Row {row.number}: {row.claim}", "", f"**Verdict: {row.verdict()}**", ""]
        out += [f"- {n}" for n in row.notes] + ([""] if row.notes else [])
        out += ["| ordering | statistic | A | B | A - B [95% CI] | outcome |",
                "|---|---|---|---|---|---|"] + lines + [""]
    out += replication()
    print("\n".join(out))


if __name__ == "__main__":
    main()
