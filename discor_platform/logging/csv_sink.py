"""Append-only CSV tables (eval.csv, train.csv), truncated on resume to the checkpoint."""
from __future__ import annotations

import csv
import os
from pathlib import Path
from typing import Dict, List, Optional


class CSVSink:
    def __init__(self, path: Path):
        self.path = Path(path)
        self._fields: Optional[List[str]] = None
        if self.path.exists() and self.path.stat().st_size > 0:
            with open(self.path, newline="") as f:
                self._fields = next(csv.reader(f), None)

    def _rows(self) -> List[dict]:
        if not self.path.exists():
            return []
        with open(self.path, newline="") as f:
            return list(csv.DictReader(f))

    def _rewrite(self, rows: List[dict]) -> None:
        tmp = self.path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self._fields, restval="")
            writer.writeheader()
            writer.writerows(rows)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)

    def write(self, row: Dict[str, object]) -> None:
        if self._fields is None:
            self._fields = list(row)
            self._rewrite([])
        elif not set(row) <= set(self._fields):
            # A column appears later (e.g. losses once learning starts): widen the header.
            self._fields += [k for k in row if k not in self._fields]
            self._rewrite(self._rows())
        with open(self.path, "a", newline="") as f:
            csv.DictWriter(f, fieldnames=self._fields, restval="").writerow(row)

    def truncate_after(self, step: int) -> None:
        """Drop rows logged after ``step`` (written after the checkpoint we resume from)."""
        if self._fields is None:
            return
        self._rewrite([r for r in self._rows() if int(r["step"]) <= step])
