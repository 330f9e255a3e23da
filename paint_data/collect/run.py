"""Collection: episode tasks run in worker processes (or on Ray), committed in order.

Episode ``i`` of a run is seeded by ``(seed, i)`` alone, and a simulated episode does not
depend on which other episodes share its batch (physics per simulation, the LL policy row by
row, all noise drawn from the episode's own generator). So the dataset's contents are the
same whatever the number of workers, the backend or how often the run was resumed.

Work is cut into tasks of ``batch_size`` consecutive episodes; a worker simulates one task as
one batch of environments and returns its episodes (frames, metadata, MCAP bytes). The parent
commits each task's episodes to the dataset in episode order (``DatasetWriter.commit``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from paint_data.collect.ray_backend import RayCollection, check_address
from paint_data.collect.task import run_task, task_features
from paint_data.config import dump_config, from_dict, write_config
from paint_data.datasets.foxglove import write_foxglove_layout
from paint_data.datasets.lock import DatasetLock
from paint_data.datasets.writer import DATASET_CONFIG, DatasetWriter
from paint_data.errors import ConfigError
from paint_data.policies import check_policy_name
from paint_data.policies.analytic import analytic_history
from paint_data.policies.estimated import check_estimator, check_latched_estimator
from paint_data.policies.team import check_team_policies, policy_names
from paint_data.provenance import file_sha256, git_commit
from paint_data.sim.env_config import EnvConfig, env_scene, episode_seed
from paint_data.sim.render import CAMERAS
from paint_data.threads import available_cpus
from paint_data.validation import (
    MAX_ENVS,
    MAX_WORKERS,
    check_count,
    check_output_dir,
    check_seed,
)

__all__ = ["CollectConfig", "collect", "run_task", "episode_seed"]

FORMATS = ("lerobot", "mcap")
BACKENDS = ("local", "ray")


@dataclass
class CollectConfig:
    """A collection run.

    Attributes:
        out: dataset directory.
        policy: acting policy name (see ``paint_data.policies``), or for a team
            (``env.robots`` > 1) a list of one name per robot (robot 0 first).
        episodes: total episodes the dataset should hold.
        env: the environment (``num_envs`` is ignored: tasks set their own batch size).
        seed: run seed; episode i is seeded by (seed, i) (``env.seed`` is set to it).
        workers: local worker processes (``local`` backend) or concurrent Ray tasks.
        threads: CPU threads of each worker or Ray task (its physics batch and LL; a Ray task
            asks for as many CPUs). None: the CPUs available to this process shared out over
            the local workers (at least one each, so workers x threads does not oversubscribe
            the machine), or 1 per Ray task. The dataset is the same at any count.
        backend: ``local`` or ``ray``.
        ray_address: Ray cluster address, ``HOST:PORT``, ``ray://HOST:PORT`` or ``auto``
            (None starts a local Ray instance); see ``paint_data.collect.ray_backend``.
        resume: continue the dataset at ``out`` instead of creating it.
        formats: what to write: ``lerobot`` and/or ``mcap``.
        batch_size: episodes per task, simulated side by side in one worker.
        label_teacher: a teacher policy file whose action distribution is stored for every
            frame while ``policy`` acts (DAgger labelling), or None.
        estimator: an intent estimator file run in the loop: the policy sees its estimate
            instead of the true wrench, and frames record ``observation.estimated.wrench``
            (teacher labels still use the true wrench); or None.
        estimator_mode: ``drive`` (the policy acts on the estimate) or ``observe`` (it keeps
            the true wrench; the estimate is only recorded).
        latched_estimator: with a driving ``estimator`` and the oscillation latch
            (``env.oscillation_lowpass_s``), a second estimator file or ``analytic[:H]``
            whose estimate the latch watches and which drives the rows it has tripped
            (recorded as their ``observation.estimated.wrench``); or None.
        sim_state: record the simulator state of every frame (``sim.*``, float64) for exact
            replay and rendering (``paint-data replay`` / ``render``).
        video: a camera (``follow``, ``top``, ``side``) to add as the video feature
            ``observation.images.<camera>`` (rendered from the recorded states, encoded as
            lerobot encodes), or None.
        video_size: (height, width) of the video feature (pixels).
        video_overlay: draw the partner's force arrow and a text line (time, mass, |F|) into
            the video, for people watching it; False renders the scene alone, which is what
            an image policy trained on the dataset should see (the overlay shows the intent,
            privileged information) and what ``--policy lerobot:...`` renders.
    """

    out: str
    policy: str | list[str] = "admittance"
    episodes: int = 16
    env: EnvConfig = field(default_factory=EnvConfig)
    seed: int = 0
    workers: int = 1
    threads: int | None = None
    backend: str = "local"
    ray_address: str | None = None
    resume: bool = False
    formats: tuple[str, ...] = FORMATS
    batch_size: int = 64
    label_teacher: str | None = None
    estimator: str | None = None
    estimator_mode: str = "drive"
    latched_estimator: str | None = None
    sim_state: bool = False
    video: str | None = None
    video_size: tuple[int, int] = (240, 320)
    video_overlay: bool = True

    def __post_init__(self) -> None:
        check_seed(self.seed, "--seed")
        if self.env.seed != self.seed:  # one seed: episode i is seeded by (seed, i)
            self.env = replace(self.env, seed=self.seed)
        check_output_dir(self.out, "--out", dataset=True)
        check_count(self.episodes, "--episodes")
        check_count(self.workers, "--workers", 1, MAX_WORKERS)
        if self.threads is not None:
            check_count(self.threads, "--threads", 1, MAX_WORKERS)
        check_count(self.batch_size, "--batch-size", 1, MAX_ENVS)
        check_seed(self.seed, "--seed")
        if self.backend not in BACKENDS:
            raise ConfigError(f"unknown backend {self.backend!r}; choose local or ray")
        check_address(self.ray_address)
        unknown = [f for f in self.formats if f not in FORMATS]
        if unknown or not self.formats:
            raise ConfigError(f"unknown format {unknown[0] if unknown else ''!r}; --formats "
                              f"takes a comma-separated subset of {', '.join(FORMATS)}")
        if "lerobot" not in self.formats:
            raise ConfigError("--formats must include lerobot (the dataset is the commit log)")
        if self.env.mixed:
            raise ConfigError(f"a dataset records one embodiment, and this team is "
                              f"{'+'.join(self.env.team_embodiments)}; mixed teams run in "
                              "`paint-data eval --team-embodiments` (not recorded yet)")
        check_team_policies(self.policies, self.env)
        if self.label_teacher is not None:
            check_policy_name(f"teacher:{self.label_teacher}", self.env)
        if self.video is not None and self.video not in CAMERAS:
            raise ConfigError(f"unknown --video camera {self.video!r}; choose one of "
                              f"{', '.join(CAMERAS)}")
        if min(self.video_size) < 16:
            raise ConfigError(f"--video-size must be at least 16x16 pixels, got "
                              f"{self.video_size[1]}x{self.video_size[0]}")
        if self.estimator is not None:
            check_estimator(self.estimator, self.estimator_mode, self.env)
        if self.latched_estimator is not None:
            check_latched_estimator(self.latched_estimator, self.estimator,
                                    self.estimator_mode, self.env)

    @property
    def policies(self) -> list[str]:
        """The acting policy names (one, or one per robot)."""
        return policy_names(self.policy)

    @property
    def task_threads(self) -> int:
        """Threads of each worker or Ray task (``threads`` resolved)."""
        if self.threads is not None:
            return self.threads
        return 1 if self.backend == "ray" else max(1, available_cpus() // self.workers)

    def run_record(self) -> dict:
        """What identifies the run in the dataset's sidecar (resume must match it; threads
        do not change the data, so any count resumes)."""
        env = dump_config(replace(self.env, num_envs=1, auto_reset=False, nthread=1))
        files = {}
        for k, name in enumerate(self.policies):
            if ":" in name:
                path = name.partition(":")[2]
                files["policy" if k == 0 else f"policy_r{k}"] = {"path": path,
                                                               "sha256": file_sha256(path)}
        for key in ("estimator", "latched_estimator"):
            path = getattr(self, key)
            if path and analytic_history(path) is None:  # analytic: no file
                files[key] = {"path": path, "sha256": file_sha256(path)}
        if self.label_teacher:
            files["label_teacher"] = {"path": self.label_teacher,
                                      "sha256": file_sha256(self.label_teacher)}
        return {"policy": self.policy, "label_teacher": self.label_teacher,
                "estimator": self.estimator,
                "estimator_mode": self.estimator_mode if self.estimator else None,
                "policy_files": files, "seed": self.seed, "env": env,
                "formats": list(self.formats), "episodes": self.episodes,
                "workers": self.workers, "backend": self.backend,
                "commit": git_commit(), "simulator": _simulator(),
                # only when set, so datasets collected before these options still resume
                **({"sim_state": True} if self.sim_state else {}),
                **({"latched_estimator": self.latched_estimator}
                   if self.latched_estimator else {}),
                **({"video": self.video, "video_size": list(self.video_size)}
                   if self.video else {}),
                **({"video_overlay": False} if self.video and not self.video_overlay else {})}


# ---------------------------------------------------------------- parent side
def _tasks(config: CollectConfig, start: int) -> list[dict]:
    env = dump_config(replace(config.env, num_envs=1, auto_reset=False,
                              nthread=config.task_threads))
    return [{"env": env, "policy": config.policy, "seed": config.seed, "first": first,
             "count": min(config.batch_size, config.episodes - first),
             "formats": list(config.formats), "label_teacher": config.label_teacher,
             "estimator": config.estimator, "estimator_mode": config.estimator_mode,
             "latched_estimator": config.latched_estimator, "sim_state": config.sim_state,
             "video": config.video,
             "video_size": list(config.video_size), "video_overlay": config.video_overlay}
            for first in range(start, config.episodes, config.batch_size)]


def _local_results(tasks: list[dict], workers: int):
    if workers == 1:
        for task in tasks:
            yield run_task(task)
        return
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(workers) as pool:
        yield from pool.imap(run_task, tasks)


def collect(config: CollectConfig, progress=None) -> dict:
    """Run (or resume) a collection; return a summary. ``progress(episodes, frames)`` is
    called after each commit. On Ray the summary's ``ray`` entry is
    :attr:`RayCollection.report` (nodes, tasks per node, retried tasks)."""
    out = Path(config.out)
    run = config.run_record()
    # only the sim.* widths depend on the model
    model = env_scene(config.env).model if config.sim_state else None
    specs = task_features(_tasks(config, 0)[0], model)
    with DatasetLock(out):
        if config.resume:
            writer = DatasetWriter.open(out, run, normalise=_normalised_record)
        else:
            writer = DatasetWriter.create(out, specs, run)
        if "mcap" in config.formats:
            write_foxglove_layout(out / "mcap", config.env.robots, config.estimator is not None)
        write_config(out / DATASET_CONFIG, replace(config, resume=False),
                     header="the resolved collection config: `paint-data collect --config "
                            "THIS --out DIR` repeats the run")
        return _collect_into(writer, config, progress)


def _collect_into(writer: DatasetWriter, config: CollectConfig, progress) -> dict:
    out = writer.root
    start = writer.total_episodes
    tasks = _tasks(config, start)
    started, frames = time.perf_counter(), 0
    cluster = None
    if config.backend == "ray":
        cluster = RayCollection(config.ray_address, config.workers, config.task_threads)
        results = cluster.results(tasks)
    else:
        results = _local_results(tasks, config.workers)
    for episodes in results:
        writer.commit(episodes)
        frames += sum(e.length for e in episodes)
        if progress is not None:
            progress(writer.total_episodes, writer.total_frames)
    elapsed = time.perf_counter() - started
    summary = {"out": str(out), "episodes": writer.total_episodes,
               "frames": writer.total_frames, "new_episodes": writer.total_episodes - start,
               "new_frames": frames, "seconds": elapsed,
               "frames_per_s": frames / elapsed if elapsed > 0 else 0.0,
               "workers": config.workers, "threads": config.task_threads}
    if cluster is not None:
        summary["ray"] = cluster.report
    return summary


def _normalised_record(record: dict) -> dict:
    """A dataset's recorded run settings with its ``env`` read back through EnvConfig, so
    fields added since take their defaults and equal values compare equal (a payload size
    recorded as the preset's own reads as "the preset's"). Left as recorded if it no longer
    reads (resume then names the differing field)."""
    try:
        env = dump_config(from_dict(EnvConfig, record.get("env", {})))
    except ConfigError:
        return record
    return {**record, "env": env}


def _simulator() -> str:
    import mujoco

    return f"MuJoCo {mujoco.__version__}"

