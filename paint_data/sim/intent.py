"""The partner's intent and the emergent leaders of a transport environment.

The intent is the planar wrench (Fx, Fy in N, tau_z in N·m) the leader applies at the payload,
in the *leader frame* (robot 0's heading turned back by its mount yaw) at the centroid of the
team's grasp points: the scripted profile's (:mod:`paint_data.sim.profiles`), or an emergent
leader's, which reacts to what it perceived of the payload (:mod:`paint_data.sim.leaders`).
What each robot's privileged ``wrench`` observation shows is :func:`privileged_wrench`.
"""

from __future__ import annotations

import numpy as np

from paint_data.sim.kinematics import base_pose_rows, leader_yaw, world_yaw_rate
from paint_data.sim.leaders import (
    LeaderPlan,
    assign_leader_plan,
    leader_wrench,
    reference_at,
    sample_leader_plans,
)
from paint_data.sim.math3d import cross, world_to_heading, yaw_of
from paint_data.sim.partner import heading_to_world
from paint_data.sim.profiles import wrench_at

__all__ = ["privileged_wrench", "observed_wrench", "filter_wrench", "next_intent",
           "leader_perception", "update_leader", "start_leaders", "reset_leaders",
           "advance_leaders", "LEADER_MEMORY_STEPS"]

LEADER_MEMORY_STEPS = 16  # perceived states kept: covers the longest reaction delay (0.3 s)


def privileged_wrench(env, intent: np.ndarray | None = None) -> np.ndarray:
    """(rows, 3) the noise-free ``wrench`` observation: the intent the next step applies
    (R = 1; ``intent`` when the caller has it) or each robot's received wrench (teams)."""
    intent = next_intent(env) if intent is None else intent
    if env.robots == 1:
        return intent.copy()
    if env.config.team_wrench == "received":
        return env._received.copy()
    force = np.zeros((env.n, 3))
    force[:, :2] = heading_to_world(intent[:, :2], leader_yaw(env))
    grips = env._site_xpos[:, env._grip_site]  # (n, R, 3)
    arm = grips.mean(axis=1, keepdims=True) - grips
    torque = intent[:, None, 2] + cross(arm, force[:, None, :])[..., 2]
    _, quat = base_pose_rows(env)
    heading = world_to_heading(np.repeat(force, env.robots, axis=0), yaw_of(quat))
    return np.concatenate([heading[:, :2], torque.reshape(-1, 1)], axis=1)


def observed_wrench(env) -> np.ndarray:
    """(rows, 3) the noise-free ``wrench`` of the teacher's and the critic's observation:
    :func:`privileged_wrench`, or for one robot with ``wrench_observation: received`` the
    wrench through its own grasp (as a team robot's); a latched robot row shows
    ``latched_wrench_observation`` where that is set."""
    cfg = env.config
    if env.robots != 1:
        return privileged_wrench(env)
    received = np.full(env.rows, cfg.wrench_observation == "received")  # per row
    if cfg.latched_wrench_observation is not None:
        received = np.where(env.state.wrench_filter.latched,
                            cfg.latched_wrench_observation == "received", received)
    if received.all():
        return env._received.copy()
    intent = privileged_wrench(env)
    return np.where(received[:, None], env._received, intent) if received.any() else intent


def filter_wrench(env, rows: np.ndarray | None = None, start: bool = False,
                  start_latched: np.ndarray | None = None) -> None:
    """Advance the low-pass of the policy's wrench (``EnvConfig.wrench_lowpass_s``, its
    order, range and oscillation latch) of robot ``rows`` (None: all) one control step towards
    :func:`observed_wrench`, or with ``start`` (their episodes start now) set it there, their
    latch tripped where ``start_latched`` (one per row) is True. ``state.wrench_filter``
    holds it."""
    if not env.config.filters_wrench:
        return
    latched = False
    if start_latched is not None:  # before the wrench: a latched row may show another one
        index = slice(None) if rows is None else rows
        env.state.wrench_filter.latched[index] = latched = start_latched
    wrench = observed_wrench(env)
    env.state.wrench_filter.step(wrench if rows is None else wrench[rows], rows, start=start,
                                 start_latched=latched)


def next_intent(env) -> np.ndarray:
    """(n, 3) the intent the next step applies (leader frame, N and N·m)."""
    st = env.state
    if env.config.leader.emergent:
        return st.leader_intent.copy()
    return wrench_at(st.plan, np.minimum(st.step, env.config.max_steps) * env.dt)


