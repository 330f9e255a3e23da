"""Leaders whose wrench emerges from how they move: a hand tracking a hidden path through an
impedance (the partner-agnostic evaluation; the scripted intent profile stays the default and
the training partner).

Every leader kind holds a hidden reference for its hand (the payload's handle): a planar path
of minimum-jerk segments (Flash & Hogan 1985) between random waypoints, with stops and turns,
and a reference heading for the payload. The hand is coupled to it by a planar spring-damper
and a yaw spring-damper, saturated like a person's arm:

    F   = sat_Fmax( K (p_ref - p_handle) + D (v_ref - v_handle) ) + ripple + tremor
    tau = sat_taumax( K_yaw wrap(psi_ref - psi_payload) - D_yaw omega_payload )

``F`` (N, world frame) and ``tau`` (N·m) are what the leader applies at the handle. The
environment records them as today's intent (Fx, Fy in the leader frame, tau_z about the grasp
point: tau + ((p_handle - p_grasp) x F)_z), so estimators and metrics keep their meaning.

Kinds (ranges drawn per episode, uniformly):

``impedance-leader``
    A person guiding through a compliant arm. Speeds 0.2-0.8 m/s (comfortable to brisk walking
    with a load; Mielke et al., arXiv 1702.00733, dyadic carrying); segments 2-5 s; a stop with
    probability 0.2; turns of up to ±60° per segment. Planar stiffness 30-90 N/m and damping
    10-25 N·s/m, yaw stiffness 2-6 N·m/rad and damping 0.5-1.5 N·m·s/rad (a guiding hand, far
    below the arm's postural stiffness of a few hundred N/m, Ikeura 1995: a variable
    impedance that people lower to lead; Li et al., arXiv 2002.07293, model the partner as a
    feedback controller with unknown gains). Force saturated at 60 N, torque at 15 N·m.
``human-walker``
    The impedance leader plus a reaction delay of 150-300 ms on the position and heading it
    reacts to (the arm's damping acts at once), a gait-induced ripple along its force
    (1.6-2.0 Hz, the stride rate of walking, 2-6 N) and Gaussian tremor (1 N per axis, 0.3
    N·m).
``robot-leader``
    A stiffer, faster leader (a humanoid or another robot): stiffness 90-150 N/m, damping
    25-40 N·s/m, yaw 6-10 N·m/rad and 1.5-2.5 N·m·s/rad, no delay, no ripple, force saturated
    at 120 N, torque at 25 N·m.

Why the gains stop there (measured with the shipped teacher, 8 episodes, 4 kg, short box): a
lateral hand error pushes the payload's end, 0.8 m from the robot's grasp, so it reaches the
robot as a yaw moment about its grip, and the robot turns at tau / 10 rad/s, which swings the
handle: a loop whose time constant falls with the stiffness. At 100-300 N/m the impedance
leader's episodes track at 0.40 m/s with falls; with a 150-300 ms delay on its damping too every
episode fell; 800-1200 N/m for the robot leader tracked at 1.1 m/s. ``stiffness_scale``
multiplies every range for such studies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from paint_data.errors import ConfigError

__all__ = ["LEADERS", "LeaderConfig", "LeaderPlan", "sample_leader_plans", "assign_leader_plan",
           "reference_at", "leader_stiffness_range", "emergent_leader_kinds", "split_evenly",
           "check_stiffness_scale_range",
           "leader_wrench"]

LEADERS = ("scripted", "impedance-leader", "human-walker", "robot-leader")
MAX_SEGMENTS = 16


def emergent_leader_kinds(kinds, name: str) -> tuple[str, ...]:
    """``kinds`` as a tuple of emergent leaders (:data:`LEADERS` but ``scripted``); a
    ConfigError naming the field ``name`` when it is empty or names anything else."""
    kinds = tuple(kinds)
    if not kinds or any(k not in LEADERS[1:] for k in kinds):
        raise ConfigError(f"{name} must name emergent leaders ({', '.join(LEADERS[1:])}), "
                          f"got {list(kinds)}")
    return kinds


def check_stiffness_scale_range(value) -> tuple[float, float]:
    """``value`` as the (low, high) floats of a leader's ``stiffness_scale_range``, or a
    ConfigError unless 0 < low <= high <= 100."""
    try:
        low, high = value
        valid = all(isinstance(v, (int, float)) for v in (low, high)) and 0 < low <= high <= 100
    except (TypeError, ValueError):
        valid = False
    if not valid:
        raise ConfigError("leader stiffness_scale_range must be (low, high) with 0 < "
                          f"low <= high <= 100, got {value!r}")
    return float(low), float(high)


def split_evenly(count: int, parts: int) -> list[int]:
    """``count`` as ``parts`` whole numbers that differ by at most one, the larger first."""
    return [count // parts + (k < count % parts) for k in range(parts)]


@dataclass
class LeaderConfig:
    """Which leader acts at the handle, and its parameter ranges (drawn per episode).

    Attributes:
        kind: ``scripted`` (the intent profile, ``EnvConfig.profile``), ``impedance-leader``,
            ``human-walker`` or ``robot-leader`` (module docstring).
        speed_range_m_s: walking speed of a moving segment (m/s).
        segment_range_s: duration of one segment (s).
        stop_probability: chance that a segment is a stop (the reference holds still).
        turn_max_rad: largest heading change of one segment (rad).
        stiffness_scale: factor on the kind's planar and yaw stiffness and damping ranges.
        stiffness_scale_range: (low, high), or None: each episode draws its factor
            log-uniformly from this range instead of using ``stiffness_scale`` (training
            against partners from soft to as stiff as a teammate, docs/partners.md).
    """

    kind: str = "scripted"
    speed_range_m_s: tuple[float, float] = (0.2, 0.8)
    segment_range_s: tuple[float, float] = (2.0, 5.0)
    stop_probability: float = 0.2
    turn_max_rad: float = np.pi / 3
    stiffness_scale: float = 1.0
    stiffness_scale_range: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.kind not in LEADERS:
            raise ConfigError(f"unknown partner {self.kind!r}; choose one of "
                              f"{', '.join(LEADERS)}")
        low, high = self.speed_range_m_s
        if not 0 <= low <= high <= 3.0:
            raise ConfigError(f"leader speed range must be 0 <= low <= high <= 3 m/s, got "
                              f"{self.speed_range_m_s}")
        low, high = self.segment_range_s
        if not 0.2 <= low <= high <= 60.0:
            raise ConfigError(f"leader segment range must be 0.2 <= low <= high <= 60 s, got "
                              f"{self.segment_range_s}")
        if not 0.0 <= self.stop_probability <= 1.0:
            raise ConfigError(f"leader stop_probability must be in [0, 1], got "
                              f"{self.stop_probability}")
        if not 0.0 <= self.turn_max_rad <= np.pi:
            raise ConfigError(f"leader turn_max_rad must be in [0, pi], got {self.turn_max_rad}")
        if not (isinstance(self.stiffness_scale, (int, float)) and 0 < self.stiffness_scale
                <= 100):
            raise ConfigError(f"leader stiffness_scale must be in (0, 100], got "
                              f"{self.stiffness_scale!r}")
        if self.stiffness_scale_range is not None:
            self.stiffness_scale_range = check_stiffness_scale_range(self.stiffness_scale_range)

    @property
    def emergent(self) -> bool:
        """The wrench emerges from a coupling (every kind but ``scripted``)."""
        return self.kind != "scripted"


# kind: stiffness N/m, damping N·s/m, yaw stiffness N·m/rad, yaw damping N·m·s/rad (ranges),
# force and torque limits, delay range (s), ripple amplitude (N) and tremor (N, N·m).
_KINDS = {
    "impedance-leader": dict(k=(30, 90), d=(10, 25), ky=(2, 6), dy=(0.5, 1.5), f_max=60.0,
                             t_max=15.0, delay=(0.0, 0.0), ripple=(0.0, 0.0), tremor=(0.0, 0.0)),
    "human-walker": dict(k=(30, 90), d=(10, 25), ky=(2, 6), dy=(0.5, 1.5), f_max=60.0,
                         t_max=15.0, delay=(0.15, 0.30), ripple=(2.0, 6.0), tremor=(1.0, 0.3)),
    "robot-leader": dict(k=(90, 150), d=(25, 40), ky=(6, 10), dy=(1.5, 2.5), f_max=120.0,
                         t_max=25.0, delay=(0.0, 0.0), ripple=(0.0, 0.0), tremor=(0.0, 0.0)),
}
GAIT_HZ = (1.6, 2.0)


def leader_stiffness_range(kind: str, stiffness_scale: float = 1.0) -> tuple[float, float]:
    """(low, high) planar stiffness (N/m) an emergent leader ``kind`` draws its episodes from
    at ``stiffness_scale``."""
    if kind not in _KINDS:
        raise ConfigError(f"{kind!r} is not an emergent leader; choose one of "
                          f"{', '.join(_KINDS)}")
    low, high = _KINDS[kind]["k"]
    return low * stiffness_scale, high * stiffness_scale


@dataclass
class LeaderPlan:
    """Per-environment leader parameters and hidden reference, arrays (n, ...).

    Attributes:
        knots_t: (n, S+1) segment start times (s), the last one past the episode's end.
        waypoints: (n, S+1, 2) reference hand positions at the knots, relative to the handle's
            start, in the frame of the payload's initial heading (m).
        headings: (n, S+1) reference payload headings at the knots, relative to the start (rad).
        gains: (n, 4) K (N/m), D (N·s/m), K_yaw (N·m/rad), D_yaw (N·m·s/rad).
        limits: (n, 2) force (N) and torque (N·m) saturation.
        delay_steps: (n,) reaction delay in control steps.
        ripple: (n, 3) ripple amplitude (N), frequency (Hz) and phase (rad).
        tremor: (n, 2) tremor standard deviations, force (N) and torque (N·m).
    """

    knots_t: np.ndarray
    waypoints: np.ndarray
    headings: np.ndarray
    gains: np.ndarray
    limits: np.ndarray
    delay_steps: np.ndarray
    ripple: np.ndarray
    tremor: np.ndarray


def sample_leader_plans(config: LeaderConfig, duration_s: float, dt: float,
                        rngs: list[np.random.Generator]) -> LeaderPlan:
    """One plan per generator (each episode's own), drawn in a fixed order."""
    kind = _KINDS[config.kind]
    n = len(rngs)
    knots = np.zeros((n, MAX_SEGMENTS + 1))
    points = np.zeros((n, MAX_SEGMENTS + 1, 2))
    headings = np.zeros((n, MAX_SEGMENTS + 1))
    gains, limits = np.zeros((n, 4)), np.zeros((n, 2))
    delay, ripple, tremor = np.zeros(n, int), np.zeros((n, 3)), np.zeros((n, 2))
    for i, rng in enumerate(rngs):
        t, heading, point = 0.0, 0.0, np.zeros(2)
        for s in range(1, MAX_SEGMENTS + 1):
            length = rng.uniform(*config.segment_range_s)
            stop = rng.uniform() < config.stop_probability
            speed = 0.0 if stop else rng.uniform(*config.speed_range_m_s)
            turn = 0.0 if stop else rng.uniform(-config.turn_max_rad, config.turn_max_rad)
            heading += turn
            # min-jerk peak speed is 1.875 x the mean: the segment's mean speed is speed / 1.875
            # so that its peak is the drawn walking speed
            step = speed / 1.875 * length
            point = point + step * np.array([np.cos(heading), np.sin(heading)])
            t += length
            knots[i, s], points[i, s], headings[i, s] = t, point, heading
            if t > duration_s:
                knots[i, s + 1:] = t + np.arange(1, MAX_SEGMENTS + 1 - s)
                points[i, s + 1:], headings[i, s + 1:] = point, heading
                break
        scale = config.stiffness_scale if config.stiffness_scale_range is None else \
            float(np.exp(rng.uniform(*np.log(config.stiffness_scale_range))))
        gains[i] = [rng.uniform(*kind["k"]) * scale, rng.uniform(*kind["d"]) * scale,
                    rng.uniform(*kind["ky"]) * scale, rng.uniform(*kind["dy"]) * scale]
        limits[i] = [kind["f_max"], kind["t_max"]]
        delay[i] = int(round(rng.uniform(*kind["delay"]) / dt))
        ripple[i] = [rng.uniform(*kind["ripple"]), rng.uniform(*GAIT_HZ),
                     rng.uniform(0, 2 * np.pi)]
        tremor[i] = kind["tremor"]
    return LeaderPlan(knots, points, headings, gains, limits, delay, ripple, tremor)


def assign_leader_plan(plan: LeaderPlan, ids: np.ndarray, new: LeaderPlan) -> None:
    for name in LeaderPlan.__dataclass_fields__:
        getattr(plan, name)[ids] = getattr(new, name)


def reference_at(plan: LeaderPlan, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The hidden reference at episode times ``t`` (n,): hand position (n, 2) and velocity
    (n, 2) relative to the start (initial-heading frame; m, m/s) and heading (n,) (rad)."""
    n = len(t)
    rows = np.arange(n)
    seg = np.clip((t[:, None] >= plan.knots_t).sum(axis=1) - 1, 0, MAX_SEGMENTS - 1)
    t0, t1 = plan.knots_t[rows, seg], plan.knots_t[rows, seg + 1]
    span = np.maximum(t1 - t0, 1e-9)
    tau = np.clip((t - t0) / span, 0.0, 1.0)
    shape = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    rate = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / span
    p0, p1 = plan.waypoints[rows, seg], plan.waypoints[rows, seg + 1]
    h0, h1 = plan.headings[rows, seg], plan.headings[rows, seg + 1]
    position = p0 + shape[:, None] * (p1 - p0)
    velocity = rate[:, None] * (p1 - p0)
    return position, velocity, h0 + shape * (h1 - h0)


def leader_wrench(plan: LeaderPlan, reference: tuple[np.ndarray, np.ndarray, np.ndarray],
                  handle_xy: np.ndarray, handle_vel_xy: np.ndarray, payload_yaw: np.ndarray,
                  payload_yaw_rate: np.ndarray, t: np.ndarray,
                  tremor_draw: np.ndarray) -> np.ndarray:
    # The spring terms act on the perceived (for the human walker: delayed) position and
    # heading; the damping terms are the arm's own viscosity and act on the current
    # velocities (a delayed damper destabilises the coupling through the payload's lever arm).
    """(n, 3) the leader's planar force Fx, Fy (N, world) and yaw torque (N·m) at the handle.

    Args:
        plan: the episodes' leader plans.
        reference: :func:`reference_at` already turned into the world frame: position (n, 2),
            velocity (n, 2), heading (n,).
        handle_xy: the handle as the leader perceives it (delayed for the human walker), world
            (m); handle_vel_xy: its current velocity (m/s).
        payload_yaw: the payload's heading as perceived (rad); payload_yaw_rate: its current
            yaw rate (rad/s).
        t: (n,) episode time (s), for the gait ripple.
        tremor_draw: (n, 3) standard-normal draws of this step.
    """
    position, velocity, heading = reference
    k, d, ky, dy = plan.gains.T
    force = k[:, None] * (position - handle_xy) + d[:, None] * (velocity - handle_vel_xy)
    norm = np.linalg.norm(force, axis=1)
    force *= np.minimum(1.0, plan.limits[:, 0] / np.maximum(norm, 1e-9))[:, None]
    direction = force / np.maximum(np.linalg.norm(force, axis=1), 1e-9)[:, None]
    amplitude, frequency, phase = plan.ripple.T
    force += (amplitude * np.sin(2 * np.pi * frequency * t + phase))[:, None] * direction
    force += plan.tremor[:, :1] * tremor_draw[:, :2]
    error = (heading - payload_yaw + np.pi) % (2 * np.pi) - np.pi
    torque = np.clip(ky * error - dy * payload_yaw_rate, -plan.limits[:, 1], plan.limits[:, 1])
    torque += plan.tremor[:, 1] * tremor_draw[:, 2]
    return np.concatenate([force, torque[:, None]], axis=1)
