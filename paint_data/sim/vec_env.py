"""rsl_rl adapter: one or more ``TransportEnv`` batches as a single ``rsl_rl`` VecEnv.

Several batches (for example 48 environments on flat ground and 16 on rough terrain) are
stepped one after the other and their observation groups concatenated, so a teacher trains
on a mixture of terrains. Observation groups: ``policy`` (o_trans), ``wrench`` (privileged
intent), ``critic`` (privileged state); ``extras["log"]`` carries each reward term as
``/reward/<name>`` (mean per step) for TensorBoard. With an intent estimator, the group
``estimated_wrench`` holds its output on the last H frames of ``policy`` (the Force-Estimator
baseline trains its actor on it). An estimator that has ``observe(o_trans, wrench)`` (the
in-loop :class:`paint_data.models.online_estimator.OnlineEstimator`) is shown every step's
o_trans with the true (noise-free) wrench, so it learns on the policy's own states.
"""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from paint_data.config import dump_config
from paint_data.sim.env import TransportEnv

__all__ = ["RslVecEnv", "MARK_GROUP"]

MARK_GROUP = "marked"
"""The observation group of ``marked_batches``: no model reads it."""


def true_wrench(obs: dict) -> np.ndarray:
    """(n, 3) noise-free intent from a ``TransportEnv`` observation: the ``critic`` group
    holds the o_trans history (as wide as ``policy``) followed by the true wrench."""
    width = obs["policy"].shape[1]
    return obs["critic"][:, width:width + 3]


class RslVecEnv(VecEnv):
    """``rsl_rl.env.VecEnv`` over the concatenation of ``envs`` (auto-resetting batches);
    ``estimator`` (an estimator file's loader, optional) adds ``estimated_wrench``;
    ``marked_batches`` (indices into ``envs``, optional) adds ``MARK_GROUP``, (n, 1) 1.0 in
    those batches' environments and 0.0 elsewhere, which an extra PPO loss reads from its
    minibatch (:class:`paint_data.models.policy_kl.TeacherKLLoss`)."""

    def __init__(self, envs: list[TransportEnv], estimator=None,
                 marked_batches: set[int] | None = None):
        if not envs or any(not env.config.auto_reset for env in envs):
            raise ValueError("RslVecEnv needs at least one auto-resetting TransportEnv")
        if any(env.robots != 1 for env in envs):
            raise ValueError("PPO trains single-robot environments (robots=1); teams run the "
                             "single-robot weights, one copy per robot")
        self.envs = envs
        self.num_envs = sum(env.n for env in envs)
        self.num_actions = envs[0].action_dim
        self.max_episode_length = envs[0].config.max_steps
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
        self.device = "cpu"
        self.cfg = {"envs": [dump_config(env.config) for env in envs]}
        self._splits = np.cumsum([0] + [env.n for env in envs])
        self.estimator = estimator
        # Env batches whose windows an in-loop estimator is shown (None: every batch).
        self.observed_batches: set[int] | None = None
        # The latest numpy observation groups of each batch (scripted policies read these).
        self.batch_observations = [self._with_estimate(env.reset()) for env in envs]
        self._mark = None if marked_batches is None else torch.from_numpy(np.concatenate(
            [np.full((env.n, 1), float(k in marked_batches), np.float32)
             for k, env in enumerate(envs)]))

    def _with_estimate(self, obs: dict) -> dict:
        if self.estimator is not None:
            obs["estimated_wrench"] = self.estimator.predict_last(
                obs["policy"]).astype(np.float32)
        return obs

    def _tensordict(self) -> TensorDict:
        groups = {key: torch.from_numpy(np.concatenate([o[key] for o in self.batch_observations]))
                  for key in self.batch_observations[0]}
        if self._mark is not None:
            groups[MARK_GROUP] = self._mark.clone()
        return TensorDict(groups, batch_size=[self.num_envs])

    def get_observations(self) -> TensorDict:
        return self._tensordict()

    def step(self, actions: torch.Tensor):
        actions = actions.detach().cpu().numpy().astype(np.float64)
        rewards, dones, timeouts, terms = [], [], [], {}
        for k, env in enumerate(self.envs):
            part = actions[self._splits[k]:self._splits[k + 1]]
            obs, reward, terminated, truncated, info = env.step(part)
            if hasattr(self.estimator, "observe") and (
                    self.observed_batches is None or k in self.observed_batches):
                self.estimator.observe(obs["policy"], true_wrench(obs))
            self.batch_observations[k] = self._with_estimate(obs)
            rewards.append(reward)
            dones.append(terminated | truncated)
            timeouts.append(truncated)
            for name, value in info["reward_terms"].items():
                terms.setdefault(name, []).append(value)
        self.episode_length_buf = torch.from_numpy(
            np.concatenate([env.state.step for env in self.envs])).long()
        extras = {"time_outs": torch.from_numpy(np.concatenate(timeouts)),
                  "log": {f"/reward/{name}": float(np.concatenate(v).mean())
                          for name, v in terms.items()}}
        reward = torch.from_numpy(np.concatenate(rewards).astype(np.float32))
        done = torch.from_numpy(np.concatenate(dones)).long()
        return self._tensordict(), reward, done, extras
