"""Collect run directories into tidy tables. Never crashes on a bad run: it is listed
with the reason and skipped; a run with sound evaluations but a damaged train.csv is
reported from its evaluations and says what it lacks (``Run.notes``: "partly read")."""
from __future__ import annotations

import hashlib
import json
import re
import time
from datetime import datetime
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Iterable, List, Optional

import pandas as pd
import yaml

# A run whose files have not changed for this long while it says "running" is stale.
STALE_AFTER_S = 30 * 60
# A running run's heartbeat (run.json, every 30 s while it trains) older than this: stopped.
STOPPED_AFTER_S = 120
EVAL_COLUMNS = ["step", "task", "episodes", "return_mean", "return_std", "success_rate"]


@dataclass
class Run:
    path: Path
    info: dict
    config: dict            # the identity of the run's configuration (seed and reporting knobs removed)
    config_id: str          # runs pooled over seeds share it
    status: str             # running | finished | failed | stale
    eval: pd.DataFrame
    train: Optional[pd.DataFrame] = None
    label: Dict[str, str] = field(default_factory=dict)
    notes: List[str] = field(default_factory=list)  # what of the run could not be read (its train.csv)
    overrides: Optional[List[str]] = None  # its command's (.hydra/overrides.yaml); None without the file


@dataclass
class Skipped:
    path: Path
    reason: str


def orphan_dirs(paths: Iterable[Path]) -> List[Path]:
    """Folders that hold a run's logs or Hydra files but no run.json: damaged, and listed."""
    found = set()
    for p in map(Path, paths):
        if p.is_dir():
            for marker in ("eval.csv", ".hydra/config.yaml"):
                for f in p.rglob(marker):
                    run = f.parent if marker == "eval.csv" else f.parent.parent
                    if not (run / "run.json").is_file():
                        found.add(run.resolve())
    return sorted(found)


def find_run_dirs(paths: Iterable[Path]) -> List[Path]:
    found = set()
    for p in map(Path, paths):
        if (p / "run.json").is_file():
            found.add(p.resolve())
        elif (p / "runs.txt").is_file():  # a sweep folder: the runs its jobs recorded
            listed = (p / "runs.txt").read_text().split()
            found.update(Path(r).resolve() for r in listed if Path(r, "run.json").is_file())
        elif p.is_dir():
            found.update(r.parent.resolve() for r in p.rglob("run.json"))
    return sorted(found)


def _identity(cfg: dict) -> dict:
    from discor_platform.rundir import identity

    ident = identity(cfg)
    ident.pop("seed", None)
    return ident


def run_status(path: Path, info: dict) -> str:
    status = info.get("status", "running")
    if status == "running" and info.get("heartbeat"):  # a live run beats every HEARTBEAT_S
        try:
            beat = datetime.strptime(str(info["heartbeat"]), "%Y-%m-%dT%H:%M:%S%z").timestamp()
        except ValueError:
            beat = None
        if beat is not None:
            return "stopped" if time.time() - beat > STOPPED_AFTER_S else "running"
    if status == "running":
        newest = max((p.stat().st_mtime for p in path.iterdir() if p.is_file()), default=0.0)
        if time.time() - newest > STALE_AFTER_S:
            return "stale"
    return status


def log_file(run: Path, name: str) -> Path:
    """A run's CSV, or its compressed copy in a results record (analysis/record.py: .xz; .gz
    in older records). pandas reads each by its suffix."""
    for path in (run / name, run / f"{name}.xz", run / f"{name}.gz"):
        if path.is_file():
            return path
    return run / name


