"""An intent estimator in the loop: a policy that sees the estimated wrench, not the true one.

``EstimatedIntentPolicy`` runs an estimator file on the last H frames of the ``policy``
observation (o_trans) every step. With ``drive=True`` (the default) the wrapped policy gets the
observation with its ``wrench`` group replaced by the estimate: a privileged policy (the
teacher, admittance) thereby becomes deployable — it reads proprioception only — and its
closed-loop behaviour shows what the estimation error costs. With ``drive=False`` the estimator
only observes and the policy keeps the true wrench, which separates the estimator's own error
from the feedback between its errors and the policy's actions. The last estimate is kept in
``last_estimate`` for recording (``collect``) and the online estimation errors (``eval``).

In drive mode the estimate reaches the policy through the environment's wrench low-pass
(``EnvConfig.wrench_lowpass_s``, ``wrench_lowpass_order`` and the oscillation latch
``oscillation_lowpass_s``, :mod:`paint_data.lowpass`), as the true wrench would: per robot
row, restarted by :meth:`EstimatedIntentPolicy.reset`;
``last_estimate`` stays the estimator's own output. ``--estimator analytic[:H]`` runs the
paper's analytic model (:mod:`paint_data.policies.analytic`) instead of a file.

    policy = EstimatedIntentPolicy(make_policy("teacher:teacher.onnx", env),
                                   load_estimator("estimator.onnx"), env)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from paint_data.errors import ConfigError
from paint_data.formats.estimator_file import checked_estimator_spec, load_estimator
from paint_data.policies.analytic import OnlineAnalyticEstimator, analytic_history
from paint_data.sim.embodiment import check_history_fits

__all__ = ["EstimatedIntentPolicy", "with_estimator", "ESTIMATOR_MODES", "check_mode",
           "check_estimator", "check_latched_estimator", "estimator_label"]

ESTIMATOR_MODES = ("drive", "observe")


def check_mode(mode: str) -> None:
    """ConfigError unless ``mode`` is ``drive`` or ``observe``."""
    if mode not in ESTIMATOR_MODES:
        raise ConfigError(f"unknown --estimator-mode {mode!r}; choose drive or observe")


def check_estimator(path: str | Path, mode: str, env_config) -> None:
    """ConfigError unless ``path`` is an estimator file made for ``env_config``'s embodiment
    whose H fits in its history (or ``analytic[:H]`` for the arm, H fitting), and ``mode`` is
    an estimator mode (what ``--estimator`` / ``--estimator-mode`` need)."""
    from paint_data.sim.embodiment import get_embodiment

    check_mode(mode)
    history = analytic_history(path)
    if history is None:
        checked_estimator_spec(path, env_config.history, get_embodiment(env_config.embodiment))
        return
    check_history_fits(history, env_config.history, f"--estimator {path}")
    if env_config.embodiment != "arm" or env_config.team_embodiments:
        raise ConfigError(f"--estimator {path} models the arm; this environment runs "
                          f"{'+'.join(env_config.team_embodiments) or env_config.embodiment}")


def check_latched_estimator(path: str | Path, estimator: str | Path | None, mode: str,
                            env_config) -> None:
    """ConfigError unless ``path`` can be ``--latched-estimator`` beside ``--estimator
    estimator`` in ``mode``: an estimator as :func:`check_estimator` accepts, driving, on an
    environment with the oscillation latch."""
    if estimator is None or mode != "drive":
        raise ConfigError(f"--latched-estimator {path} drives the latched rows beside "
                          "--estimator: give --estimator FILE with --estimator-mode drive")
    if not env_config.oscillation_lowpass_s:
        raise ConfigError(_NEEDS_LATCH.format(path=path))
    check_estimator(path, mode, env_config)


_NEEDS_LATCH = ("--latched-estimator {path} serves the oscillation latch: set "
                "env.oscillation_lowpass_s (e.g. --config with env: "
                "{{wrench_lowpass_s: 0.1, oscillation_lowpass_s: 1.0}})")


def estimator_label(policy_name: str, estimator_path, drive: bool = True,
                    latched_estimator_path=None) -> str:
    """The name of ``policy_name`` run with an estimator file (recorded with results)."""
    role = "estimator" if drive else "observing-estimator"
    latched = "" if latched_estimator_path is None else \
        f"+latched-estimator:{_estimator_name(latched_estimator_path)}"
    return f"{policy_name}+{role}:{_estimator_name(estimator_path)}{latched}"


def _estimator_name(path) -> str:
    history = analytic_history(path)
    return Path(str(path)).name if history is None else f"analytic:{history}"


class EstimatedIntentPolicy:
    """Wrap ``policy`` so its ``wrench`` input is the estimator's output.

    Args:
        policy: any policy (its ``wrench`` group, if it reads one, becomes the estimate).
        estimator: an estimator with ``history`` and ``predict_last`` (an estimator file).
        env: the environment (its o_trans history must be at least the estimator's H).
        drive: feed the estimate to the policy (True) or only record it (False).
        latched_estimator: a second estimator (or None) whose estimate the oscillation latch
            watches and which, through the latched low-pass, drives the rows whose latch has
            tripped (needs ``env.config.oscillation_lowpass_s``).

    Attributes:
        last_estimate: (n, 3) Fx, Fy (N), tau_z (N·m) of the last ``act`` call: per row the
            estimate that drove it (the latched estimator's on a latched row).
    """

    def __init__(self, policy, estimator, env, drive: bool = True, latched_estimator=None):
        for each in (estimator, latched_estimator):
            if each is None:
                continue
            problems = env.embodiment.mismatches(each.spec.contract)
            if problems:
                raise ConfigError(f"estimator file {each.path} does not match the "
                                  "environment: " + "; ".join(problems))
            check_history_fits(each.history, env.config.history, f"estimator {each.path}")
        if latched_estimator is not None and not env.config.oscillation_lowpass_s:
            raise ConfigError(_NEEDS_LATCH.format(path=latched_estimator.path))
        self.policy, self.estimator, self.drive = policy, estimator, drive
        self.latched_estimator = latched_estimator
        self.name = estimator_label(policy.name, estimator.path, drive,
                                    None if latched_estimator is None else latched_estimator.path)
        self.uses_privileged = policy.uses_privileged and not drive
        self.last_estimate = np.zeros((env.rows, 3))
        self._config = cfg = env.config
        # the environment's low-pass and latch; a drawn range is the environment's alone
        filters = cfg.wrench_lowpass_s or cfg.oscillation_lowpass_s
        self._filter = cfg.wrench_filter(env.rows) if filters else None
        self._restart = np.ones(env.rows, dtype=bool)

    def reset(self, env_ids: np.ndarray) -> None:
        self.policy.reset(env_ids)
        for each in (self.estimator, self.latched_estimator):
            if hasattr(each, "reset"):
                each.reset(env_ids)
        self._restart[np.asarray(env_ids, dtype=int)] = True

    @property
    def latched(self) -> np.ndarray | None:
        """(rows,) bool the oscillation latch has slowed the row's low-pass in its episode
        (``EnvConfig.oscillation_lowpass_s``), or None without a low-pass."""
        return None if self._filter is None else self._filter.latched

    def _seen(self, estimate: np.ndarray, latched_estimate: np.ndarray | None) -> np.ndarray:
        """The estimate through the environment's wrench low-pass (unchanged without one);
        with a latched estimator its estimate feeds the latch and the latched cascade."""
        if self._filter is None:
            return estimate
        if len(self._filter.latched) != len(estimate):
            self._filter = self._config.wrench_filter(len(estimate))
            self._restart = np.ones(len(estimate), dtype=bool)
        shown = self._filter.step(estimate, start=self._restart, latched_x=latched_estimate)
        self._restart[:] = False
        return shown

    def _estimated_obs(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        estimate = self.estimator.predict_last(obs["policy"])
        latched_estimate = None
        if self.latched_estimator is not None:
            latched_estimate = self.latched_estimator.predict_last(obs["policy"])
        if not self.drive:
            self.last_estimate = estimate
            return obs
        seen = {**obs, "wrench": self._seen(estimate, latched_estimate).astype(np.float32)}
        # what drives each row: the latched estimator's estimate once the row has latched
        self.last_estimate = estimate if latched_estimate is None else \
            np.where(self._filter.latched[:, None], latched_estimate, estimate)
        if self._config.oscillation_lowpass_s:  # the estimate's own latch, not the true wrench's
            seen["wrench_latched"] = self._filter.latched[:, None].astype(np.float32)
        return seen

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.policy.act(self._estimated_obs(obs))

    def distribution(self, obs: dict[str, np.ndarray]):
        return self.policy.distribution(self._estimated_obs(obs))


def with_estimator(policy, estimator_path: str | Path | None, env, mode: str = "drive",
                   latched_estimator_path: str | Path | None = None):
    """``policy`` unchanged when ``estimator_path`` is None, else wrapped with the file (or
    the analytic model, ``analytic[:H]``); ``mode`` is ``drive`` (the policy acts on the
    estimate) or ``observe``. ``latched_estimator_path`` (a file or ``analytic[:H]``) drives
    the rows the oscillation latch has tripped, and its estimate is what the latch watches."""
    if estimator_path is None:
        return policy
    if getattr(env, "mixed", False):
        raise ConfigError("--estimator serves one embodiment and this team mixes "
                          f"{'+'.join(env.config.team_embodiments)}; run students, which "
                          "embed their estimators")
    check_mode(mode)
    latched = None if latched_estimator_path is None else \
        _load_any_estimator(latched_estimator_path, env)
    return EstimatedIntentPolicy(policy, _load_any_estimator(estimator_path, env), env,
                                 drive=mode == "drive", latched_estimator=latched)


def _load_any_estimator(path: str | Path, env):
    """An estimator file, or the analytic model for ``analytic[:H]``."""
    history = analytic_history(path)
    return load_estimator(path) if history is None else OnlineAnalyticEstimator(env, history)
