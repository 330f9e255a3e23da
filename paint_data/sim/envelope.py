"""Measure the LL command envelope: which constant base commands keep the robot up.

Each grid command (vx, vy, wz) is held for ``seconds`` with the payload in the grasp, the
partner carrying its share vertically and no planar intent; one simulation per command and
payload mass, all stepped as one batch. A command "holds" when no simulation falls or drops
the payload; the tracking ratio is the achieved planar speed (and yaw rate) over the
commanded one in the last half of the run.
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np

from paint_data.sim import spot_constants as spot
from paint_data.sim.env import TERMINATION_REASONS, EnvConfig, TransportEnv
from paint_data.sim.locomotion import CommandEnvelope
from paint_data.sim.profiles import ProfileConfig
from paint_data.sim.scene import PayloadConfig
from paint_data.validation import check_duration, check_mass

__all__ = ["measure_envelope", "envelope_summary", "DEFAULT_GRID"]

DEFAULT_GRID = {
    "vx": (-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5),
    "vy": (-1.0, -0.75, -0.5, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0),
    "wz": (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5),
}


def measure_envelope(masses_kg=(0.0, 5.0, 10.0), grid: dict | None = None,
                     seconds: float = 8.0, seed: int = 0, terrain=None) -> list[dict]:
    """Run the grid for each mass; return one row per (mass, command) with the outcome.

    Rows: ``mass_kg, vx, vy, wz, fell`` (bool), ``reason`` (termination reason or "none"),
    ``speed_ratio`` (achieved / commanded planar speed), ``yaw_ratio``.
    """
    for mass in masses_kg:  # every value checked before minutes of simulation
        check_mass(mass, "masses_kg")
    check_duration(seconds, "seconds")
    grid = grid or DEFAULT_GRID
    commands = np.array(list(itertools.product(grid["vx"], grid["vy"], grid["wz"])))
    rows = []
    for mass in masses_kg:
        config = EnvConfig(num_envs=len(commands), episode_seconds=seconds, auto_reset=False,
                           mass_range_kg=None, payload=PayloadConfig(mass_kg=mass),
                           profile=ProfileConfig(force_max_n=0.0, torque_max_nm=0.0),
                           envelope=(10.0, 10.0, 10.0, 10.0, 100.0),  # no clipping
                           initial_yaw_range_rad=0.0, seed=seed)
        if terrain is not None:
            config = replace(config, terrain=terrain)
        env = TransportEnv(config)
        env.reset()
        arm_pose = env.scene.init_qpos[env.scene.qpos_indices(0, spot.ARM_JOINTS)]
        action = env.encode_action(commands, np.tile(arm_pose, (len(commands), 1)))
        alive = np.ones(len(commands), bool)
        reason = np.zeros(len(commands), int)
        twists = []
        for step in range(config.max_steps):
            _, _, terminated, truncated, info = env.step(action)
            newly = terminated & alive
            reason[newly] = info["termination_reason"][newly]
            alive &= ~terminated
            if step >= config.max_steps // 2:
                twists.append(env.snapshot.base_twist[:, 0])
        twist = np.mean(twists, axis=0)
        speed = np.linalg.norm(commands[:, :2], axis=1)
        for i, (vx, vy, wz) in enumerate(commands):
            rows.append({
                "mass_kg": float(mass), "vx": float(vx), "vy": float(vy), "wz": float(wz),
                "fell": bool(not alive[i]), "reason": TERMINATION_REASONS[reason[i]],
                "speed_ratio": float(np.linalg.norm(twist[i, :2]) / speed[i]) if speed[i] else
                None,
                "yaw_ratio": float(twist[i, 2] / wz) if wz else None,
            })
    return rows


def envelope_summary(rows: list[dict], masses: list[float]) -> dict:
    """Per mass: falls overall and inside the default envelope, and the worst tracking there."""
    clip = CommandEnvelope(*EnvConfig().envelope).clip
    summary = {}
    for mass in masses:
        mine = [r for r in rows if r["mass_kg"] == mass]
        commands = np.array([[r["vx"], r["vy"], r["wz"]] for r in mine])
        inside = [r for r, c in zip(mine, commands) if np.allclose(clip(c), c)]
        summary[str(mass)] = {
            "commands": len(mine), "falls": sum(r["fell"] for r in mine),
            "commands_inside": len(inside), "falls_inside": sum(r["fell"] for r in inside),
            "min_speed_ratio_inside": min(r["speed_ratio"] for r in inside
                                          if r["speed_ratio"] is not None),
            "min_yaw_ratio_inside": min(r["yaw_ratio"] for r in inside
                                        if r["yaw_ratio"] is not None),
            "falling_commands": [[r["vx"], r["vy"], r["wz"]] for r in mine if r["fell"]],
        }
    return summary