def load_run(path: Path) -> Run:
    info = json.loads((path / "run.json").read_text())
    cfg_path = path / ".hydra" / "config.yaml"
    if not cfg_path.is_file():
        raise ValueError("no .hydra/config.yaml")
    cfg = yaml.safe_load(cfg_path.read_text())  # saved resolved: plain YAML, fast to read
    ident = _identity(cfg)
    config_id = hashlib.sha1(json.dumps(ident, sort_keys=True, default=str).encode()).hexdigest()[:10]
    eval_path = log_file(path, "eval.csv")
    if not eval_path.is_file() or eval_path.stat().st_size == 0:
        raise ValueError("no eval.csv yet")
    ev = pd.read_csv(eval_path, dtype={"task": str}, on_bad_lines="error")
    missing = set(EVAL_COLUMNS) - set(ev.columns)
    if missing:
        raise ValueError(f"eval.csv lacks columns {sorted(missing)}")
    if ev.empty:
        raise ValueError("eval.csv has a header and no rows yet (killed before its first evaluation)")
    _numbers(ev, "eval.csv", [c for c in ev.columns if c != "task"])
    # A multi-task run's derived mean-over-tasks row: the aggregates recompute it.
    ev = ev[ev["task"].astype(str) != "mean"].reset_index(drop=True)
    train, notes = None, []
    try:
        train = _read_train(log_file(path, "train.csv"))
    except Exception as err:  # the evaluations stand on their own: report them, say what is missing
        notes.append(f"train.csv unreadable ({type(err).__name__}: {err}): its evaluations are reported, "
                     "its training curves and DisCor diagnostics are not")
    overrides = _overrides(path)
    env = _env_label(str(info.get("env") or cfg["env"]["name"]), overrides or [])
    if env == "tree":  # each depth of the tree MDP is its own MDP: its own panel, never pooled
        env = f"tree_depth{cfg['env']['depth']}"
    label = {"experiment": str(cfg.get("experiment") or "default"), "suite": str(cfg["env"]["suite"]),
             "env": env, "algo": str(info.get("algo") or cfg["algo"]["name"]),
             "weighting": str(cfg["algo"]["weighting"]["name"]), "seed": str(cfg["seed"])}
    return Run(path, info, ident, config_id, run_status(path, info), ev, train, label, notes, overrides)


def _overrides(path: Path) -> Optional[List[str]]:
    try:
        return [str(o) for o in yaml.safe_load((path / ".hydra" / "overrides.yaml").read_text()) or []]
    except (OSError, yaml.YAMLError):
        return None


def _env_label(env: str, overrides: List[str]) -> str:
    """run.json's env, with the task, game or id its command gave the env (rundir.env_label),
    which runs.json of runs made before that was named lacks: its seeds pool with later ones."""
    from discor_platform.rundir import env_label

    suffix = env_label("", overrides)
    return env if not suffix or env.endswith(suffix) else env + suffix


def _numbers(frame: pd.DataFrame, name: str, columns) -> None:
    """Columns to numbers in place; a value that is not one names its file and line."""
    for col in columns:
        values = pd.to_numeric(frame[col], errors="coerce")
        bad = frame[col].notna() & values.isna()
        if bad.any():
            line = int(bad.to_numpy().nonzero()[0][0]) + 2  # + the header, 1-based
            raise ValueError(f"{name} line {line}: {col}={frame[col][bad].iloc[0]!r} is not a number")
        frame[col] = values


def _read_train(path: Path) -> Optional[pd.DataFrame]:
    if not path.is_file() or path.stat().st_size == 0:
        return None
    train = pd.read_csv(path, on_bad_lines="error")
    if "step" not in train.columns:
        raise ValueError("no step column")
    _numbers(train, "train.csv", train.columns)
    return train


def collect(paths: Iterable[Path]):
    runs, skipped = [], []
    for path in find_run_dirs(paths):
        try:
            runs.append(load_run(path))
        except Exception as err:  # a damaged or half-written run must not stop the report
            skipped.append(Skipped(path, f"{type(err).__name__}: {err}"))
    skipped += [Skipped(p, "no run.json (a damaged run, or not a run directory)") for p in orphan_dirs(paths)]
    return runs, skipped


def differences(runs: List[Run]) -> Dict[str, Dict[str, object]]:
    """Per configuration id, the identity keys (and its values) that differ from the other
    configurations of the same env and algo (those are never pooled)."""
    by_pair: Dict[tuple, Dict[str, dict]] = {}
    for r in runs:
        by_pair.setdefault((r.label["env"], r.label["algo"]), {})[r.config_id] = r.config
    out = {}
    for configs in by_pair.values():
        keys = sorted({k for c in configs.values() for k in c})
        varying = [k for k in keys if _varies(k, configs.values())]
        # The weighting's name first; its other fields only where they vary between runs of
        # the same weighting (different weightings have different fields, which says nothing).
        varying.sort(key=lambda k: k != WEIGHTING_KEY)
        for cid, c in configs.items():
            shown = varying
            if WEIGHTING_KEY in varying:  # a weighting's own fields: only where they vary within it
                same = [o for o in configs.values() if o.get(WEIGHTING_KEY) == c.get(WEIGHTING_KEY)]
                shown = [k for k in varying if not k.startswith("algo.weighting.") or k == WEIGHTING_KEY
                         or _varies(k, same)]
            out[cid] = {("weighting" if k == WEIGHTING_KEY else k): c.get(k) for k in shown}
    return out


