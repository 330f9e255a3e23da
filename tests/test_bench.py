"""Benchmarks (paint_data/bench.py): what they report, not how fast this machine is.

Timings are noise; these tests check the structure of the reports and the bounds that hold
on any machine: a benchmark's timed sections lie inside the call that ran them, so the time
they imply (work / rate) cannot exceed the call's wall time measured here.
"""

import math
import multiprocessing as mp
import time

import pytest

from paint_data.bench import bench_env, bench_load, bench_write
from paint_data.bench_threads import bench_env_threads, bench_train


def _bench(queue):
    queue.put(bench_env((1, 4), seconds=0.3))


def _bench_team(queue):
    queue.put(bench_env((2,), seconds=0.3, robots=4))


def _in_child(target) -> dict:
    """``target(queue)``'s result from a child process (the benchmark pins its process to one
    core); the child must exit cleanly."""
    queue = mp.get_context("spawn").Queue()
    process = mp.get_context("spawn").Process(target=target, args=(queue,))
    process.start()
    result = queue.get(timeout=120)
    process.join()
    assert process.exitcode == 0
    return result


def test_bench_env_of_a_team_reports_robot_steps_against_the_same_model():
    result = _in_child(_bench_team)
    assert result["robots"] == 4
    assert result["robot_steps_per_s"] == 4 * result["env_steps_per_s"]
    assert result["physics_robot_steps_per_s"] == 4 * result["physics_steps_per_s"]
    assert 0 < result["ratio"] < 2


def _finite_positive(value):
    return isinstance(value, float) and math.isfinite(value) and value > 0


def test_bench_env_reports_rates_per_n_and_for_the_largest_n():
    result = _in_child(_bench)
    assert result["substeps"] == 2 and result["n_envs"] == 4
    assert isinstance(result["cpu"], int)  # pinned (Linux has sched_setaffinity)
    assert set(result["per_n"]) == {"1", "4"}
    for n, entry in result["per_n"].items():
        assert set(entry) == {"env_steps_per_s", "robot_steps_per_s", "ratio"}, n
        assert _finite_positive(entry["env_steps_per_s"]) and _finite_positive(entry["ratio"])
        assert entry["robot_steps_per_s"] == entry["env_steps_per_s"]  # one robot
    for key in ("mj_step_per_s", "physics_steps_per_s", "env_steps_per_s", "ratio"):
        assert _finite_positive(result[key]), key
    # the top-level figures are those of the largest N, not of the last or the first
    assert result["env_steps_per_s"] == result["per_n"]["4"]["env_steps_per_s"]
    assert result["ratio"] == result["per_n"]["4"]["ratio"]


def test_io_benchmarks_time_the_work_they_report():
    start = time.perf_counter()
    write = bench_write(n_episodes=2, length=100)
    write_wall = time.perf_counter() - start
    assert write["frames"] == 200
    rates = ("ours_per_s", "ours_one_commit_per_episode_per_s", "lerobot_per_s")
    assert all(_finite_positive(write[k]) for k in rates), write
    assert _finite_positive(write["ratio"]) and _finite_positive(
        write["ratio_one_commit_per_episode"])
    # the three timed writes of the 200 frames run one after another inside the call
    assert sum(write["frames"] / write[k] for k in rates) <= write_wall, (write, write_wall)

    start = time.perf_counter()
    load = bench_load(history=4, n_episodes=3, length=60, lerobot_items=20)
    load_wall = time.perf_counter() - start
    assert load["history"] == 4
    assert all(_finite_positive(load[k]) for k in ("ours_per_s", "lerobot_per_s", "ratio"))
    # ours reads every frame's window (3 * 60) at least once, lerobot 20 items, inside the call
    assert 3 * 60 / load["ours_per_s"] <= load_wall, (load, load_wall)
    assert 20 / load["lerobot_per_s"] <= load_wall, (load, load_wall)


def test_thread_benchmarks_report_rates_speedups_and_identity_without_pinning():
    import json
    import os

    from cli_run import run

    cpus = os.sched_getaffinity(0)
    start = time.perf_counter()
    env = bench_env_threads((1, 2), n_envs=8, seconds=0.2, rounds=2)
    wall = time.perf_counter() - start
    assert os.sched_getaffinity(0) == cpus  # not pinned: the threads need the cores
    assert env["n_envs"] == 8 and env["rounds"] == 2 and env["identical"] is True
    assert set(env["per_threads"]) == {"1", "2"} == set(env["speedup"])
    assert env["speedup"]["1"] == 1.0 and _finite_positive(env["speedup"]["2"])
    assert all(_finite_positive(e["env_steps_per_s"]) for e in env["per_threads"].values())
    assert env["cpus"] == len(cpus)
    assert 2 * 0.2 <= wall  # each count is timed for 2 rounds of 0.1 s inside the call

    train = bench_train((1, 2), envs=4, iterations=1, steps_per_env=8, rounds=1)
    assert train["envs"] == 4 and train["identical"] is True
    for count, entry in train["per_threads"].items():
        assert set(entry) == {"iterations_per_s", "env_steps_per_s", "update_share"}, count
        assert _finite_positive(entry["iterations_per_s"]) and 0 < entry["update_share"] < 1
        # env steps/s counts every env step of an iteration, updates included
        assert entry["env_steps_per_s"] == pytest.approx(entry["iterations_per_s"] * 8 * 4)
    assert train["speedup"]["1"] == 1.0

    result = run("bench", "train", "--threads", "1", "--envs", "2", "--iterations", "1",
                 "--json")
    assert result.returncode == 0, result.stderr[-2000:]
    assert set(json.loads(result.stdout)["per_threads"]) == {"1"}  # one JSON object only
