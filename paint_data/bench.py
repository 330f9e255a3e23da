"""Benchmarks: throughput of the environment against bare physics, measured in one process.

Figures are ratios taken in one run (the machines are shared and noisy); the process pins
itself to one CPU so "per core" means what it says.
"""

from __future__ import annotations

import os
import time

import mujoco
import numpy as np

from paint_data.policies import make_policy
from paint_data.sim import spot_constants as spot
from paint_data.sim.env import EnvConfig, TransportEnv

__all__ = ["bench_env", "pin_to_one_core"]


def pin_to_one_core() -> int | None:
    """Restrict this process to one CPU; return its index (None where unsupported)."""
    if not hasattr(os, "sched_setaffinity"):
        return None
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return cpu


def _physics_rate(env: TransportEnv, seconds: float) -> float:
    """mj_step calls per second on one MjData of the env's model, robot standing."""
    model = env.model
    data = mujoco.MjData(model)
    data.qpos[:] = env.scene.init_qpos
    data.ctrl[env._actuators] = np.concatenate(
        [spot.STANDING_LEGS, spot.ARM_DEFAULT, [spot.GRIPPER_CLOSED]])
    for _ in range(200):
        mujoco.mj_step(model, data)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(500):
            mujoco.mj_step(model, data)
        steps += 500
    return steps / (time.perf_counter() - start)


def _env_rate(n: int, seconds: float, seed: int) -> tuple[float, TransportEnv]:
    env = TransportEnv(EnvConfig(num_envs=n, seed=seed))
    policy = make_policy("admittance", env)
    obs = env.reset()
    for _ in range(20):
        obs, *_ = env.step(policy.act(obs))
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(25):
            obs, *_ = env.step(policy.act(obs))
        steps += 25
    return steps * n / (time.perf_counter() - start), env


def bench_env(n_envs=(1, 64), seconds: float = 3.0, seed: int = 0) -> dict:
    """Control steps per second of the env (physics + LL + admittance HL) for each N, and of
    bare physics (mj_step rate / 2 substeps), both on one core.

    ``env_steps_per_s``, ``physics_steps_per_s`` and ``ratio`` refer to the largest N.
    """
    cpu = pin_to_one_core()
    result = {"cpu": cpu, "substeps": spot.N_SUBSTEPS, "per_n": {}}
    env = None
    for n in n_envs:
        rate, env = _env_rate(n, seconds, seed)
        result["per_n"][str(n)] = {"env_steps_per_s": rate}
    mj_rate = _physics_rate(env, seconds)
    physics = mj_rate / spot.N_SUBSTEPS
    result["mj_step_per_s"] = mj_rate
    for entry in result["per_n"].values():
        entry["ratio"] = entry["env_steps_per_s"] / physics
    largest = result["per_n"][str(max(n_envs))]
    result.update(n_envs=max(n_envs), env_steps_per_s=largest["env_steps_per_s"],
                  physics_steps_per_s=physics, ratio=largest["ratio"])
    return result
