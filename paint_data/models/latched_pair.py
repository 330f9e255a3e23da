"""One teacher policy file holding two teachers, switched per robot by the oscillation latch.

The graph takes ``policy``, ``wrench`` and ``wrench_latched`` (n, 1; 1 once the robot's
oscillation latch has tripped, ``EnvConfig.oscillation_lowpass_s``) and returns the first
teacher's action where the latch is open and the second's where it has tripped. Both are
single-robot teachers; every robot of a team carries the same file, and each tells from its
own wrench, within a tenth of a second, whether it is locked to teammates through the
payload (docs/teams.md, "A tenth probe"). The file holds two networks, not one that was
trained for both worlds. A teacher that reads ``wrench_latched`` itself (a latch-aware one,
``TeacherConfig.actor_groups``) may be either side; it is given the latch as it is.

    write_latched_pair("teacher.onnx", "received_lowpass10.onnx", "latched/teacher.onnx",
                       produced_by="paint-data latched-teacher ...")
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import torch
from torch import nn

from paint_data.errors import ConfigError
from paint_data.formats.policy_file import LATCH_INPUT, checked_spec, export_policy, file_sha256
from paint_data.models.actor_init import policy_file_mlp

__all__ = ["FileActor", "LatchedPair", "write_latched_pair"]


class FileActor(nn.Module):
    """A teacher file's actor as torch: ``(x - mean) / divisor`` -> MLP (ELU between the
    layers) -> (action mean, constant std), x the file's inputs concatenated."""

    def __init__(self, path: str | Path):
        super().__init__()
        self.reads_latch = LATCH_INPUT in checked_spec(path, "teacher").inputs
        mean, divisor, net, std = policy_file_mlp(path)
        self.register_buffer("mean", mean.reshape(1, -1).float())
        self.register_buffer("divisor", divisor.reshape(1, -1).float())
        self.register_buffer("std", std.reshape(1, -1).float())
        self.mlp = net.eval()

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        mean = self.mlp((x - self.mean) / self.divisor)
        return mean, self.std.expand_as(mean)


class LatchedPair(nn.Module):
    """policy, wrench, wrench_latched -> the ``open`` actor's (mean, std) where the latch is
    open (< 0.5), the ``latched`` actor's where it has tripped."""

    def __init__(self, open_actor: FileActor, latched_actor: FileActor):
        super().__init__()
        self.open_actor, self.latched_actor = open_actor, latched_actor

    def forward(self, policy, wrench, wrench_latched):
        x = torch.cat([policy, wrench], dim=-1)
        with_latch = torch.cat([x, wrench_latched], dim=-1)
        open_mean, open_std = self.open_actor(
            with_latch if self.open_actor.reads_latch else x)
        latched_mean, latched_std = self.latched_actor(
            with_latch if self.latched_actor.reads_latch else x)
        tripped = wrench_latched > 0.5
        return (torch.where(tripped, latched_mean, open_mean),
                torch.where(tripped, latched_std, open_std))


def write_latched_pair(open_path: str | Path, latched_path: str | Path, out: str | Path,
                       produced_by: str = "", metrics: dict | None = None) -> Path:
    """Write the :class:`LatchedPair` of teacher files ``open_path`` (the robot alone) and
    ``latched_path`` (once its latch trips) to ``out``.

    Raises:
        ConfigError: a file is not a teacher, is a pair already, or the two differ in what
            they read or how their actions scale.
    """
    specs = [checked_spec(path, "teacher") for path in (open_path, latched_path)]
    for path, spec in zip((open_path, latched_path), specs):
        if set(spec.inputs) - {LATCH_INPUT} != {"policy", "wrench"} or \
                list(spec.inputs)[:2] != ["policy", "wrench"] or \
                spec.metrics.get("latched_teacher"):
            raise ConfigError(f"{path} reads {', '.join(spec.inputs)}; a latched pair is made "
                              "of single teachers (policy, wrench and at most wrench_latched)")
    fields = ("history", "action_dim", "envelope", "arm_scale_rad", "contract")
    differ = [name for name in fields if getattr(specs[0], name) != getattr(specs[1], name)]
    plain = [{k: v for k, v in spec.inputs.items() if k != LATCH_INPUT} for spec in specs]
    differ += ["inputs"] if plain[0] != plain[1] else []
    if differ:
        raise ConfigError(f"{open_path} and {latched_path} differ in {', '.join(differ)}; "
                          "pair teachers of one embodiment, history and action scaling")
    module = LatchedPair(FileActor(open_path), FileActor(latched_path)).eval()
    spec = replace(specs[0], inputs={**plain[0], LATCH_INPUT: 1},
                   produced_by=produced_by,
                   metrics={"open_teacher": str(open_path),
                            "open_teacher_sha256": file_sha256(open_path),
                            "latched_teacher": str(latched_path),
                            "latched_teacher_sha256": file_sha256(latched_path),
                            **(metrics or {})})
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    return export_policy(module, out, spec)
