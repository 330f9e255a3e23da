"""The configuration of a closed-loop evaluation (``paint-data eval``)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from paint_data.errors import ConfigError
from paint_data.policies.estimated import check_estimator, check_latched_estimator
from paint_data.policies.team import check_team_policies, policy_names
from paint_data.sim.env_config import EnvConfig
from paint_data.task import EVAL_MASSES_KG
from paint_data.validation import MAX_ENVS, check_count, check_mass, check_seed

__all__ = ["EvalConfig"]


@dataclass
class EvalConfig:
    """A closed-loop evaluation: ``episodes`` episodes at each payload mass.

    Attributes:
        policy: acting policy name (``paint_data.policies``), or one per robot (robot 0
            first) for a team.
        masses: payload masses (kg); each is evaluated on the same episode seeds.
        episodes: episodes per mass.
        seed: episode i of every mass is episode i of this seed (also the env's seed).
        estimator: an intent estimator file in the loop, or None.
        estimator_mode: ``drive`` (the policy acts on the estimate) or ``observe``.
        latched_estimator: with ``estimator`` and the oscillation latch
            (``env.oscillation_lowpass_s``), a second estimator file or ``analytic[:H]``
            whose estimate the latch watches and which drives the rows it has tripped; None:
            ``estimator`` serves both sides.
        env: the environment; its payload mass and mass range are set per mass, and
            ``num_envs`` by the evaluation (one environment per episode).
    """

    policy: str | list[str] = "admittance"
    masses: tuple[float, ...] = EVAL_MASSES_KG
    episodes: int = 8
    seed: int = 0
    estimator: str | None = None
    estimator_mode: str = "drive"
    latched_estimator: str | None = None
    env: EnvConfig = field(default_factory=EnvConfig)

    def __post_init__(self) -> None:
        check_count(self.episodes, "--episodes", 1, MAX_ENVS)
        check_seed(self.seed, "--seed")
        self.masses = tuple(float(m) for m in self.masses)
        if not self.masses:
            raise ConfigError("masses is empty: give at least one payload mass (kg)")
        for mass in self.masses:
            check_mass(mass, "--masses")
        if self.env.seed != self.seed:
            self.env = replace(self.env, seed=self.seed)
        check_team_policies(self.policies, self.env)
        if self.estimator is not None:
            check_estimator(self.estimator, self.estimator_mode, self.env)
        if self.latched_estimator is not None:
            check_latched_estimator(self.latched_estimator, self.estimator,
                                    self.estimator_mode, self.env)

    @property
    def policies(self) -> list[str]:
        """The acting policy names (one, or one per robot)."""
        return policy_names(self.policy)
