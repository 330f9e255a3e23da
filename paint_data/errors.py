"""The project's exception hierarchy.

Every error a user can cause derives from :class:`PaintDataError`; the CLI maps it to one
line on stderr and exit status 2.
"""

__all__ = ["PaintDataError", "ConfigError", "AssetError", "SimulationError", "ClusterError"]


class PaintDataError(Exception):
    """Root of all errors paint-data raises for bad input or a bad environment."""


class ConfigError(PaintDataError, ValueError):
    """A configuration value or file is invalid; the message names the value."""


class AssetError(PaintDataError):
    """The judo-rai robot model or locomotion policy is missing, corrupt or unreachable."""


class SimulationError(PaintDataError):
    """The simulation could not be set up (not raised for per-episode blow-ups)."""


class ClusterError(PaintDataError):
    """The Ray cluster cannot be reached, or went away during a run."""
