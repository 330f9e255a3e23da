"""Policy files: a self-contained ONNX actor plus the spec that says what it expects.

A policy file is one ``.onnx`` file. Its graph takes observation groups by name (``policy``,
and for teachers ``wrench``; float32, batch first) and returns ``action_mean`` and
``action_std`` (n, action_dim) of a Gaussian over the normalised HL action; observation
normalisation is baked into the graph. A filtered student (``estimate_lowpass_s`` > 0) also
takes its filter's state, ``estimate_state`` (n, 3; NaN rows: an episode's first step), and
returns the next, ``estimate_state_next``; the runner keeps it per row between steps. The
metadata entry ``paint_data.policy_spec`` holds the
:class:`PolicySpec` as JSON: kind, the embodiment contract, history H, input widths, the
action scaling (LL envelope and arm scale) the actions were trained for, and how the file was
produced. Loading checks the spec against the environment and refuses a file that does not
match, naming every difference. Files written before the contract existed load as ``arm``.
A latched pair of teachers (:mod:`paint_data.models.latched_pair`) also takes
``wrench_latched`` (n, 1), the oscillation latch.

    export_policy(actor, "teacher.onnx", PolicySpec.for_env(env.config, kind="teacher"))
    policy = make_policy("teacher:teacher.onnx", env)     # via the registry
    (:class:`paint_data.policies.exported.ExportedPolicy` runs a file.)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

from paint_data.errors import ConfigError
from paint_data.formats.onnx_spec import export_with_spec, read_spec_entry
from paint_data.provenance import file_sha256
from paint_data.sim.embodiment import ARM, check_history_fits, get_embodiment

__all__ = ["PolicySpec", "export_policy", "read_spec", "checked_spec", "file_sha256",
           "SPEC_KEY", "KINDS", "STATE_INPUT", "STATE_OUTPUT", "LATCH_INPUT"]

SPEC_KEY = "paint_data.policy_spec"
KINDS = ("teacher", "student")
STATE_INPUT, STATE_OUTPUT = "estimate_state", "estimate_state_next"
"""A filtered student's filter state, in and out of its graph (not observation groups)."""
LATCH_INPUT = "wrench_latched"
"""The observation group (n, 1) of the oscillation latch (``EnvConfig.oscillation_lowpass_s``),
read by a latched pair of teachers (:mod:`paint_data.models.latched_pair`)."""


