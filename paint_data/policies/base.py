"""The one policy interface collect, eval and training share.

A policy maps the environment's observation groups to normalised HL actions, batched over
environments. Scripted baselines, the PPO teacher and the distilled student all implement it.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["Policy"]


@runtime_checkable
class Policy(Protocol):
    """``act`` maps observation groups to (n, 9) actions in [-1, 1] (see ``TransportEnv``).

    Attributes:
        name: short identifier recorded with datasets and evaluations.
        uses_privileged: whether ``act`` reads the ``wrench`` or ``critic`` groups.
    """

    name: str
    uses_privileged: bool

    def reset(self, env_ids: np.ndarray) -> None:
        """Forget internal state (filters, recurrent memory) of environments ``env_ids``."""

    def act(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        """Return (n, 9) normalised actions for the (n, ...) observation groups."""
