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

    def write(self, row: Dict[str, object]) -> None:
        new = self._fields is None
        if new:
            self._fields = list(row)
        with open(self.path, "a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self._fields, restval="", extrasaction="ignore")
            if new:
                writer.writeheader()
            writer.writerow(row)

    def truncate_after(self, step: int) -> None:
        """Drop rows logged after ``step`` (written after the checkpoint we resume from)."""
        if not self.path.exists():
            return
        with open(self.path, newline="") as f:
            rows = list(csv.DictReader(f))
        if self._fields is None:
            return
        keep = [r for r in rows if int(r["step"]) <= step]
        tmp = self.path.with_suffix(".csv.tmp")
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self._fields)
            writer.writeheader()
            writer.writerows(keep)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, self.path)
