"""The one error a bad configuration raises, and the checks every part of the package uses to
raise it: one line that names the problem and the valid choices. Imports nothing of ours, so
any module (envs, run directories, the results stage) may use it."""
from __future__ import annotations

import difflib


class ConfigError(Exception):
    """A bad configuration. The message is one line that names the valid choices."""


def require(ok: bool, msg: str) -> None:
    """Raise ConfigError(msg) unless ``ok``."""
    if not ok:
        raise ConfigError(msg)


def unknown_key(full_key: str, fields, where: str = "", renamed=None) -> str:
    """The one line for a key a schema does not have: the key's new name if it was renamed
    (``renamed``: old -> new, config/history.py's), else the closest field and all valid ones
    (of ``where``)."""
    prefix, _, leaf = str(full_key).rpartition(".")
    new = (renamed or {}).get(leaf)
    if new is not None:
        return f"'{full_key}' is now '{prefix + '.' if prefix else ''}{new}'"
    return (f"unknown key '{full_key}'{suggest(leaf, fields)}; valid keys{' of ' + where if where else ''}: "
            f"{', '.join(sorted(fields))}")


def suggest(word: str, choices) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def require_module(module: str, env_name: str, what: str, extra: str) -> None:
    """An env suite's library must be installed (an extra) before anything is built."""
    import importlib.util

    if importlib.util.find_spec(module) is None:
        raise ConfigError(f'env={env_name} needs {what}: pip install -e ".[{extra}]" (from the clone)')


def require_choice(key: str, value, choices, what: str) -> None:
    """``value`` must be one of ``choices``; the error names them (and the closest one)."""
    choices = list(choices)
    if value not in choices:
        raise ConfigError(f"{key}={value!r} is not {what}{suggest(str(value), choices)}; "
                          f"valid choices: {', '.join(choices)}")
