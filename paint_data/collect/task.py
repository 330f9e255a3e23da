"""The worker side of a collection: one task simulates a batch of consecutive episodes.

A task is a plain dict (it crosses process and machine boundaries): ``env`` (an EnvConfig as
a dict), ``policy``, ``seed``, ``first``, ``count``, ``formats`` and the recording options;
:func:`run_task` returns its episodes (frames, metadata, MCAP bytes), which the parent
(:mod:`paint_data.collect.run`) commits in order.
"""

from __future__ import annotations

import json

from paint_data.collect.recorder import record_episodes
from paint_data.collect.video import render_episode
from paint_data.config import from_dict
from paint_data.datasets.mcap_log import encode_episode_mcap
from paint_data.datasets.schema import (
    DEFAULT_COLUMNS,
    DONE_KEY,
    IMAGE_PREFIX,
    REWARD_KEY,
    sim_state_dims,
)
from paint_data.datasets.schema import features as dataset_features
from paint_data.datasets.writer import Episode
from paint_data.policies import make_policy
from paint_data.policies.estimated import with_estimator
from paint_data.policies.team import policy_names, team_policy
from paint_data.sim.env import TERMINATION_REASONS, EnvConfig, TransportEnv
from paint_data.sim.render import SceneRenderer

__all__ = ["run_task", "task_features"]

_ENV_CACHE: dict[str, TransportEnv] = {}


def _env_for(env_config: dict, batch: int) -> TransportEnv:
    key = json.dumps(env_config, sort_keys=True) + f"/{batch}"
    if key not in _ENV_CACHE:
        config = from_dict(EnvConfig, {**env_config, "num_envs": batch, "auto_reset": False})
        _ENV_CACHE.clear()  # one live env per worker process
        _ENV_CACHE[key] = TransportEnv(config)
    return _ENV_CACHE[key]


def run_task(task: dict) -> list[Episode]:
    """Simulate episodes ``task["first"] .. task["first"] + task["count"] - 1``.

    ``task`` is a plain dict (it crosses process and machine boundaries): ``env`` (an
    EnvConfig as a dict), ``policy``, ``seed``, ``first``, ``count``, ``formats``.
    """
    env = _env_for(task["env"], task["count"])
    names = policy_names(task["policy"])
    acting = team_policy(names, env, make_policy)
    teacher = None
    if task.get("label_teacher"):
        teacher = make_policy(f"teacher:{task['label_teacher']}", env)
    elif len(set(names)) == 1 and names[0].startswith("teacher:"):
        teacher = acting  # labels read the true wrench even when an estimator drives it
    policy = with_estimator(acting, task.get("estimator"), env,
                            task.get("estimator_mode", "drive"), task.get("latched_estimator"))
    camera, keep_state = task.get("video"), task.get("sim_state", False)
    specs = task_features(task, env.model)
    dims = {k: v["shape"][0] for k, v in specs.items()
            if k not in DEFAULT_COLUMNS and v["dtype"] != "video"}
    sim_dims = sim_state_dims(env.model)
    if camera:
        dims.update(sim_dims)  # the images are rendered from the recorded states
    batch = record_episodes(env, policy, dims, task["seed"], task["first"], teacher,
                            dtypes={DONE_KEY: "bool", **dict.fromkeys(sim_dims, "float64")})
    renderer = None
    if camera:
        height, width = task["video_size"]
        renderer = SceneRenderer(env.model, width, height, camera)
    episodes = []
    for slot, index in enumerate(range(task["first"], task["first"] + task["count"])):
        frames = batch.episodes[slot]
        meta = {"seed": int(batch.episode_seed[slot]),
                "payload_mass_kg": float(batch.mass_kg[slot]),
                "payload_preset": env.config.payload.preset,
                "terrain": env.config.terrain.kind, "profile": env.config.profile.name,
                "policy": "+".join(names) if len(set(names)) > 1 else names[0],
                "termination": TERMINATION_REASONS[batch.reasons[slot]],
                "return": float(frames[REWARD_KEY].sum()), "robots": env.robots,
                "partner": env.config.leader.kind}
        videos = {} if renderer is None else {IMAGE_PREFIX + camera: render_episode(
            renderer, frames, float(batch.mass_kg[slot]),
            overlay=task.get("video_overlay", True))}
        if not keep_state:
            frames = {k: v for k, v in frames.items() if k not in sim_dims}
        blob = encode_episode_mcap(frames, {"episode_index": int(index), **meta},
                                   env.robots) if "mcap" in task["formats"] else None
        episodes.append(Episode(frames, meta, blob, videos))
    if renderer is not None:
        renderer.close()
    return episodes


def task_features(task: dict, model) -> dict[str, dict]:
    """The dataset features a collection task records (``model``: its compiled scene)."""
    camera = task.get("video")
    names = policy_names(task["policy"])
    return dataset_features(
        teacher=bool(task.get("label_teacher")) or (len(set(names)) == 1
                                                     and names[0].startswith("teacher:")),
        estimator=task.get("estimator") is not None,
        sim_dims=sim_state_dims(model) if task.get("sim_state") else None,
        videos={camera: tuple(task["video_size"])} if camera else None,
        robots=task["env"].get("robots", 1),
        leader=task["env"].get("leader", {}).get("kind", "scripted") != "scripted",
        embodiment=task["env"].get("embodiment", "arm"))
