"""Collection on a multi-node Ray cluster started here (``ray.cluster_utils.Cluster``: a head
and two worker nodes, one CPU each): tasks on every node, a worker node's raylet killed
mid-run, the head killed mid-run, and addresses nobody answers at.

The nodes are processes of this machine; the driver is a child process of ``collect`` and
attaches to the head's raylet, so killing a worker node leaves it running. Each test prints
what it saw (nodes, tasks per node, retried tasks); ``pytest -s`` shows it.
"""

import json
import os
import re
import signal
import socket
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from cli_run import one_error_line, run
from small_data import collect_small, read_data

from paint_data.datasets.inspect import inspect_dataset
from paint_data.errors import ClusterError
from paint_data.sim.env import EnvConfig

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="reads /proc to find tasks")

EPISODES = 9  # one per task: after the first commit every node still runs ~2 tasks
ENV = EnvConfig(episode_seconds=6.0)  # ~0.8 s per task: a busy node is seen in time


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The undisturbed run's data: the same episodes from one local worker, one batch."""
    path = tmp_path_factory.mktemp("ray_reference") / "local"
    collect_small(path, episodes=EPISODES, batch_size=EPISODES, env=ENV)
    return read_data(path)


@pytest.fixture
def cluster():
    """A head and two worker nodes of one CPU each."""
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, connect=False,
                      head_node_args={"num_cpus": 1, "include_dashboard": False})
    for _ in range(2):
        cluster.add_node(num_cpus=1)
    cluster.wait_for_nodes()
    yield cluster
    cluster.shutdown()


def _collect(path, address, **kw):
    return collect_small(path, episodes=EPISODES, batch_size=1, workers=3, backend="ray",
                         ray_address=address, env=ENV, **kw)


def _assert_same_data(path, reference):
    data = read_data(path)
    assert data.keys() == reference.keys()
    for name in reference:
        np.testing.assert_array_equal(data[name], reference[name], err_msg=name)


def _remove_kept_log(message: str) -> None:
    """Delete the Ray log a failed run keeps (and names in its error) for the user."""
    match = re.search(r"Ray's log: (\S+)\)", message)
    assert match, message
    Path(match.group(1)).unlink()


def _raylet_pid(node) -> int:
    return node.all_processes["raylet"][0].process.pid


