"""Shared pieces of the command line: the app, scene options, config building."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from paint_data.cli.options import (
    CONFIG_FILE,
    DURATION,
    EMBODIMENT,
    ESTIMATOR_FILE,
    ESTIMATOR_MODE,
    HISTORY,
    MASS,
    MASS_RANGE,
    PARTNER,
    PAYLOAD,
    POLICY,
    PROFILE,
    ROBOTS,
    SEED,
    TERRAIN,
    WORKERS,
    option,
)
from paint_data.errors import ConfigError
from paint_data.validation import check_mass_range, parse_numbers

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="PAINT cooperative-transport data pipeline: simulate, collect, train, "
                       "evaluate.")
bench_app = typer.Typer(no_args_is_help=True, help="Throughput benchmarks (ratios, one run).")
app.add_typer(bench_app, name="bench", rich_help_panel="Benchmarks")
console = Console(stderr=True)

# Scene options: the same names on every command that builds an environment. Each option is
# declared with its kind (paint_data.cli.options), which checks it while the line is parsed.
Terrain = Annotated[str, option(TERRAIN, "Ground: flat, rough or steps.")]
Payload = Annotated[str, option(PAYLOAD, "Payload preset: short (0.8 m box), long (1.6 m box), "
                                         "desk (1.6 x 1.0 m plate), sofa (2.0 x 0.9 x 0.4 m), "
                                         "barrel (0.7 m cylinder), or for teams of 6 and 8 "
                                         "beam (3.0 x 0.3 m) or table (2.4 x 1.2 m).")]
Partner = Annotated[str | None, option(
    PARTNER, "Who leads at the handle: scripted (the intent profile; the default) or a leader "
             "whose wrench emerges from walking a hidden path through an impedance: "
             "impedance-leader, human-walker or robot-leader.", "--partner")]
Embodiment = Annotated[str | None, option(
    EMBODIMENT, "Robot embodiment: arm (the payload in the 6-DoF arm's gripper; the default) or "
                "legs (on a mount on the base, arm stowed; o_trans from the leg joints, base "
                "commands only).", "--embodiment")]
Robots = Annotated[int, option(ROBOTS, "R, robots carrying the payload (1-8), at the payload "
                                       "preset's grasp points; each runs its own copy of the "
                                       "policy on its own observation.")]
Mass = Annotated[float | None, option(MASS, "Fixed payload mass (kg).")]
MassRange = Annotated[str | None, option(
    MASS_RANGE, "Payload mass drawn per episode from LO,HI (kg); default 0,10.", "--mass-range")]
Profile = Annotated[str, option(
    PROFILE, "Partner intent: ramp-hold-ramp, sequential-steps or random-steps.")]
EpisodeSeconds = Annotated[float, option(DURATION, "Episode length T (s).")]
History = Annotated[int, option(HISTORY, "H, frames of arm proprioception in o_trans.")]
Seed = Annotated[int, option(SEED, "Seed; the same seed repeats a run exactly.")]
ConfigFile = Annotated[Path | None, option(
    CONFIG_FILE, "YAML file of config fields (the config.yaml a run wrote, or EnvConfig "
                 "fields); it overrides the option defaults, and only the options you type "
                 "override it.", "--config")]
PrintConfig = Annotated[bool, typer.Option(
    "--print-config", help="Print the resolved config as YAML (what --config reads back) and "
                           "exit without running.")]
Json = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout.")]
EstimatorFile = Annotated[Path | None, option(
    ESTIMATOR_FILE, "Intent estimator file (.onnx from train-estimator), or analytic[:H] for "
                    "the paper's analytic model (Eq. 3-4, no file; H = 4 by default): the "
                    "policy sees its estimate instead of the true wrench, through the "
                    "environment's wrench_lowpass_s.", "--estimator")]
LatchedEstimatorFile = Annotated[Path | None, option(
    ESTIMATOR_FILE, "With --estimator and the oscillation latch (env.oscillation_lowpass_s): "
                    "a second estimator file, or analytic[:H], whose estimate the latch "
                    "watches and which drives the robot once the latch has tripped.",
    "--latched-estimator")]
EstimatorMode = Annotated[str, option(
    ESTIMATOR_MODE, "drive: the policy acts on the estimate; observe: it keeps the true wrench "
                    "and the estimate is only recorded.", "--estimator-mode")]
PolicyName = Annotated[str, option(POLICY, "Acting policy: zero, admittance, damped-arm, "
                                           "teacher:PATH, student:PATH or lerobot:CHECKPOINT "
                                           "(a LeRobot pretrained policy).", "--policy")]
TeamPolicies = Annotated[list[str] | None, option(
    POLICY, "Acting policy: zero, admittance, damped-arm, teacher:PATH, student:PATH or "
            "lerobot:CHECKPOINT (a lerobot-train pretrained_model folder or output folder) "
            "[default: admittance]. Give it once for every robot, or once per robot (robot 0 "
            "first) for a mixed team.", "--policy")]
Threads = Annotated[int | None, option(
    WORKERS, "CPU threads of the physics batch, the LL and torch (default: every CPU this "
             "process may use); results are the same at any count.", "--threads")]


def parse_mass_range(text: str | None) -> tuple[float, float] | None:
    """``--mass-range LO,HI`` (kg) as a tuple (None stays None)."""
    if text is None:
        return None
    try:
        low, high = (float(v) for v in text.split(","))
    except ValueError:
        raise ConfigError(f"--mass-range must be LO,HI in kg, got {text!r}") from None
    return check_mass_range((low, high), "--mass-range", repr(text))


def print_config(config) -> None:
    """Print a resolved config as the YAML ``--config`` reads back (stdout)."""
    from paint_data.config import config_yaml

    print(config_yaml(config), end="")


def policy_value(policy: list[str] | None) -> str | list[str] | None:
    """A repeated ``--policy`` as a config value: one name, a list of one per robot, or None
    (not given)."""
    return None if policy is None else (policy[0] if len(policy) == 1 else policy)


def invocation() -> str:
    """The command line that is running, as ``paint-data ...`` (recorded with artefacts)."""
    import shlex
    import sys

    return " ".join(shlex.quote(a) for a in ["paint-data", *sys.argv[1:]])


def progress_bar() -> Progress:
    return Progress(TextColumn("[bold]{task.description}"), BarColumn(),
                    TextColumn("{task.completed}/{task.total} steps"), TimeRemainingColumn(),
                    console=console, transient=True)


def parse_list(text: str, option: str, kind=float, minimum: float | None = None) -> list:
    """Comma-separated finite numbers of an option; ConfigError naming the option if
    malformed (see :func:`paint_data.validation.parse_numbers`)."""
    values = parse_numbers(text, option, kind)
    if minimum is not None and any(v < minimum for v in values):
        raise ConfigError(f"{option} values must be >= {minimum:g}, got {text!r}")
    return values
