"""Benchmarks (paint_data/bench.py): what they report, not how fast this machine is.

Timings are noise; these tests check the structure of the reports and the bounds that hold
on any machine: a benchmark's timed sections lie inside the call that ran them, so the time
they imply (work / rate) cannot exceed the call's wall time measured here.
"""

import math
import multiprocessing as mp
import time

from paint_data.bench import bench_env, bench_load, bench_write


def _bench(queue):
    queue.put(bench_env((1, 4), seconds=0.3))


def _finite_positive(value):
    return isinstance(value, float) and math.isfinite(value) and value > 0


def test_bench_env_reports_rates_per_n_and_for_the_largest_n():
    # in a child process: the benchmark pins its process to one core
    queue = mp.get_context("spawn").Queue()
    process = mp.get_context("spawn").Process(target=_bench, args=(queue,))
    process.start()
    result = queue.get(timeout=120)
    process.join()
    assert process.exitcode == 0
    assert result["substeps"] == 2 and result["n_envs"] == 4
    assert isinstance(result["cpu"], int)  # pinned (Linux has sched_setaffinity)
    assert set(result["per_n"]) == {"1", "4"}
    for n, entry in result["per_n"].items():
        assert set(entry) == {"env_steps_per_s", "ratio"}, n
        assert _finite_positive(entry["env_steps_per_s"]) and _finite_positive(entry["ratio"])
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
