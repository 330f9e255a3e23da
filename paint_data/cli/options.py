"""Option kinds: what each command-line option takes, checked while the options are parsed.

Every option and argument of every command is declared with one kind::

    episodes: Annotated[int, option(COUNT, "Episodes the dataset should hold.")] = 16
    out: Annotated[Path, option(OUTPUT_DIR, "Run directory.")]

Typer hands the kind the text as typed (or the default); the kind parses it and runs the
checks of :mod:`paint_data.validation`, raising ConfigError with a message that names the
option and the bad value. So every bad value ends the command, as one ``error:`` line and exit
status 2, before the command body starts any simulation or training. Checks that need several
options together (a policy file against the environment, ``--mass`` with ``--mass-range``)
stay in the command body and the library, still before any long work.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import typer

from paint_data.errors import ConfigError
from paint_data.validation import (
    MAX_COUNT,
    MAX_ENVS,
    MAX_WORKERS,
    check_count,
    check_dataset_dir,
    check_duration,
    check_input_dir,
    check_input_file,
    check_mass,
    check_mass_range,
    check_number,
    check_output_dir,
    check_output_file,
    check_repo_id,
    check_seed,
    parse_masses,
    parse_numbers,
)

__all__ = ["Kind", "option", "argument", "kind_of", "parse_size", "COUNT", "COUNT_OR_ZERO", "ENVS",
           "ENVS_OR_ZERO", "ENVS_LIST", "WORKERS", "HISTORY", "SEED", "DURATION",
           "SALIENCY_DURATION", "MASS", "MASS_RANGE", "MASS_LIST", "LINK_MASS_SCALE",
           "KL_WEIGHT", "TERRAIN", "PAYLOAD", "PROFILE", "ESTIMATOR_MODE", "BACKEND",
           "ESTIMATOR_KIND", "OBJECTIVE", "FORMATS", "POLICY", "POLICY_FILE", "ESTIMATOR_FILE",
           "DATASET", "INPUT_DIR", "CONFIG_FILE", "OUTPUT_DIR", "DATASET_OUT", "OUTPUT_FILE",
           "REPO_ID", "TEXT", "CAMERA", "FRAME_SIZE", "FRAME_RATE", "EPISODE_INDEX",
           "EPISODE_LIST", "ROBOTS", "ROBOT_VIEW", "PARTNER", "EMBODIMENT",
           "REPRODUCE_PROFILE", "TEACHER_SOURCE", "STAGE_LIST"]


@dataclass(frozen=True)
class Kind:
    """What one option takes.

    Attributes:
        name: the kind's name, as the generated bad-input table shows it.
        metavar: shown in ``--help`` after the option.
        parse: ``parse(value, option)``: the checked value of ``value`` (the text as typed, or
            the option's default), or ConfigError naming ``option``.
    """

    name: str
    metavar: str
    parse: Callable[[Any, str], Any]

    def check(self, ctx, param, value):
        """Typer callback ``(ctx, param, value)``: the checked value (each item of a repeated
        option or argument). Unannotated on purpose: typer then passes the arguments by
        position instead of evaluating annotations for every option at every start."""
        if value is None:
            return None
        label = max(param.opts, key=len) if param.opts and param.opts[0].startswith("-") \
            else param.name.upper()  # an argument: named as in the usage line
        if isinstance(value, list | tuple):
            return [self.parse(item, label) for item in value]
        return self.parse(value, label)


def _keep(value: Any) -> Any:
    """Typer ``parser``: hand the text over as typed; the kind's callback parses it."""
    return value


def option(kind: Kind, help: str, *names: str, **kwargs) -> Any:
    """A ``typer.Option`` of ``kind`` (``names``, ``kwargs``: as for ``typer.Option``)."""
    info = typer.Option(*names, help=help, parser=_keep, callback=kind.check,
                        metavar=kwargs.pop("metavar", kind.metavar), **kwargs)
    info.paint_kind = kind
    return info


def argument(kind: Kind, help: str, **kwargs) -> Any:
    """A ``typer.Argument`` of ``kind``."""
    info = typer.Argument(help=help, parser=_keep, callback=kind.check, **kwargs)
    info.paint_kind = kind
    return info


def kind_of(param) -> Kind | None:
    """The kind a (typer-built) click parameter was declared with, or None (typer keeps a copy
    of the declaring ``OptionInfo`` / ``ArgumentInfo`` as ``type_descriptor.parameter_info``)."""
    info = getattr(getattr(param, "type_descriptor", None), "parameter_info", None)
    return getattr(info, "paint_kind", None)


# ---------------------------------------------------------------- numbers
def _int(value: Any) -> Any:
    if isinstance(value, str):
        try:
            return int(value)
        except ValueError:
            return value  # the check names it
    return value


def _float(value: Any) -> Any:
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def count_kind(name: str, minimum: int, maximum: int) -> Kind:
    return Kind(name, "N", lambda v, o: check_count(_int(v), o, minimum, maximum))


def _history(value: Any, label: str) -> int:
    from paint_data.sim.embodiment import check_history_length

    value = _int(value)
    check_history_length(value, label)
    return value


def _duration(minimum: tuple[str, str] | None = None) -> Callable[[Any, str], float]:
    """At least one control step, or the constant ``minimum`` = (module, name), in s."""
    def parse(value: Any, label: str) -> float:
        if minimum is None:
            return check_duration(_float(value), label)
        least = getattr(importlib.import_module(minimum[0]), minimum[1])
        return check_duration(_float(value), label, minimum=least)
    return parse


def _mass_range(value: Any, label: str) -> str:
    text = str(value)
    parts = text.split(",")
    if len(parts) != 2:
        raise ConfigError(f"{label} must be LO,HI in kg, got {text!r}")
    check_mass_range(tuple(_float(p) for p in parts), label, repr(text))
    return text


def _mass_list(value: Any, label: str) -> str:
    parse_masses(value, label)
    return str(value)


def _int_list(minimum: int, maximum: int) -> Callable[[Any, str], str]:
    def parse(value: Any, label: str) -> str:
        values = parse_numbers(value, label, kind=int)
        if not all(minimum <= v <= maximum for v in values):
            raise ConfigError(f"{label} values must be whole numbers from {minimum:,} to "
                              f"{maximum:,}, got {value!r}")
        return str(value)
    return parse


COUNT = count_kind("count", 1, MAX_COUNT)
COUNT_OR_ZERO = count_kind("count or zero", 0, MAX_COUNT)
ENVS = count_kind("environments", 1, MAX_ENVS)
ENVS_OR_ZERO = count_kind("environments or zero", 0, MAX_ENVS)
WORKERS = count_kind("workers", 1, MAX_WORKERS)
ENVS_LIST = Kind("environments list", "N,N", _int_list(1, MAX_ENVS))
HISTORY = Kind("history", "H", _history)
ROBOTS = count_kind("robots", 1, 8)  # paint_data.sim.scene.MAX_ROBOTS (not imported: a fast CLI)


def _robot_view(value: Any, label: str) -> str:
    from paint_data.models.train_estimator import check_robot_view

    return check_robot_view(value, label)


ROBOT_VIEW = Kind("robot view", "K|all", _robot_view)
SEED = Kind("seed", "SEED", lambda v, o: check_seed(_int(v), o))
DURATION = Kind("duration", "SECONDS", _duration())
SALIENCY_DURATION = Kind("duration", "SECONDS", _duration(("paint_data.eval.saliency",
                                                          "SALIENCY_MIN_SECONDS")))
MASS = Kind("mass", "KG", lambda v, o: check_mass(_float(v), o))
MASS_RANGE = Kind("mass range", "LO,HI", _mass_range)
MASS_LIST = Kind("mass list", "KG,KG", _mass_list)
LINK_MASS_SCALE = Kind("positive factor", "S", lambda v, o: check_number(
    _float(v), o, 0.0, 10.0, above=True))
KL_WEIGHT = Kind("non-negative weight", "W", lambda v, o: check_number(_float(v), o, 0.0,
                                                                         1000.0))


# ---------------------------------------------------------------- names
def _choice(module: str, attribute: str) -> Callable[[Any, str], str]:
    """One of the names in ``module.attribute`` (imported when first checked)."""
    def parse(value: Any, label: str) -> str:
        names = tuple(getattr(importlib.import_module(module), attribute))
        if value not in names:
            raise ConfigError(f"{label} must be one of {', '.join(names)}, got {value!r}")
        return value
    return parse


def _formats(value: Any, label: str) -> str:
    from paint_data.collect.run import FORMATS

    names = [f for f in str(value).split(",") if f]
    unknown = [f for f in names if f not in FORMATS]
    if unknown or "lerobot" not in names:
        raise ConfigError(f"{label} takes a comma-separated subset of {', '.join(FORMATS)} "
                          f"including lerobot, got {value!r}"
                          + (f" (unknown format {unknown[0]!r})" if unknown else ""))
    return str(value)


def _team_embodiments(value: Any, label: str) -> tuple[str, ...]:
    from paint_data.sim.embodiment import EMBODIMENTS

    names = tuple(str(value).split(","))
    unknown = [n for n in names if n not in EMBODIMENTS]
    if unknown or len(names) < 2:
        raise ConfigError(f"{label} takes one embodiment per robot, comma separated, from "
                          f"{', '.join(EMBODIMENTS)} (e.g. arm,legs), got {value!r}"
                          + (f" (unknown embodiment {unknown[0]!r})" if unknown else ""))
    return names


def _named(check: Callable[[], Any], label: str) -> Any:
    """Run ``check`` and return what it returns; prefix its ConfigError with the option it
    was for."""
    try:
        return check()
    except ConfigError as error:
        message = str(error)
        raise ConfigError(message if message.startswith(label) else f"{label}: {message}") \
            from None


def _policy(value: Any, label: str) -> str:
    from paint_data.policies import FILE_KINDS, check_policy_name

    kind, sep, path = str(value).partition(":")
    if sep and kind in FILE_KINDS:
        check_input_file(path, label, f"{kind} policy file")
    _named(lambda: check_policy_name(str(value)), label)
    return str(value)


def _policy_file(value: Any, label: str) -> Path:
    from paint_data.formats.policy_file import checked_spec

    path = check_input_file(value, label, "policy file")
    _named(lambda: checked_spec(path, "teacher"), label)
    return path


def _estimator_file(value: Any, label: str) -> Path:
    from paint_data.formats.estimator_file import read_estimator_spec
    from paint_data.policies.analytic import analytic_history

    if _named(lambda: analytic_history(value), label) is not None:
        return Path(str(value))  # the analytic model: no file
    path = check_input_file(value, label, "estimator file")
    _named(lambda: read_estimator_spec(path), label)
    return path


TERRAIN = Kind("terrain", "KIND", _choice("paint_data.sim.terrain", "TERRAIN_KINDS"))
PAYLOAD = Kind("payload", "PRESET", _choice("paint_data.sim.scene", "PAYLOAD_PRESETS"))
PROFILE = Kind("profile", "NAME", _choice("paint_data.sim.profiles", "PROFILES"))
PARTNER = Kind("partner", "NAME", _choice("paint_data.sim.leaders", "LEADERS"))
EMBODIMENT = Kind("embodiment", "NAME", _choice("paint_data.sim.embodiment", "EMBODIMENTS"))
ESTIMATOR_MODE = Kind("estimator mode", "MODE", _choice("paint_data.policies.estimated",
                                                        "ESTIMATOR_MODES"))
REPRODUCE_PROFILE = Kind("reproduction profile", "NAME", _choice("paint_data.reproduce.stages",
                                                                 "PROFILES"))
TEACHER_SOURCE = Kind("teacher source", "SOURCE", _choice("paint_data.reproduce.stages",
                                                          "TEACHER_SOURCES"))


def _stage_list(value: Any, label: str) -> list[str]:
    """Comma-separated names of reproduction stages (each once)."""
    from paint_data.reproduce.stages import STAGE_NAMES

    names = str(value).split(",")
    for name in names:
        if name not in STAGE_NAMES:
            raise ConfigError(f"{label}: unknown stage {name!r}; stages: "
                              f"{', '.join(STAGE_NAMES)}")
    return list(dict.fromkeys(names))


STAGE_LIST = Kind("stage list", "STAGE,...", _stage_list)
BACKEND = Kind("backend", "NAME", _choice("paint_data.collect.run", "BACKENDS"))
ESTIMATOR_KIND = Kind("estimator kind", "KIND", _choice("paint_data.models.train_estimator",
                                                        "KINDS"))
OBJECTIVE = Kind("objective", "NAME", _choice("paint_data.models.student_config",
                                              "OBJECTIVES"))
FORMATS = Kind("formats", "LIST", _formats)
TEAM_EMBODIMENTS = Kind("team embodiments", "LIST", _team_embodiments)
POLICY = Kind("policy", "POLICY", _policy)
REPO_ID = Kind("repo id", "ORG/NAME", lambda v, o: check_repo_id(v, o))
TEXT = Kind("text", "TEXT", lambda v, o: str(v))


# ---------------------------------------------------------------- video and replay
def parse_size(text: str, option: str) -> tuple[int, int]:
    """``WIDTHxHEIGHT`` (pixels) as (height, width); ConfigError naming the option if not."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ConfigError(f"{option} must be WIDTHxHEIGHT in pixels, e.g. 640x480, got "
                          f"{text!r}") from None
    if min(width, height) < 16 or max(width, height) > 4096:
        raise ConfigError(f"{option} must be between 16 and 4096 pixels per side, got {text!r}")
    return height, width


def _frame_size(value: Any, label: str) -> str:
    parse_size(str(value), label)
    return str(value)


def _frame_rate(value: Any, label: str) -> int:
    from paint_data.task import FPS

    rate = check_count(_int(value), label, 1, FPS)
    if FPS % rate:
        raise ConfigError(f"{label} must divide the dataset's {FPS} fps (e.g. 50, 25, 10), "
                          f"got {rate}")
    return rate


CAMERA = Kind("camera", "CAMERA", _choice("paint_data.sim.render", "CAMERAS"))
FRAME_SIZE = Kind("frame size", "WxH", _frame_size)
FRAME_RATE = Kind("frame rate", "FPS", _frame_rate)
EPISODE_INDEX = count_kind("episode index", 0, MAX_COUNT)
EPISODE_LIST = Kind("episode list", "E,E", _int_list(0, MAX_COUNT))


# ---------------------------------------------------------------- paths
POLICY_FILE = Kind("policy file", "FILE", _policy_file)
ESTIMATOR_FILE = Kind("estimator file", "FILE", _estimator_file)
DATASET = Kind("dataset", "DIR", check_dataset_dir)
INPUT_DIR = Kind("input directory", "DIR", check_input_dir)
CONFIG_FILE = Kind("config file", "FILE", lambda v, o: check_input_file(v, o, "YAML file"))
OUTPUT_DIR = Kind("output directory", "DIR", lambda v, o: check_output_dir(v, o))
DATASET_OUT = Kind("dataset directory", "DIR", lambda v, o: check_output_dir(v, o, dataset=True))
OUTPUT_FILE = Kind("output file", "FILE", lambda v, o: check_output_file(v, o))