def leader_perception(env) -> np.ndarray:
    """(n, 6) what a leader reacts to now: handle x, y (m), its velocity x, y (m/s),
    payload yaw (rad) and yaw rate (rad/s), world frame."""
    handle = env._site_xpos[:, env._site["payload/partner"], :2]
    velocity = env._sensordata[:, env._sensor["payload/partner_linvel"]][:, :2]
    quat = env._qpos[:, env._payload_q + 3:env._payload_q + 7]
    yaw_rate = world_yaw_rate(env._xmat[:, env._payload_body].reshape(-1, 3, 3),
                               env._qvel[:, env._payload_qd + 3:env._payload_qd + 6])
    return np.concatenate([handle, velocity, yaw_of(quat)[:, None], yaw_rate[:, None]], 1)


def update_leader(env, ids: np.ndarray) -> None:
    """The emergent leader's wrench for the next step of environments ``ids``, as intent
    (leader frame, tau_z about the grasp centroid), and its reference."""
    st, cfg = env.state, env.config
    plan = LeaderPlan(**{name: getattr(st.leader, name)[ids]
                         for name in LeaderPlan.__dataclass_fields__})
    steps = np.minimum(st.step[ids], cfg.max_steps)
    t = steps * env.dt
    local_pos, local_vel, local_heading = reference_at(plan, t)
    start = st.leader_start[ids]
    reference = (start[:, :2] + heading_to_world(local_pos, start[:, 2]),
                 heading_to_world(local_vel, start[:, 2]), start[:, 2] + local_heading)
    seen = st.leader_seen[ids, -1 - plan.delay_steps]  # (k, 6), delayed for human walkers
    now = st.leader_seen[ids, -1]
    applied = leader_wrench(plan, reference, seen[:, 0:2], now[:, 2:4], seen[:, 4],
                            now[:, 5], t, st.leader_noise[ids, steps])
    handle = env._site_xpos[ids, env._site["payload/partner"]]
    centroid = env._site_xpos[ids][:, env._grip_site].mean(axis=1)
    force = np.concatenate([applied[:, :2], np.zeros((len(ids), 1))], axis=1)
    torque = applied[:, 2]
    if cfg.partner.intent_reference == "grasp":  # the same resultant, moment at the grasp
        torque = torque + cross(handle - centroid, force)[:, 2]
    heading = world_to_heading(force, leader_yaw(env)[ids])
    st.leader_intent[ids] = np.concatenate([heading[:, :2], torque[:, None]], axis=1)
    st.leader_reference[ids] = np.concatenate([reference[0], reference[2][:, None]], 1)


def start_leaders(env, n: int) -> None:
    """Allocate the emergent leaders' state of ``n`` environments (shapes only; the plans are
    drawn per episode by :func:`reset_leaders`)."""
    st = env.state
    st.leader = sample_leader_plans(env.config.leader, env.config.episode_seconds,
                                    env.dt, [np.random.default_rng(0)] * n)
    st.leader_noise = np.zeros((n, env.config.max_steps + 1, 3))
    st.leader_start = np.zeros((n, 3))
    st.leader_seen = np.zeros((n, LEADER_MEMORY_STEPS, 6))
    st.leader_intent, st.leader_reference = np.zeros((n, 3)), np.zeros((n, 3))


def reset_leaders(env, ids: np.ndarray, rngs: list) -> None:
    """Draw new leader plans and tremor for environments ``ids`` from their episode
    generators ``rngs`` (after everything else an episode draws: scripted episodes are the
    same with or without leaders), and the leader's first wrench."""
    st, cfg = env.state, env.config
    assign_leader_plan(st.leader, ids, sample_leader_plans(
        cfg.leader, cfg.episode_seconds, env.dt, rngs))
    st.leader_noise[ids] = np.stack([r.standard_normal((cfg.max_steps + 1, 3))
                                     for r in rngs])
    seen = leader_perception(env)[ids]
    st.leader_start[ids] = seen[:, [0, 1, 4]]
    st.leader_seen[ids] = seen[:, None, :]
    update_leader(env, ids)


def advance_leaders(env, active: np.ndarray | None) -> None:
    """After a step: the leaders of the environments that moved (``active``, None: all)
    perceive the new state and choose their next wrench."""
    st = env.state
    moved = np.arange(env.n) if active is None else np.flatnonzero(active)
    st.leader_seen[moved, :-1] = st.leader_seen[moved, 1:]
    st.leader_seen[moved, -1] = leader_perception(env)[moved]
    update_leader(env, moved)
