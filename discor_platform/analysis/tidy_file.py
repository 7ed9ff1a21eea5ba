"""The report's tidy evaluation table on disk: ``evaluations.csv``, or for a committed record
``evaluations/<env>.csv.gz`` (one gzip file per environment, so no file of a large sweep grows
past a few MB; the record keeps every run's logs as well). ``read_evaluations`` reads either."""
from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import pandas as pd

PLAIN, SHARDS = "evaluations.csv", "evaluations"
# 4 significant digits: the runs' own logs keep full precision
FLOAT_FORMAT = "%.4g"


def shard_name(env: str) -> str:
    """A file name for an environment's label (labels are plain names, but a user's env.id may hold a '/')."""
    return re.sub(r"[^A-Za-z0-9._-]", "_", str(env)) + ".csv.gz"


def write_evaluations(table: pd.DataFrame, out: Path, compress: bool) -> Path:
    """Write ``table`` (run_dir made relative to ``out``: no machine's paths) and remove the other form."""
    out = Path(out)
    table = table.assign(run_dir=table["run_dir"].map({p: os.path.relpath(p, out) for p in table["run_dir"].unique()}))
    for stale in (out / "evaluations.csv.gz", out / (SHARDS if not compress else PLAIN)):  # earlier forms
        if stale.is_dir():
            shutil.rmtree(stale)
        else:
            stale.unlink(missing_ok=True)
    if not compress:
        table.to_csv(out / PLAIN, index=False, float_format=FLOAT_FORMAT)
        return out / PLAIN
    folder = out / SHARDS
    shutil.rmtree(folder, ignore_errors=True)  # shards of vanished environments go too
    folder.mkdir()
    names = {}
    for env, part in table.groupby("env", sort=True):
        name = shard_name(env)
        if name in names:
            raise ValueError(f"environments {names[name]!r} and {env!r} share the file name {name}")
        names[name] = env
        part.to_csv(folder / name, index=False, float_format=FLOAT_FORMAT,
                    compression={"method": "gzip", "mtime": 0})  # mtime 0: the same bytes every time
    return folder


def read_evaluations(report_dir: Path) -> pd.DataFrame:
    """The tidy table of a report folder, whichever form it was written in."""
    report_dir = Path(report_dir)
    if (report_dir / PLAIN).is_file():
        return pd.read_csv(report_dir / PLAIN, dtype={"task": str})
    shards = sorted((report_dir / SHARDS).glob("*.csv.gz"))
    if not shards:
        raise FileNotFoundError(f"{report_dir} holds no {PLAIN} and no {SHARDS}/*.csv.gz")
    return pd.concat([pd.read_csv(p, dtype={"task": str}) for p in shards], ignore_index=True)
