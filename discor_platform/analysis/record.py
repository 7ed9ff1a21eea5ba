"""Copy runs' small files into a results record, so its report regenerates from them and any
run re-runs from its recorded overrides: run.json, .hydra/*.yaml, and eval.csv, train.csv
xz-compressed with their floats at 6 significant digits (eval.csv.xz, train.csv.xz: a 300-iteration
tabular run's logs shrink ~9x; the report reads these, gzipped ones or plain CSVs). Never checkpoints, replay or logs.
Absolute paths of this machine inside them (Hydra's cwd and output dir) become paths relative to
the working directory the runs were started from.

    python -m discor_platform.analysis.record results/runs/tabular_exact results/tabular_exact/runs
    python -m discor_platform.analysis.record --compact results/tabular_exact/runs   # an older record (.gz), in place
    python -m discor_platform.analysis.record --migrate results/tabular_exact/runs   # keys renamed since, in place
"""
from __future__ import annotations

import argparse
import gzip
import io
import lzma
import sys
from pathlib import Path
from typing import List, Optional

import numpy as np
import pandas as pd

from discor_platform.analysis.collect import find_run_dirs
from discor_platform.config.history import migrate
from discor_platform.storage import replace_atomically

SMALL_FILES = ("run.json", "eval.csv", "train.csv", ".hydra/config.yaml", ".hydra/overrides.yaml", ".hydra/hydra.yaml")


FLOAT_DIGITS = "%.6g"  # 6 significant digits: far below seed noise, and every figure and table prints fewer


def compact_csv(text: str) -> bytes:
    """A log as the record keeps it: xz (LZMA: a fifth smaller than gzip on these logs, and no
    timestamp: the same bytes every time), integral columns (steps, counts; float only where a
    cell is empty) written exactly, other floats at FLOAT_DIGITS.
    Applying it to its own output changes nothing; a log pandas cannot parse (a torn line) is kept
    as it is, for the report's reader to drop its damaged lines with a warning."""
    try:
        df = pd.read_csv(io.StringIO(text))
    except (ValueError, pd.errors.ParserError, pd.errors.EmptyDataError):
        return lzma.compress(text.encode())
    for col in df.columns[df.dtypes == np.dtype("float64")]:
        values = df[col].dropna()
        if len(values) and (values % 1 == 0).all() and values.abs().max() < 2 ** 53:
            df[col] = df[col].astype("Int64")
    out = df.to_csv(index=False, float_format=FLOAT_DIGITS, lineterminator="\n")
    return lzma.compress(out.encode())


def compact(dest: Path) -> int:
    """Rewrite a record's compressed logs (eval.csv / train.csv, .gz or .xz) in place as
    compact_csv writes them: name.csv.xz, a .gz removed once its .xz is whole. Plain CSVs are
    left alone: they are a live run's own logs, not a record's."""
    n = 0
    for path in sorted(p for p in dest.rglob("*.csv.[gx]z") if p.name.split(".csv")[0] in ("eval", "train")):
        if not (path.parent / "run.json").is_file():
            continue  # only a record's logs
        try:
            raw = path.read_bytes()
            text = (gzip.decompress(raw) if path.suffix == ".gz" else lzma.decompress(raw)).decode()
        except (OSError, EOFError, UnicodeDecodeError, lzma.LZMAError) as e:
            print(f"discor_platform.analysis.record: warning: {path} left as it is: not a readable log ({e})",
                  file=sys.stderr)
            continue
        target = path.with_suffix(".xz")  # eval.csv.gz -> eval.csv.xz
        data = compact_csv(text)
        if not target.is_file() or target.read_bytes() != data:
            replace_atomically(target, data)
        if path != target:
            path.unlink()
        n += 1
    return n


def record(source: Path, dest: Path, root: Path, finished_only: bool = False) -> int:
    """Copy every run below ``source`` (only the finished ones with ``finished_only``) to the
    same relative place below ``dest``."""
    import json

    source, root = source.resolve(), root.resolve()
    n = 0
    for run in find_run_dirs([source]):
        if finished_only:
            try:
                if json.loads((run / "run.json").read_text()).get("status") != "finished":
                    continue
            except (OSError, ValueError):
                continue
        target = dest / run.relative_to(source)
        for name in SMALL_FILES:
            src = run / name
            if not src.is_file():
                continue
            (target / name).parent.mkdir(parents=True, exist_ok=True)
            text = src.read_text().replace(f"{root}/", "").replace(str(root), ".")
            if name.endswith(".csv"):
                (target / f"{name}.xz").write_bytes(compact_csv(text))
            else:
                (target / name).write_text(text)
        n += 1
    return n


def main(argv: Optional[List[str]] = None) -> int:
    p = argparse.ArgumentParser(prog="python -m discor_platform.analysis.record", description=__doc__.split("\n\n")[0])
    p.add_argument("source", type=Path, help="a folder of run directories (e.g. results/runs/<experiment>)")
    p.add_argument("dest", type=Path, nargs="?", help="where the record keeps them (e.g. results/<experiment>/runs)")
    p.add_argument("--root", type=Path, default=Path.cwd(), help="the runs' working directory (default: here)")
    p.add_argument("--compact", action="store_true",
                   help="rewrite the logs of the record at SOURCE in place, as a new record writes them")
    p.add_argument("--finished", action="store_true",
                   help="copy only the runs whose run.json says finished (a sweep stopped part-way)")
    p.add_argument("--migrate", action="store_true",
                   help="rename, in the .hydra files of the record at SOURCE, the config keys renamed since")
    a = p.parse_args(argv)
    if not a.source.is_dir():
        print(f"discor_platform.analysis.record: error: no such folder: {a.source}", file=sys.stderr)
        return 2
    if a.migrate:
        try:
            print(f"discor_platform.analysis.record: {migrate(a.source)} runs migrated in {a.source}")
        except (OSError, KeyError, ValueError) as err:  # a run moved onto an existing one, a damaged file
            print(f"discor_platform.analysis.record: error: {err}", file=sys.stderr)
            return 2
        return 0
    if a.compact:
        print(f"discor_platform.analysis.record: {compact(a.source)} logs compacted in {a.source}")
        return 0
    if a.dest is None:
        p.error("the record's folder (DEST) is needed unless --compact is given")
    print(f"discor_platform.analysis.record: {record(a.source, a.dest, a.root, a.finished)} runs -> {a.dest}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
