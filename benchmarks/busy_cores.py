"""Two runs on one machine, the second started while the first trains: SAC learning steps
(HalfCheetah sizes, 256x256, batch 256, fp32) per second of each while both run, under three
rules for their torch threads (threads.py), alternated over N repeats (medians):

  old      every core the process may use (the rule before threads.py)
  new      the cores other processes are not keeping busy at the start, fixed for the run
           (what a deterministic convolutional run does)
  governed new, and both follow the load while they train (threads.Governor: the default for
           MLP agents; convolutional ones with deterministic=false)

The first run starts alone, so every rule gives it every core at first.

    python benchmarks/busy_cores.py [--repeats 3] [--seconds 12]

Writes benchmarks/out/busy_cores.json.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RULES = ("old", "new", "governed")


def child(rule: str, seconds: float) -> None:
    import torch

    from discor_platform import threads

    n, cpus = threads.cores(), sorted(os.sched_getaffinity(0))
    chosen = n if rule == "old" else threads.free_cores(threads.busy_cores(cpus), n)
    torch.set_num_threads(chosen)
    governor = threads.Governor(chosen, cpus) if rule == "governed" else None
    sys.path.insert(0, str(HERE))
    import update_speed

    update_speed.register()
    step, _ = update_speed.build("sac", "fp32", False, 1)
    for _ in range(3):
        step()
    print("ready", flush=True)
    stamps, seen, t_end = [], [chosen], time.time() + seconds
    while time.time() < t_end:
        if governor is not None:
            governor.tick()
            if governor.threads != seen[-1]:
                seen.append(governor.threads)
        step()
        stamps.append(time.time())
    print(json.dumps({"threads": "->".join(map(str, seen)), "stamps": stamps}), flush=True)


def _spawn(rule: str, seconds: float) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, __file__, "--child", rule, "--seconds", str(seconds)],
                            stdout=subprocess.PIPE, text=True)


def pair(rule: str, seconds: float) -> dict:
    """Updates/s of each run over the window in which both trained."""
    first = _spawn("governed" if rule == "governed" else "new", 3 * seconds)  # alone: every core at first
    assert first.stdout.readline().strip() == "ready"
    time.sleep(1.0)
    second = _spawn(rule, seconds)
    a, b = (json.loads(p.communicate()[0].splitlines()[-1]) for p in (second, first))
    lo, hi = a["stamps"][0], a["stamps"][-1]  # the second run's learning window

    def rate(s):
        return sum(lo <= t <= hi for t in s["stamps"]) / (hi - lo)

    return {"first": rate(b), "second": rate(a), "first_threads": b["threads"], "second_threads": a["threads"]}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seconds", type=float, default=12.0)
    p.add_argument("--child", choices=RULES)
    a = p.parse_args()
    if a.child:
        return child(a.child, a.seconds)
    results = {rule: [] for rule in RULES}
    for rep in range(a.repeats):
        for rule in RULES:
            r = pair(rule, a.seconds)
            results[rule].append(r)
            print(f"repeat {rep} {rule} rule: first run {r['first']:.1f} updates/s ({r['first_threads']} threads), "
                  f"second {r['second']:.1f} ({r['second_threads']} threads)", flush=True)
    summary = {rule: {k: statistics.median(r[k] for r in rs) for k in ("first", "second")}
               for rule, rs in results.items()}
    for rule in summary:
        summary[rule]["both"] = summary[rule]["first"] + summary[rule]["second"]
    for rule in ("new", "governed"):
        summary[f"ratio_both_{rule}_vs_old"] = summary[rule]["both"] / summary["old"]["both"]
    print(json.dumps(summary))
    out = HERE / "out"
    out.mkdir(exist_ok=True)
    (out / "busy_cores.json").write_text(json.dumps({"summary": summary, "raw": results}, indent=2))


if __name__ == "__main__":
    main()
