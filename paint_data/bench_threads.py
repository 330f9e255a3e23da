"""Thread benchmarks: the env and PPO training on 1 thread against more, in one run.

Unlike :mod:`paint_data.bench`, nothing here pins the process to one CPU. Each thread count's
measurements alternate with the others' (``rounds`` times, best kept), so a neighbour's load
hits every count alike; each benchmark also checks that the counts computed the same numbers.
"""

from __future__ import annotations

import contextlib
import io
import time

import numpy as np

from paint_data.policies import make_policy
from paint_data.sim.env import EnvConfig, TransportEnv
from paint_data.threads import available_cpus

__all__ = ["bench_env_threads", "bench_train"]


def _default_threads() -> tuple[int, ...]:
    return tuple(sorted({1, available_cpus()}))


def _speedups(rates: dict[int, float]) -> dict[str, float]:
    first = rates[min(rates)]
    return {str(t): rate / first for t, rate in rates.items()}


def _same_rollout(envs: list[TransportEnv], steps: int, seed: int) -> bool:
    """Whether every env (one per thread count) gives bit-identical observations and
    rewards over ``steps`` admittance steps from the same reset."""
    runs = []
    for env in envs:
        policy = make_policy("admittance", env)
        obs = env.reset(seed=seed)
        trace = []
        for _ in range(steps):
            obs, reward, *_ = env.step(policy.act(obs))
            trace.append((reward.copy(), {k: v.copy() for k, v in obs.items()}))
        runs.append(trace)
    return all(np.array_equal(ra, rb) and all(np.array_equal(oa[k], ob[k]) for k in oa)
               for other in runs[1:] for (ra, oa), (rb, ob) in zip(runs[0], other))


def bench_env_threads(threads=None, n_envs: int = 64, seconds: float = 3.0, seed: int = 0,
                      rounds: int = 3) -> dict:
    """Env control steps/s (physics + LL + admittance HL) at ``n_envs`` for each thread
    count (default: 1 and every available CPU), alternating, best of ``rounds``.

    Returns ``per_threads`` {count: {env_steps_per_s}}, ``speedup`` {count: rate / rate at
    the fewest threads}, ``identical`` (the counts' rollouts are bit-identical), ``cpus``.
    """
    threads = tuple(threads or _default_threads())
    envs = {t: TransportEnv(EnvConfig(num_envs=n_envs, seed=seed, nthread=t)) for t in threads}
    identical = _same_rollout(list(envs.values()), 25, seed)
    state = {}
    for t, env in envs.items():
        policy = make_policy("admittance", env)
        state[t] = (policy, env.reset(seed=seed))
    best = dict.fromkeys(threads, 0.0)
    for _ in range(rounds):
        for t, env in envs.items():
            policy, obs = state[t]
            steps, start = 0, time.perf_counter()
            while time.perf_counter() - start < seconds / rounds:
                for _ in range(10):
                    obs, *_ = env.step(policy.act(obs))
                steps += 10
            best[t] = max(best[t], steps * n_envs / (time.perf_counter() - start))
            state[t] = (policy, obs)
    return {"n_envs": n_envs, "cpus": available_cpus(), "rounds": rounds,
            "per_threads": {str(t): {"env_steps_per_s": r} for t, r in best.items()},
            "speedup": _speedups(best), "identical": identical}


def bench_train(threads=None, envs: int = 64, iterations: int = 3, steps_per_env: int = 24,
                seed: int = 0, rounds: int = 2) -> dict:
    """PPO (the teacher's rsl_rl runner as ``train-teacher`` builds it, no warm start) for
    each thread count (default: 1 and every available CPU): iterations/s and env steps/s
    including the updates.

    One runner per count; after a warm-up iteration each runs ``iterations`` iterations per
    round, counts alternating, best of ``rounds``; torch is reseeded before each so every
    runner sees the same random numbers. Returns ``per_threads`` {count: {iterations_per_s,
    env_steps_per_s, update_share}}, ``speedup`` (env steps/s over the fewest threads'),
    ``identical`` (the actors' weights are bit-identical afterwards), ``cpus``.
    """
    import tempfile

    import torch

    from paint_data.models.teacher import build_runner
    from paint_data.models.teacher_config import TeacherConfig

    threads = tuple(threads or _default_threads())
    runners, update_seconds = {}, {}
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(io.StringIO()):
        for t in threads:
            config = TeacherConfig(out=tmp, envs=envs, iterations=iterations, bc_steps=0,
                                   steps_per_env=steps_per_env, seed=seed, threads=t)
            torch.manual_seed(seed)
            runner = build_runner(config, log_dir=None)
            update_seconds[t] = _time_updates(runner.alg)
            runners[t] = runner
        best = dict.fromkeys(threads, (0.0, 0.0))
        for block in range(rounds + 1):  # block 0 warms up
            for t, runner in runners.items():
                torch.manual_seed(seed + block)
                update_seconds[t][0] = 0.0
                start = time.perf_counter()
                runner.learn(1 if block == 0 else iterations)
                wall = time.perf_counter() - start
                if block and iterations / wall > best[t][0]:
                    best[t] = (iterations / wall, update_seconds[t][0] / wall)
        weights = [runner.alg.actor.state_dict() for runner in runners.values()]
    num_envs = sum(env.n for env in runners[threads[0]].env.envs)
    rates = {t: best[t][0] * steps_per_env * num_envs for t in threads}
    return {"envs": num_envs, "iterations": iterations, "steps_per_env": steps_per_env,
            "cpus": available_cpus(), "rounds": rounds,
            "per_threads": {str(t): {"iterations_per_s": best[t][0],
                                     "env_steps_per_s": rates[t], "update_share": best[t][1]}
                            for t in threads},
            "speedup": _speedups(rates),
            "identical": all(torch.equal(w[k], weights[0][k])
                             for w in weights[1:] for k in weights[0])}


def _time_updates(algorithm) -> list[float]:
    """Wrap ``algorithm.update`` to add its seconds to the returned one-element list."""
    spent = [0.0]
    update = algorithm.update

    def timed(*args, **kwargs):
        start = time.perf_counter()
        try:
            return update(*args, **kwargs)
        finally:
            spent[0] += time.perf_counter() - start

    algorithm.update = timed
    return spent