WEIGHTING_KEY = "algo.weighting.name"


def _varies(key: str, configs) -> bool:
    return len({json.dumps(c.get(key), default=str) for c in configs}) > 1


def run_dir_hash(path: Path) -> str:
    """The hash of a run directory's name (``sac-1be212c7`` -> ``1be212c7``), '' without one."""
    name = Path(path).parent.name
    return name.rsplit("-", 1)[1] if re.fullmatch(r".+-[0-9a-f]{8}", name) else ""


def config_names(runs: List[Run]) -> Dict[str, str]:
    """A readable, unique name per configuration: the experiment where runs of several are
    compared, the algo, what differs (four keys at most, then the run directory's hash, which
    finds its runs on disk)."""
    algo = {r.config_id: r.label["algo"] for r in runs}
    experiment = {r.config_id: r.label["experiment"] for r in runs}
    where, env = {}, {r.config_id: r.label["env"] for r in runs}
    for r in sorted(runs, key=lambda r: str(r.path)):
        where.setdefault(r.config_id, run_dir_hash(r.path) or r.config_id[:6])
    # One hash on several envs is one design (one name, one colour); two configurations of one
    # env sharing a hash (a preset edited between seeds) get their config ids too.
    pairs = [(env[cid], h) for cid, h in where.items()]
    where = {cid: f"{h}/{cid[:6]}" if pairs.count((env[cid], h)) > 1 else h for cid, h in where.items()}
    names = {}
    for cid, diff in differences(runs).items():
        diff = dict(diff)
        prefix = ""
        if "experiment" in diff:  # runs of several experiments compared: each says which
            diff.pop("experiment")
            prefix = f"{experiment[cid]}: "
        shown = ", ".join(f"{k}={v}" for k, v in list(diff.items())[:4])
        if len(diff) > 4:
            shown += f", ... #{where[cid]}"
        names[cid] = prefix + (f"{algo[cid]} [{shown}]" if shown else algo[cid])
    return names


def extra_metrics(runs: List[Run]) -> List[str]:
    """Numeric eval.csv columns beyond the standard ones (e.g. the tabular suite's
    normalized_return, value_error): plotted like the return, without special cases."""
    extra = []
    for r in runs:
        for col in r.eval.columns:
            if col not in EVAL_COLUMNS and col not in extra and pd.api.types.is_numeric_dtype(r.eval[col]):
                extra.append(col)
    return extra


def tidy_eval(runs: List[Run]) -> pd.DataFrame:
    names = config_names(runs)
    extra = extra_metrics(runs)
    frames = []
    for r in runs:
        ev = r.eval.reindex(columns=EVAL_COLUMNS + extra).copy()
        for k, v in r.label.items():
            ev[k] = v
        ev["seed"] = int(r.label["seed"])
        ev["config_id"], ev["config"] = r.config_id, names[r.config_id]
        ev["status"], ev["run_dir"] = r.status, str(r.path)
        frames.append(ev)
    cols = ["experiment", "suite", "env", "config", "algo", "weighting", "seed", "task", "step", "episodes",
            "return_mean", "return_std", "success_rate", *extra, "status", "config_id", "run_dir"]
    return pd.concat(frames, ignore_index=True)[cols] if frames else pd.DataFrame(columns=cols)


def tidy_train(runs: List[Run]) -> pd.DataFrame:
    names = config_names(runs)
    frames = []
    for r in runs:
        if r.train is None:
            continue
        tr = r.train.copy()
        tr["env"], tr["config"] = r.label["env"], names[r.config_id]
        tr["seed"], tr["config_id"] = int(r.label["seed"]), r.config_id
        frames.append(tr)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
