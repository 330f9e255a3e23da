"""The teacher's warm start: behaviour cloning of the ``admittance`` policy into the PPO actor.

The mapping v = F / 40 of the admittance policy is the right first guess for the privileged
teacher, so before PPO the actor's mean is fitted to it (mean squared error on the normalised
action) on states the admittance policy visits, with a little action noise so the data covers
states slightly off its path. The actor's and the critic's observation normalisers are first
updated on those states.
"""

from __future__ import annotations

import numpy as np
import torch

from paint_data.policies import make_policy

__all__ = ["behaviour_clone"]


def behaviour_clone(runner, vec_env, steps: int, epochs: int, seed: int) -> float:
    """Fit ``runner``'s actor mean to ``admittance`` on states the admittance policy visits.

    Args:
        runner: rsl_rl's ``OnPolicyRunner`` (its ``alg.actor`` and ``alg.critic``).
        vec_env: the runner's ``RslVecEnv``; stepped ``steps`` times with the admittance
            action plus N(0, 0.1) noise (clipped to [-1, 1]).
        steps: steps per environment of collected states.
        epochs: Adam epochs (learning rate 1e-3, minibatches of 512) over those states.
        seed: seed of the action noise and of the minibatch order.

    Returns:
        the last minibatch's mean squared error.
    """
    actor = runner.alg.actor
    rng = np.random.default_rng(seed)
    observations, targets = [], []
    policies = [make_policy("admittance", env) for env in vec_env.envs]
    for _ in range(steps):
        obs = vec_env.get_observations()
        target = np.concatenate([p.act(o) for p, o in zip(policies, vec_env.batch_observations)])
        observations.append(obs.clone())
        targets.append(torch.from_numpy(target.astype(np.float32)))
        noisy = np.clip(target + rng.normal(0.0, 0.1, target.shape), -1, 1)
        vec_env.step(torch.from_numpy(noisy))
    data = torch.cat(observations)
    labels = torch.cat(targets)
    actor.update_normalization(data)
    critic = runner.alg.critic
    critic.update_normalization(data)
    optimizer = torch.optim.Adam(actor.mlp.parameters(), lr=1e-3)
    generator = torch.Generator().manual_seed(seed)
    loss = torch.tensor(0.0)
    for _ in range(epochs):
        order = torch.randperm(len(labels), generator=generator)
        for batch in order.split(512):
            prediction = actor(data[batch])
            loss = torch.nn.functional.mse_loss(prediction, labels[batch])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
    return float(loss.detach())
