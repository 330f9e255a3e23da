"""Figures of recorded episodes."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from paint_data.eval.rollout import Trajectory  # noqa: E402
from paint_data.task import FORCE_GAIN_N_PER_M_S, TORQUE_GAIN_NM_PER_RAD_S  # noqa: E402

__all__ = ["plot_episode", "plot_loss_curve"]


def plot_episode(traj: Trajectory, path: str | Path, episode: int = 0, title: str = "",
                 force_gain: float = FORCE_GAIN_N_PER_M_S,
                 torque_gain: float = TORQUE_GAIN_NM_PER_RAD_S) -> Path:
    """Write a 4-panel PNG of one episode: paths, linear velocity, yaw rate, intent wrench."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    alive = traj.alive[:, episode]
    t = traj.time_s[alive]
    pick = lambda a: a[alive, episode]  # noqa: E731
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)

    ax = axes[0, 0]
    for key, label, color in (("base_xy", "robot base", "tab:gray"),
                              ("payload_xy", "payload centre", "tab:brown"),
                              ("partner_xy", "partner handle", "tab:blue")):
        xy = pick(getattr(traj, key))
        ax.plot(xy[:, 0], xy[:, 1], label=label, color=color)
        ax.plot(xy[0, 0], xy[0, 1], "o", color=color, ms=4)
    ax.set(xlabel="x (m)", ylabel="y (m)", title="paths (dots: start)")
    ax.axis("equal")
    ax.legend(loc="best", fontsize=8)

    wrench, command, twist = pick(traj.wrench), pick(traj.base_command), pick(traj.base_twist)
    ax = axes[0, 1]
    for i, (name, color) in enumerate((("vx", "tab:red"), ("vy", "tab:green"))):
        ax.plot(t, wrench[:, i] / force_gain, ":", color=color,
                label=f"{name} intent F/{force_gain:g}")
        ax.plot(t, command[:, i], "--", color=color, alpha=0.7, label=f"{name} commanded")
        ax.plot(t, twist[:, i], color=color, label=f"{name} actual")
    ax.set(xlabel="time (s)", ylabel="m/s", title="linear velocity, heading frame")
    ax.legend(loc="best", fontsize=7, ncol=2)

    ax = axes[1, 0]
    ax.plot(t, wrench[:, 2] / torque_gain, ":", color="tab:purple",
            label=f"intent tau/{torque_gain:g}")
    ax.plot(t, command[:, 2], "--", color="tab:purple", alpha=0.7, label="commanded")
    ax.plot(t, twist[:, 2], color="tab:purple", label="actual")
    ax.set(xlabel="time (s)", ylabel="rad/s", title="yaw rate")
    ax.legend(loc="best", fontsize=8)

    ax = axes[1, 1]
    ax.plot(t, wrench[:, 0], color="tab:red", label="Fx (N)")
    ax.plot(t, wrench[:, 1], color="tab:green", label="Fy (N)")
    ax2 = ax.twinx()
    ax2.plot(t, wrench[:, 2], "--", color="tab:purple", label="tau_z (N·m)")
    title_wrench = "true partner wrench, heading frame"
    if traj.estimated_wrench is not None:
        estimate = pick(traj.estimated_wrench)
        ax.plot(t, estimate[:, 0], color="tab:red", alpha=0.5, lw=0.8, label="Fx estimated")
        ax.plot(t, estimate[:, 1], color="tab:green", alpha=0.5, lw=0.8, label="Fy estimated")
        ax2.plot(t, estimate[:, 2], color="tab:purple", alpha=0.5, lw=0.8,
                 label="tau_z estimated")
        title_wrench = "partner wrench: true and estimated, heading frame"
    ax2.set_ylabel("N·m")
    ax.set(xlabel="time (s)", ylabel="N", title=title_wrench)
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], loc="best", fontsize=8)

    fig.suptitle(title or f"episode {episode}: {traj.mass_kg[episode]:.1f} kg, "
                 f"ended by {traj.reason[episode]}")
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_loss_curve(curve: list[dict], path: str | Path, ylabel: str) -> Path:
    """Log-scale training (and validation) loss per epoch of ``curve`` (records with
    ``train_loss``, optional ``val_loss`` and ``epoch``); a dotted line marks each restart of
    the epoch count (a new training phase, e.g. a DAgger round's data added)."""
    path = Path(path)
    fig, ax = plt.subplots(figsize=(6, 3.2))
    steps = range(1, len(curve) + 1)
    ax.plot(steps, [r["train_loss"] for r in curve], label="train")
    if "val_loss" in curve[0]:
        ax.plot(steps, [r["val_loss"] for r in curve], label="validation")
    phases = [i for i, r in enumerate(curve) if i and r["epoch"] == 1]
    for i in phases:
        ax.axvline(i + 0.5, color="grey", lw=0.8, ls=":")
    ax.set_yscale("log")
    ax.set_xlabel("epoch" + (" (dotted: a new phase's data added)" if phases else ""))
    ax.set_ylabel(ylabel)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
