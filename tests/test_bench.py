import multiprocessing as mp

from paint_data.bench import bench_env


def _bench(queue):
    queue.put(bench_env((1, 4), seconds=0.3))


def test_bench_env_reports_rates_and_their_ratio():
    # in a child process: the benchmark pins its process to one core
    queue = mp.get_context("spawn").Queue()
    process = mp.get_context("spawn").Process(target=_bench, args=(queue,))
    process.start()
    result = queue.get(timeout=120)
    process.join()
    assert set(result) >= {"env_steps_per_s", "physics_steps_per_s", "ratio"}
    assert result["n_envs"] == 4 and result["env_steps_per_s"] > 0
    assert abs(result["ratio"] - result["env_steps_per_s"] / result["physics_steps_per_s"]) < 1e-9
    assert result["per_n"]["1"]["env_steps_per_s"] < result["per_n"]["4"]["env_steps_per_s"]