@dataclass
class PolicySpec:
    """What a policy file expects and produces.

    Attributes:
        kind: ``teacher`` (reads the privileged wrench) or ``student`` (proprioception only).
        history: H, frames of o_trans in the ``policy`` input; the file runs in any
            environment keeping at least H frames and reads the last H.
        inputs: observation groups the graph takes, in order, with their widths (and, for a
            filtered student, ``estimate_state``: 3).
        action_dim: the embodiment's action width (``arm``: base command 3 + arm targets 6),
            normalised to [-1, 1].
        envelope: the LL envelope (vx forward, vx backward, vy, wz, combined) actions scale to.
        arm_scale_rad: arm action scale around the default pose (rad per unit).
        produced_by: the command (or description) that made the file.
        metrics: evaluation figures recorded with the file (free form).
        contract: the embodiment contract the file was made for
            (:meth:`~paint_data.sim.embodiment.Embodiment.contract`); None in files written
            before contracts, read as ``arm``.
        estimate_lowpass_s: a filtered student's time constant (s) of the low-pass between
            its estimator and its actor (0: none; every file before it).
    """

    kind: str
    history: int
    inputs: dict[str, int]
    action_dim: int = 9
    envelope: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 2.0)
    arm_scale_rad: float = 0.5
    produced_by: str = ""
    metrics: dict = field(default_factory=dict)
    contract: dict | None = field(default_factory=ARM.contract)
    estimate_lowpass_s: float = 0.0

    @property
    def stateful(self) -> bool:
        """Whether the graph carries filter state between steps (``estimate_state``)."""
        return STATE_INPUT in self.inputs

    @property
    def embodiment(self):
        """The :class:`~paint_data.sim.embodiment.Embodiment` the file was made for."""
        return get_embodiment((self.contract or ARM.contract())["embodiment"])

    @classmethod
    def for_env(cls, config, kind: str, **extra) -> PolicySpec:
        """The spec matching an ``EnvConfig``'s embodiment, observations and action scaling."""
        body = get_embodiment(config.embodiment)
        inputs = {"policy": body.o_trans_width(config.history)}
        if kind == "teacher":
            inputs["wrench"] = 3
            if config.latch_probability:  # trained on both sides of the latch
                inputs[LATCH_INPUT] = 1
        if extra.get("estimate_lowpass_s"):
            inputs[STATE_INPUT] = 3
        return cls(kind=kind, history=config.history, inputs=inputs,
                   action_dim=body.action_dim, envelope=tuple(config.envelope),
                   arm_scale_rad=config.arm_scale_rad, contract=body.contract(), **extra)

    def mismatches(self, config) -> list[str]:
        """Differences between this spec and an ``EnvConfig`` (empty when usable)."""
        body = get_embodiment(config.embodiment)
        problems = body.mismatches(self.contract)
        if problems:
            return problems  # widths and scaling mean nothing across embodiments
        try:
            check_history_fits(self.history, config.history, "it")
        except ConfigError as error:
            problems.append(str(error))
        widths = {"policy": body.o_trans_width(self.history), "wrench": 3, STATE_INPUT: 3,
                  LATCH_INPUT: 1}
        if LATCH_INPUT in self.inputs and not config.oscillation_lowpass_s:
            problems.append(f"input {LATCH_INPUT!r} is the oscillation latch: set "
                            "env.oscillation_lowpass_s (e.g. --config with env: "
                            "{wrench_lowpass_s: 0.25, oscillation_lowpass_s: 1.0})")
        for group, width in self.inputs.items():
            if group not in widths:
                problems.append(f"input {group!r} is not an observation group")
            elif widths[group] != width:
                problems.append(f"input {group!r} has width {width}, expected {widths[group]}")
        if tuple(self.envelope) != tuple(config.envelope):
            problems.append(f"command envelope {tuple(self.envelope)}, the environment uses "
                            f"{tuple(config.envelope)}")
        if self.arm_scale_rad != config.arm_scale_rad:
            problems.append(f"arm scale {self.arm_scale_rad} rad, the environment uses "
                            f"{config.arm_scale_rad} rad")
        if self.action_dim != body.action_dim:
            problems.append(f"action_dim {self.action_dim}, expected {body.action_dim}")
        return problems


def read_spec(path: str | Path) -> PolicySpec:
    """The spec stored in policy file ``path``; ConfigError if it is not a policy file."""
    data = read_spec_entry(path, SPEC_KEY, "policy file")
    data["envelope"] = tuple(data["envelope"])
    data.setdefault("contract", None)  # written before contracts: the arm embodiment
    return PolicySpec(**data)


def checked_spec(path: str | Path, kind: str | None = None, config=None) -> PolicySpec:
    """``read_spec``, then ConfigError if the file is not of ``kind`` or does not match the
    ``EnvConfig`` ``config`` (either check skipped when None)."""
    spec = read_spec(path)
    if kind is not None and spec.kind != kind:
        raise ConfigError(f"{path} is a {spec.kind} policy, not a {kind}")
    if config is not None and (problems := spec.mismatches(config)):
        raise ConfigError(f"policy file {path} does not match the environment: "
                          + "; ".join(problems))
    return spec


def export_policy(module, path: str | Path, spec: PolicySpec) -> Path:
    """Export torch ``module`` (forward(*inputs) -> (mean, std), and the next filter state
    when ``spec`` is stateful) with ``spec`` to ``path``."""
    import torch

    if spec.kind not in KINDS:
        raise ConfigError(f"policy kind must be one of {KINDS}, got {spec.kind!r}")
    names = list(spec.inputs)
    example = tuple(torch.zeros(1, spec.inputs[n]) for n in names)
    outputs = ["action_mean", "action_std"] + ([STATE_OUTPUT] if spec.stateful else [])
    return export_with_spec(module, path, example, names, outputs, SPEC_KEY, asdict(spec))
