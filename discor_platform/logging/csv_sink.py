"""Append-only CSV tables (eval.csv, train.csv), truncated on resume to the checkpoint."""
from __future__ import annotations

import csv
import io
import os
import sys
from pathlib import Path
from typing import Dict, List, Optional

from discor_platform.storage import remove_quietly, write_failure

# Read back as UTF-8 with each byte that is not UTF-8 kept as a lone surrogate, so that a
# damaged line can be named and dropped instead of failing the whole read; written the same way
# (whatever the locale's encoding).
READ = {"encoding": "utf-8", "errors": "surrogateescape", "newline": ""}


def _not_utf8(text: str) -> bool:
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return True
    return False


class CSVSink:
    def __init__(self, path: Path):
        self.path = Path(path)
        remove_quietly(self.path.with_suffix(".csv.tmp"))  # left by a rewrite that failed
        self._fields: Optional[List[str]] = None
        if self.path.exists() and self.path.stat().st_size > 0:
            with open(self.path, **READ) as f:  # a damaged header was refused before (run_contract.py)
                self._fields = next(csv.reader(f), None)

    def _rows(self) -> List[dict]:
        if not self.path.exists():
            return []
        with open(self.path, **READ) as f:
            return list(csv.DictReader(f))

    def _rewrite(self, rows: List[dict]) -> None:
        tmp = self.path.with_suffix(".csv.tmp")
        try:
            with open(tmp, "w", **READ) as f:
                writer = csv.DictWriter(f, fieldnames=self._fields, restval="")
                writer.writeheader()
                writer.writerows(rows)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, self.path)
        except OSError as err:
            remove_quietly(tmp)
            raise write_failure(self.path, err) from err

    def write(self, row: Dict[str, object]) -> None:
        if self._fields is None:
            self._fields = list(row)
            self._rewrite([])
        elif not set(row) <= set(self._fields):
            # A column appears later (e.g. losses once learning starts): widen the header.
            self._fields += [k for k in row if k not in self._fields]
            self._rewrite(self._rows())
        try:  # a row torn by a full disk is dropped on resume (truncate_after)
            with open(self.path, "a", **READ) as f:
                csv.DictWriter(f, fieldnames=self._fields, restval="").writerow(row)
        except OSError as err:
            raise write_failure(self.path, err) from err

    def truncate_after(self, step: int) -> None:
        """Drop rows logged after ``step`` (written after the checkpoint we resume from), a
        torn last line (no newline: a crash mid-write) and rows that do not parse, each
        dropped row named in one warning line."""
        if self._fields is None:
            return
        kept = []
        with open(self.path, **READ) as f:
            text = f.read()
        lines = text.split("\n")
        torn = lines[-1] != ""  # a complete file ends with a newline
        for number, row in enumerate(csv.DictReader(io.StringIO(text)), start=2):
            bad = _unparsable(row, self._fields)
            if number == len(lines) and torn:
                bad = "a torn last line (no newline)"
            if bad:
                print(f"discor_platform: warning: {self.path} line {number}: dropped on resume ({bad})",
                      file=sys.stderr)
            elif int(row["step"]) <= step:
                kept.append(row)
        self._rewrite(kept)


def _unparsable(row: dict, fields: List[str]) -> Optional[str]:
    """Why a row read back from our own file cannot be ours, or None."""
    if None in row or any(v is None for v in row.values()):
        return f"not the {len(fields)} fields of the header"
    if _not_utf8("".join(row.values())):
        return "a byte that is not UTF-8"
    try:
        int(row["step"])
    except (TypeError, ValueError):
        return f"step {row['step']!r} is not an integer"
    for key, value in row.items():
        if value not in ("", None) and key not in ("task",):
            try:
                float(value)
            except ValueError:
                return f"{key}={value!r} is not a number"
    return None
