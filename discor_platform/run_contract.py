"""What a run directory must hold before a re-run touches it: each file of the contract a file
and each folder a folder, run.json a JSON object, .hydra/config.yaml a YAML mapping, every
checkpoint folder named step_<N>. A damaged directory is refused in one line that names the
path, before its logs are truncated or anything is written (a re-run would otherwise cut
eval.csv back to its header, then fail)."""
from __future__ import annotations

import json
import re
from pathlib import Path

import yaml

from discor_platform.config.errors import ConfigError

FILES = ("run.json", "eval.csv", "train.csv", ".hydra/config.yaml", ".hydra/overrides.yaml", ".hydra/hydra.yaml")
FOLDERS = (".hydra", "checkpoints")
CHECKPOINT = re.compile(r"step_\d+")  # checkpoint.py's finished folders


def _refuse(run_dir: Path, what: str) -> None:
    raise ConfigError(f"{run_dir} is damaged: {what}; nothing was changed (move that path away to go on)")


def check_contract(run_dir: Path) -> None:
    run_dir = Path(run_dir)
    if run_dir.exists() and not run_dir.is_dir():
        raise ConfigError(f"{run_dir} is a file, not a run directory; pass another hydra.run.dir or move it away")
    for name in FOLDERS:
        if (run_dir / name).exists() and not (run_dir / name).is_dir():
            _refuse(run_dir, f"{name} is a file where the run keeps a folder")
    for name in FILES:
        if (run_dir / name).exists() and not (run_dir / name).is_file():
            _refuse(run_dir, f"{name} is a folder where the run keeps a file")
    if not (run_dir / "run.json").is_file():
        return  # a start killed before its run.json: open_run_dir writes .hydra/ again
    try:
        info = json.loads((run_dir / "run.json").read_text())
    except (ValueError, OSError) as err:  # UnicodeDecodeError is a ValueError
        _refuse(run_dir, f"run.json is not JSON ({type(err).__name__}: {str(err)[:80]})")
    if not isinstance(info, dict):
        _refuse(run_dir, f"run.json holds a {type(info).__name__}, not the run's record")
    config = run_dir / ".hydra" / "config.yaml"
    if config.is_file():
        try:
            saved = yaml.safe_load(config.read_text())
        except (yaml.YAMLError, ValueError, OSError) as err:
            _refuse(run_dir, f".hydra/config.yaml is not YAML ({type(err).__name__})")
        if not isinstance(saved, dict):
            _refuse(run_dir, f".hydra/config.yaml holds a {type(saved).__name__}, not the run's configuration")
    for name in ("eval.csv", "train.csv"):  # rows are dropped one by one on resume; a header cannot be
        log = run_dir / name
        if log.is_file():
            with open(log, "rb") as f:
                header = f.readline()
            try:
                header.decode("utf-8")
            except UnicodeDecodeError:
                _refuse(run_dir, f"{name}'s header line has a byte that is not UTF-8")
    checkpoints = run_dir / "checkpoints"
    if checkpoints.is_dir():  # only our names are judged: .DS_Store and the like are left alone
        for entry in sorted(p for p in checkpoints.iterdir() if p.name.startswith("step_")):
            if not CHECKPOINT.fullmatch(entry.name):
                _refuse(run_dir, f"checkpoints/{entry.name} is not a checkpoint folder (step_<N>)")
            if not entry.is_dir():
                _refuse(run_dir, f"checkpoints/{entry.name} is a file where a checkpoint folder belongs")
