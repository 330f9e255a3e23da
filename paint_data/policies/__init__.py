"""Policies behind one interface, and the registry the CLI resolves ``--policy`` names with."""

from __future__ import annotations

from paint_data.errors import ConfigError
from paint_data.policies.base import Policy
from paint_data.policies.scripted import AdmittancePolicy, DampedArmPolicy, ZeroPolicy

__all__ = ["Policy", "POLICIES", "make_policy"]

POLICIES = {
    "zero": ZeroPolicy,
    "admittance": AdmittancePolicy,
    "damped-arm": DampedArmPolicy,
}


def make_policy(name: str, env) -> Policy:
    """Build the policy called ``name`` for ``env``; unknown names raise ConfigError."""
    if name not in POLICIES:
        raise ConfigError(f"unknown policy {name!r}; choose one of {', '.join(POLICIES)}")
    return POLICIES[name](env)