def _wait_until_running_a_task(raylet_pid: int, timeout: float = 30.0) -> int:
    """The pid of a worker process of the node whose raylet is ``raylet_pid`` while it runs a
    collection task (Ray titles it ``ray::_attempt``)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                with open(f"/proc/{entry}/stat") as stat:
                    parent = int(stat.read().rsplit(")", 1)[1].split()[1])
                with open(f"/proc/{entry}/cmdline") as cmdline:
                    title = cmdline.read()
            except OSError:
                continue
            if parent == raylet_pid and title.startswith("ray::_attempt"):
                return int(entry)
        time.sleep(0.002)
    raise AssertionError(f"no task started on the node of raylet {raylet_pid}")


class _KillWhenBusy:
    """Kills a node from a thread of its own once the first episode is committed and the node
    runs a task. (The progress callback only flags the commit: blocking it would stop the
    parent reading the driver's pipe, and with it the driver submitting tasks.)"""

    def __init__(self, raylet_pid: int, kill):
        self.committed, self.seen = threading.Event(), {}
        self._thread = threading.Thread(target=self._run, args=(raylet_pid, kill), daemon=True)
        self._thread.start()

    def progress(self, episodes: int, frames: int) -> None:
        self.seen.setdefault("first_commit_episodes", episodes)
        self.seen["episodes"] = episodes
        self.committed.set()

    def _run(self, raylet_pid: int, kill) -> None:
        self.committed.wait()
        try:
            self.seen["busy_worker"] = _wait_until_running_a_task(raylet_pid)
            self.seen["committed_at_kill"] = self.seen["episodes"]
            kill()
            self.seen["killed"] = True
        except Exception as error:  # noqa: BLE001 - reported by finished()
            self.seen["error"] = repr(error)

    def finished(self) -> dict:
        self._thread.join(timeout=60)
        assert self.seen.get("killed"), self.seen
        return self.seen


def test_tasks_land_on_every_node_and_the_dataset_equals_a_local_run(cluster, reference,
                                                                     tmp_path):
    summary = _collect(tmp_path / "ray", cluster.address)
    report = summary["ray"]
    nodes = {n["node_id"] for n in report["nodes"]}
    print("\nmulti-node:", json.dumps({"nodes": len(nodes),
                                       "tasks_per_node": report["tasks_per_node"],
                                       "frames_per_s": round(summary["frames_per_s"], 1)}))
    assert len(nodes) == 3 and report["driver_node"] in nodes
    assert set(report["tasks_per_node"]) == nodes  # every node ran tasks
    assert sum(report["tasks_per_node"].values()) == EPISODES
    assert report["retried_tasks"] == []
    assert summary["episodes"] == EPISODES and summary["threads"] == 1
    _assert_same_data(tmp_path / "ray", reference)


def test_a_worker_node_killed_mid_run_has_its_task_retried_and_loses_nothing(
        cluster, reference, tmp_path):
    from paint_data.collect.run import CollectConfig, collect

    victim = next(iter(cluster.worker_nodes))
    raylet = _raylet_pid(victim)
    killer = _KillWhenBusy(raylet, lambda: os.kill(raylet, signal.SIGKILL))
    out = tmp_path / "lost"
    summary = collect(CollectConfig(out=str(out), episodes=EPISODES, batch_size=1, workers=3,
                                    backend="ray", ray_address=cluster.address, env=ENV),
                      progress=killer.progress)
    killed = killer.finished()
    report = summary["ray"]
    print("\nlost node:", json.dumps({**killed, "killed_node": victim.node_id[:8],
                                      "tasks_per_node": {k[:8]: v for k, v in
                                                         report["tasks_per_node"].items()},
                                      "retried_tasks": [
                                          {"first": t["first"],
                                           "nodes": [n[:8] for n in t["nodes"]]}
                                          for t in report["retried_tasks"]],
                                      "episodes": summary["episodes"]}))
    assert 1 <= killed["committed_at_kill"] < EPISODES  # mid-run
    retried = report["retried_tasks"]
    assert retried, "the task running on the killed node must run again"
    for task in retried:  # started on the victim, finished on a node that survived
        assert victim.node_id in task["nodes"][:-1] and task["nodes"][-1] != victim.node_id
    assert sum(report["tasks_per_node"].values()) == EPISODES
    assert inspect_dataset(out)["problems"] == [] and summary["episodes"] == EPISODES
    _assert_same_data(out, reference)  # no episode lost or duplicated, same values


def test_the_head_going_away_stops_the_run_and_resume_completes_it(cluster, reference,
                                                                   tmp_path):
    from paint_data.collect.run import CollectConfig, collect

    killer = _KillWhenBusy(_raylet_pid(cluster.head_node), lambda: cluster.remove_node(
        cluster.head_node, allow_graceful=False))  # SIGKILL, GCS and raylet alike
    out, address = tmp_path / "headless", cluster.address
    config = dict(out=str(out), episodes=EPISODES, batch_size=1, workers=3, env=ENV)
    started = time.monotonic()
    with pytest.raises(ClusterError) as error:
        collect(CollectConfig(**config, backend="ray", ray_address=address),
                progress=killer.progress)
    killer.finished()
    message = str(error.value)
    print(f"\nhead lost: stopped after {time.monotonic() - started:.0f} s: {message}")
    _remove_kept_log(message)
    assert "went away mid-run" in message and "--resume" in message
    assert "\n" not in message and address in message
    committed = inspect_dataset(out)
    assert committed["problems"] == [] and 1 <= committed["episodes"] < EPISODES
    summary = collect(CollectConfig(**config, resume=True))  # here, on the local backend
    assert summary["new_episodes"] == EPISODES - committed["episodes"]
    assert inspect_dataset(out)["problems"] == []
    _assert_same_data(out, reference)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_an_unreachable_ray_address_fails_fast_with_one_line(tmp_path):
    address = f"127.0.0.1:{_free_port()}"  # nothing listens there
    started = time.monotonic()
    result = run("collect", "--out", str(tmp_path / "ds"), "--episodes", "1",
                 "--episode-seconds", "1", "--backend", "ray", "--ray-address", address)
    assert time.monotonic() - started < 30
    one_error_line(result, address, "ray start --head")  # and no Ray log lines
    assert result.stdout == ""


def test_an_address_that_is_not_a_ray_head_fails_within_30_s(tmp_path):
    with socket.socket() as silent:  # accepts connections, never answers
        silent.bind(("127.0.0.1", 0))
        silent.listen()
        address = f"127.0.0.1:{silent.getsockname()[1]}"
        started = time.monotonic()
        with pytest.raises(ClusterError, match="cannot connect to the Ray cluster at "
                                               + address.replace(".", r"\.")) as error:
            collect_small(tmp_path / "ds", episodes=1, batch_size=1, backend="ray",
                          ray_address=address)
        assert time.monotonic() - started < 30
    _remove_kept_log(str(error.value))
