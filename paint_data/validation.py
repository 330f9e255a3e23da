"""Checks of the values a user gives, shared by the library and the command line.

Every check raises :class:`~paint_data.errors.ConfigError` with a message that names the
option (or config field) and the bad value, and returns the value it accepted, typed::

    check_count(episodes, "--episodes")                  # whole number in [1, MAX_COUNT]
    check_duration(seconds, "--episode-seconds")         # finite, >= one control step
    check_mass(kg, "--mass"); parse_masses("2,4,8", "--masses")
    check_output_dir(out, "--out")                       # may be created; never a file
    check_dataset_dir(path, "--dataset")                 # exists and holds meta/info.json

The command line runs the same checks while it parses its options (``paint_data.cli.options``),
so a bad value ends the command before any simulation or training starts; configs and library
entry points run them again for callers from Python. Nothing here writes to the file system.

Limits (each far beyond any run of this task, and small enough that an accepted value cannot
exhaust memory on its own):

    MAX_COUNT         10**9 episodes, iterations, epochs, ...
    MAX_ENVS          4096 environments simulated side by side in one process
    MAX_WORKERS       1024 worker processes or concurrent Ray tasks
    MAX_HISTORY       500 frames (10 s) of o_trans
    MAX_SEED          2**32 - 1
    MAX_EPISODE_S     600 s (30,000 control steps)
    MAX_MASS_KG       1000 kg of payload
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path
from typing import Any

import numpy as np

from paint_data.errors import ConfigError
from paint_data.task import CONTROL_DT_S

__all__ = ["MAX_COUNT", "MAX_ENVS", "MAX_WORKERS", "MAX_HISTORY", "MAX_SEED", "MAX_EPISODE_S",
           "MAX_MASS_KG", "check_count", "check_seed", "check_number", "check_duration",
           "check_mass", "check_mass_range", "parse_numbers", "parse_masses", "parse_choices",
           "check_output_dir",
           "check_output_file", "check_input_dir", "check_input_file", "check_dataset_dir",
           "check_repo_id"]

MAX_COUNT = 10**9
MAX_ENVS = 4096
MAX_WORKERS = 1024
MAX_HISTORY = 500
MAX_SEED = 2**32 - 1
MAX_EPISODE_S = 600.0
MAX_MASS_KG = 1000.0
_REPO_ID = re.compile(r"[A-Za-z0-9][\w.-]{0,95}/[A-Za-z0-9][\w.-]{0,95}")


def _is_int(value: Any) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and \
        not isinstance(value, bool)


def check_count(value: Any, name: str, minimum: int = 1, maximum: int = MAX_COUNT) -> int:
    """``value`` as an int, or ConfigError unless it is a whole number in [minimum, maximum]."""
    if not _is_int(value) or not minimum <= value <= maximum:
        raise ConfigError(f"{name} must be a whole number from {minimum:,} to {maximum:,}, "
                          f"got {value!r}")
    return int(value)


def check_seed(value: Any, name: str = "seed") -> int:
    """``value`` as an int, or ConfigError unless it is a seed in [0, MAX_SEED]."""
    return check_count(value, name, 0, MAX_SEED)


def _interval(minimum, maximum, above: bool, unit: str) -> str:
    low = "" if minimum is None else f"{'>' if above else '>='} {minimum:g}{unit}"
    high = "" if maximum is None else f"<= {maximum:g}{unit}"
    return " and ".join(p for p in (low, high) if p)


def check_number(value: Any, name: str, minimum: float | None = None,
                 maximum: float | None = None, above: bool = False, unit: str = "") -> float:
    """``value`` as a float, or ConfigError unless it is a finite number within the bounds
    (``above``: strictly greater than ``minimum``)."""
    ok = _is_number(value) and math.isfinite(value)
    if ok and minimum is not None:
        ok = value > minimum if above else value >= minimum
    if ok and maximum is not None:
        ok = value <= maximum
    if not ok:
        bounds = _interval(minimum, maximum, above, unit)
        raise ConfigError(f"{name} must be a finite number{' ' + bounds if bounds else ''}, "
                          f"got {value!r}")
    return float(value)


def check_duration(value: Any, name: str, minimum: float = CONTROL_DT_S,
                   maximum: float = MAX_EPISODE_S) -> float:
    """``value`` (s) as a float, or ConfigError unless it is finite and in [minimum, maximum];
    the default minimum is one control step."""
    if not (_is_number(value) and math.isfinite(value) and minimum <= value <= maximum):
        least = f"{minimum:g} s" + (" (one control step)" if minimum == CONTROL_DT_S else "")
        raise ConfigError(f"{name} must be a finite duration from {least} to {maximum:g} s, "
                          f"got {value!r}")
    return float(value)


def check_mass(value: Any, name: str) -> float:
    """``value`` (kg) as a float, or ConfigError unless it is a finite payload mass in
    [0, MAX_MASS_KG]."""
    if not (_is_number(value) and math.isfinite(value) and 0.0 <= value <= MAX_MASS_KG):
        raise ConfigError(f"{name} must be a finite mass from 0 to {MAX_MASS_KG:g} kg, "
                          f"got {value!r}")
    return float(value)


def check_mass_range(value: Any, name: str, shown: str | None = None) -> tuple[float, float]:
    """``(low, high)`` (kg), or ConfigError unless 0 <= low <= high <= MAX_MASS_KG, finite
    (``shown``: the text the user typed, named in the message instead of the pair)."""
    try:
        low, high = value
        ok = all(_is_number(v) and math.isfinite(v) for v in (low, high)) and \
            0.0 <= low <= high <= MAX_MASS_KG
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ConfigError(f"{name} must be LO,HI with 0 <= LO <= HI <= {MAX_MASS_KG:g} kg "
                          f"(finite), got {shown if shown is not None else value!r}")
    return float(low), float(high)


def check_options(checks, error) -> None:
    """Run each ``(option, check)`` of ``checks`` (``check()`` raises ConfigError on a bad
    value); the first failure goes to ``error("OPTION: message")`` (e.g. an argparse
    parser's ``error``, which prints one line and exits 2)."""
    for option, check in checks:
        try:
            check()
        except ConfigError as failure:
            error(f"{option}: {failure}")


def parse_numbers(text: Any, name: str, kind: type = float) -> list:
    """The comma-separated numbers of ``text`` (ints when ``kind`` is int; NaN and infinities
    refused), or ConfigError naming ``name`` and the text."""
    try:
        values = [kind(v) for v in str(text).split(",")]
    except ValueError:
        values = None
    if not values or not all(math.isfinite(v) for v in values):
        raise ConfigError(f"{name} must be {'whole numbers' if kind is int else 'finite numbers'}"
                          f" separated by commas, got {text!r}")
    return values


def parse_choices(text: Any, name: str, allowed: tuple[str, ...]) -> list[str]:
    """The comma-separated names of ``text`` (empty items skipped), each one of ``allowed``;
    ConfigError naming ``name`` and the first unknown one (or ``''`` when none is given)."""
    values = [v for v in str(text).split(",") if v]
    unknown = [v for v in values if v not in allowed] or ([] if values else [""])
    if unknown:
        raise ConfigError(f"{name}: unknown {unknown[0]!r}; choose from {', '.join(allowed)}")
    return values


def parse_masses(text: Any, name: str) -> list[float]:
    """The payload masses (kg) of comma-separated ``text``, each checked by :func:`check_mass`,
    or ConfigError naming ``name`` and the text."""
    masses = parse_numbers(text, name)
    if not all(0.0 <= m <= MAX_MASS_KG for m in masses):
        raise ConfigError(f"{name} must be payload masses from 0 to {MAX_MASS_KG:g} kg "
                          f"separated by commas, got {text!r}")
    return masses


def _article(noun: str) -> str:
    return "an" if noun[:1].lower() in "aeiou" else "a"


def _as_path(path: Any, name: str) -> Path:
    if path is None or str(path) == "":
        raise ConfigError(f"{name} is empty: name a path")
    if "\0" in str(path):
        raise ConfigError(f"{name} {str(path)!r} is not a valid path (NUL character)")
    return Path(path)


def _stat(path: Path, name: str) -> os.stat_result | None:
    """``os.stat`` of ``path``, None where nothing exists there; ConfigError for unusable
    paths (name too long, a loop of links, ...)."""
    try:
        return os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except (OSError, ValueError) as error:
        reason = getattr(error, "strerror", None) or str(error)
        raise ConfigError(f"{name} {path} is not a usable path ({reason})") from None


def _inside_file(path: Path, name: str) -> Path | None:
    """The existing regular file that ``path`` lies inside, if any."""
    for parent in path.parents:
        found = _stat(parent, name)
        if found is not None:
            return None if os.path.isdir(parent) else parent
    return None


def _check_creatable(path: Path, name: str) -> None:
    """ConfigError unless the directory ``path`` exists and is writable, or could be
    created (its nearest existing ancestor is a writable directory)."""
    inside = _inside_file(path, name)
    if inside is not None:
        raise ConfigError(f"{name} {path} lies inside the file {inside}; name a directory")
    existing = next((p for p in (path, *path.parents) if os.path.isdir(p)), Path("."))
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ConfigError(f"{name} {path} cannot be created or written: {existing} is not "
                          "writable")


def check_output_dir(path: Any, name: str = "--out", dataset: bool = False) -> Path:
    """``path`` as a Path, or ConfigError unless it is a directory that exists or can be
    created: refused when it is a file, lies inside one, cannot be created, or (``dataset``
    False) already holds a dataset, which only ``collect`` writes."""
    path = _as_path(path, name)
    found = _stat(path, name)
    if found is not None and not os.path.isdir(path):
        raise ConfigError(f"{name} {path} is a file, not a directory")
    if found is not None and not dataset and (path / "meta" / "info.json").exists():
        raise ConfigError(f"{name} {path} holds a dataset; write the results to another "
                          "directory")
    _check_creatable(path, name)
    return path


def check_output_file(path: Any, name: str = "--out") -> Path:
    """``path`` as a Path, or ConfigError unless it names a file that can be written: refused
    when it is a directory or its folder is a file, lies inside one or cannot be created."""
    path = _as_path(path, name)
    if _stat(path, name) is not None and os.path.isdir(path):
        raise ConfigError(f"{name} {path} is a directory, not a file")
    inside = _inside_file(path, name)
    if inside is not None:
        raise ConfigError(f"{name} {path} lies inside the file {inside}; name a file in a "
                          "directory")
    _check_creatable(path.parent, name)
    return path


def _existing(path: Any, name: str) -> Path:
    """``path`` as a Path, or ConfigError unless something exists there."""
    path = _as_path(path, name)
    if _stat(path, name) is None:
        inside = _inside_file(path, name)
        where = f" (it would lie inside the file {inside})" if inside else ""
        raise ConfigError(f"{name} {path} does not exist{where}")
    return path


def check_input_dir(path: Any, name: str, what: str = "directory") -> Path:
    """``path`` as a Path, or ConfigError unless it is an existing directory."""
    path = _existing(path, name)
    if not os.path.isdir(path):
        raise ConfigError(f"{name} {path} is a file, not {_article(what)} {what}")
    return path


def check_input_file(path: Any, name: str, what: str = "file") -> Path:
    """``path`` as a Path, or ConfigError unless it is an existing regular file."""
    path = _existing(path, name)
    if os.path.isdir(path):
        raise ConfigError(f"{name} {path} is a directory, not {_article(what)} {what}")
    return path


def check_dataset_dir(path: Any, name: str) -> Path:
    """``path`` as a Path, or ConfigError unless it is a dataset directory (one that holds
    ``meta/info.json``)."""
    path = check_input_dir(path, name, "dataset directory")
    if not (path / "meta" / "info.json").is_file():
        raise ConfigError(f"{name} {path} is not a dataset (no meta/info.json); collect one "
                          "with `paint-data collect --out DIR`")
    return path


def check_repo_id(value: Any, name: str = "--repo-id") -> str:
    """``value``, or ConfigError unless it is a Hub repository id ``ORG/NAME``."""
    text = str(value)
    if not _REPO_ID.fullmatch(text) or ".." in text or "--" in text or text.endswith("."):
        raise ConfigError(f"{name} must be ORG/NAME (letters, digits, '-', '_', '.'), "
                          f"got {text!r}")
    return text
