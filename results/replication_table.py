"""The replication table of verdicts.md: the record's runs re-run on this session's CPU
(results/replication) against the record's own."""
from __future__ import annotations

from typing import List

from record_runs import HERE, per_seed, runs_of, w

from discor_platform.analysis.compare import welch


def replication() -> List[str]:
    """Record runs re-run on this session's CPU (results/replication): each configuration's mean
    against the record's mean and its 95% t interval, and Welch's interval of the difference."""
    if not (HERE / "replication" / "runs").is_dir():
        return []
    cpus = sorted({f"{r.info['cpu']['model']} ({r.info['cpu']['torch_cpu_capability']})"
                   for r in runs_of("replication") if r.info.get("cpu")})
    out = ["## Replication on another CPU kind", "",
           f"The record's `tabular_exact` runs (recorded on a CPU that was not named) re-run by today's code on "
           f"{', '.join(cpus) or 'an unnamed CPU'} (`results/replication`); final smoothed normalised return and "
           "final value error, entropy 0.01. *consistent*: Welch's 95% interval of the difference contains 0; "
           "*inside*: the replication's mean lies in the record's 95% t interval (a zero-width interval, every seed "
           "at the same value, leaves any other value outside).", "",
           "| MDP | distribution | metric | record (n) [95% t] | replication (n) | replication - record [Welch 95%] | "
           "consistent | inside |", "|---|---|---|---|---|---|---|---|"]
    for env in ("grid16randomobs", "grid16randomsparse", "cliffwalk"):
        for m in ("uniform", "replay", "onpolicy"):
            for metric in ("normalized_return_smoothed", "value_error"):
                sel = {**w(m), "algo.alpha": 0.01}
                rec = per_seed("tabular_exact", sel, metric, "final", [env])
                rep = per_seed("replication", sel, metric, "final", [env])
                if not len(rec) or not len(rep):
                    continue
                d, one = welch(rep, rec), welch(rec)
                inside = one.lo <= rep.mean() <= one.hi
                consistent = d.outcome(">") == "unresolved"
                out.append(f"| {env} | {m} | {metric} | {rec.mean():.3f} ({len(rec)}) [{one.lo:.3f}, {one.hi:.3f}] | "
                           f"{rep.mean():.3f} ({len(rep)}) | {d} | {'yes' if consistent else 'no'} | "
                           f"{'inside' if inside else 'outside'} |")
    return out + [""]
