"""Figures of recorded episodes."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from paint_data.eval.rollout import Trajectory  # noqa: E402
from paint_data.task import FORCE_GAIN_N_PER_M_S, TORQUE_GAIN_NM_PER_RAD_S  # noqa: E402

__all__ = ["plot_episode", "plot_loss_curve", "history_axis"]

# one colour per robot of a team (the leader is tab:blue)
ROBOT_COLORS = ("tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink",
                "tab:olive", "tab:cyan")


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


def history_axis(ax, histories, ylabel: str, log_y: bool = False) -> None:
    """An axis whose x is the history H (frames at 50 Hz), log base 2, ticks at ``histories``."""
    ax.set_xscale("log", base=2)
    ax.set_xticks(histories, [str(h) for h in histories])
    ax.set_xlabel("history H (frames at 50 Hz)")
    ax.set_ylabel(ylabel)
    if log_y:
        ax.set_yscale("log")
    ax.grid(alpha=0.3)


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


def _robot_outline(ax, base_xy, yaw, color, label=None):
    """A Spot footprint (1.1 x 0.5 m) at ``base_xy`` facing ``yaw``, top view."""
    from matplotlib.patches import Rectangle
    from matplotlib.transforms import Affine2D

    box = Rectangle((-0.55, -0.25), 1.1, 0.5, facecolor=color, alpha=0.35, edgecolor=color,
                    label=label)
    box.set_transform(Affine2D().rotate(yaw).translate(*base_xy) + ax.transData)
    ax.add_patch(box)
    ax.annotate("", xy=(base_xy[0] + 0.45 * np.cos(yaw), base_xy[1] + 0.45 * np.sin(yaw)),
                xytext=base_xy, arrowprops=dict(arrowstyle="->", color=color))


def _payload_outline(ax, payload, center=(0.0, 0.0), yaw=0.0):
    from matplotlib.patches import Circle, Rectangle
    from matplotlib.transforms import Affine2D

    if payload.shape == "cylinder":
        patch = Circle(center, 0.5 * payload.size_m[0], facecolor="#8c5a33", alpha=0.5)
    else:
        length, width, _ = payload.size_m
        patch = Rectangle((-0.5 * length, -0.5 * width), length, width, facecolor="#8c5a33",
                          alpha=0.5)
        patch.set_transform(Affine2D().rotate(yaw).translate(*center) + ax.transData)
    ax.add_patch(patch)


def plot_layouts(path: str | Path, reach_m: float = 1.0) -> Path:
    """Top view of every payload preset's grasp layout for every team size a preset holds
    (1-8 robots): payload, grasp points, robot footprints (facing their heading; bases
    ``reach_m`` behind the grasp) and the leader's handle."""
    from paint_data.sim.scene import GRASP_LAYOUTS, PayloadConfig, grasp_mounts

    presets = list(GRASP_LAYOUTS)
    sizes = sorted(set().union(*GRASP_LAYOUTS.values()))
    fig, axes = plt.subplots(len(presets), len(sizes), figsize=(3.0 * len(sizes),
                                                                 3.0 * len(presets)))
    colors = ROBOT_COLORS
    for row, preset in enumerate(presets):
        payload = PayloadConfig(preset=preset)
        for col, robots in enumerate(sizes):
            ax = axes[row, col]
            ax.set_aspect("equal")
            ax.set_xlim(-3.2, 2.2)
            ax.set_ylim(-2.4, 2.4)
            ax.set_xticks([])
            ax.set_yticks([])
            if robots not in GRASP_LAYOUTS[preset]:
                ax.text(0, 0, f"{preset}: no layout\nfor {robots} robots", ha="center",
                        va="center", color="0.5")
                continue
            _payload_outline(ax, payload)
            for k, mount in enumerate(grasp_mounts(payload, robots)):
                grasp = np.asarray(mount.grasp_xy)
                base = grasp - reach_m * np.array([np.cos(mount.yaw), np.sin(mount.yaw)])
                _robot_outline(ax, base, mount.yaw, colors[k])
                ax.plot(*grasp, "o", color=colors[k], ms=5)
                ax.text(*base, f"r{k}", ha="center", va="center", fontsize=8)
            ax.plot(*payload.handle_xy, "s", color="tab:blue", ms=8)
            ax.annotate("leader", payload.handle_xy, xytext=(6, 6), textcoords="offset points",
                        color="tab:blue", fontsize=8)
            ax.set_title(f"{preset}, {robots} robot{'s' if robots > 1 else ''}", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return Path(path)


def plot_team_paths(robots: list[Trajectory], path: str | Path, episode: int = 0,
                    title: str = "") -> Path:
    """Top view of one team episode: every robot's base path, the payload's and the leader
    handle's, with start and end marked; beside it, the leader's push and each robot's
    received planar force over time."""
    alive = robots[0].alive[:, episode]
    fig, (ax, ax_force) = plt.subplots(1, 2, figsize=(12, 5))
    colors = ROBOT_COLORS
    for k, traj in enumerate(robots):
        xy = traj.base_xy[alive, episode]
        ax.plot(xy[:, 0], xy[:, 1], color=colors[k % len(colors)], label=f"robot {k} base")
        ax.plot(*xy[0], "o", color=colors[k % len(colors)])
        ax.plot(*xy[-1], "x", color=colors[k % len(colors)])
    payload = robots[0].payload_xy[alive, episode]
    leader = robots[0].partner_xy[alive, episode]
    ax.plot(payload[:, 0], payload[:, 1], color="#8c5a33", lw=2.5, label="payload")
    ax.plot(leader[:, 0], leader[:, 1], color="tab:blue", ls="--", label="leader handle")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    time_s = robots[0].time_s[alive]
    if robots[0].leader_wrench is not None:
        ax_force.plot(time_s, np.linalg.norm(robots[0].leader_wrench[alive, episode, :2],
                                             axis=-1), color="tab:blue", lw=2,
                      label="|leader push| (N)")
    for k, traj in enumerate(robots):
        ax_force.plot(time_s, np.linalg.norm(traj.wrench[alive, episode, :2], axis=-1),
                      color=colors[k % len(colors)], alpha=0.8, label=f"|robot {k} received| (N)")
    ax_force.set_ylabel("planar force (N)")
    return _save_with_time_axis(fig, ax_force, path, title)


def _save_with_time_axis(fig, ax, path: str | Path, title: str) -> Path:
    """Label ``ax``'s time axis, title and save ``fig``, close it."""
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return Path(path)


def plot_partner_episode(traj: Trajectory, path: str | Path, episode: int = 0,
                         title: str = "") -> Path:
    """One episode with an emergent leader: its hidden reference path, the handle's and the
    payload's paths (top view), and the leader's planar force and yaw torque over time."""
    alive = traj.alive[:, episode]
    fig, (ax, ax_force) = plt.subplots(1, 2, figsize=(12, 4.8))
    if traj.leader_reference is not None:
        ref = traj.leader_reference[alive, episode]
        ax.plot(ref[:, 0], ref[:, 1], color="0.4", ls=":", lw=2, label="leader's reference")
    handle = traj.partner_xy[alive, episode]
    payload = traj.payload_xy[alive, episode]
    base = traj.base_xy[alive, episode]
    ax.plot(handle[:, 0], handle[:, 1], color="tab:blue", label="handle")
    ax.plot(payload[:, 0], payload[:, 1], color="#8c5a33", lw=2.5, label="payload")
    ax.plot(base[:, 0], base[:, 1], color="tab:red", label="robot base")
    ax.plot(*handle[0], "o", color="tab:blue")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    time_s = traj.time_s[alive]
    if traj.leader_wrench is not None:
        force = traj.leader_wrench[alive, episode]
        ax_force.plot(time_s, np.linalg.norm(force[:, :2], axis=-1), color="tab:blue",
                      label="|F_leader| (N)")
        ax_force.plot(time_s, force[:, 2], color="tab:green",
                      label="tau_z about the grasp (N·m)")
    return _save_with_time_axis(fig, ax_force, path, title)
