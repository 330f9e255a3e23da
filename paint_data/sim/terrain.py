"""Terrains as elevation grids: ``flat``, ``rough`` (smooth random bumps) and ``steps`` (blocks).

A terrain is a square grid of heights (m) centred on the world origin. The scene builder turns
it into a MuJoCo heightfield; :meth:`Terrain.height_at` answers "how high is the ground here"
for the partner model and the fall check, batched over points. The start area around the
origin is kept at height 0 so every episode starts on level ground.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from paint_data.errors import ConfigError

__all__ = ["TERRAIN_KINDS", "TerrainConfig", "Terrain", "make_terrain"]

TERRAIN_KINDS = ("flat", "rough", "steps")


@dataclass
class TerrainConfig:
    """Which ground the robot walks on.

    Attributes:
        kind: ``flat``, ``rough`` (heightfield bumps) or ``steps`` (square blocks).
        rough_amplitude_m: peak-to-peak height of the ``rough`` bumps (m).
        rough_wavelength_m: spacing of the random control points of the bumps (m).
        step_height_m: height of a raised block on ``steps`` (m).
        step_size_m: edge length of one square block on ``steps`` (m).
        half_extent_m: the terrain spans [-half_extent_m, half_extent_m] in x and y (m).
        resolution_m: grid spacing of the heightfield (m).
        flat_start_radius_m: ground within this radius of the origin is level at 0 (m).
        seed: seed of the random terrain layout (the same seed, the same terrain).
    """

    kind: str = "flat"
    rough_amplitude_m: float = 0.05
    rough_wavelength_m: float = 0.4
    step_height_m: float = 0.05
    step_size_m: float = 1.0
    half_extent_m: float = 12.0
    resolution_m: float = 0.05
    flat_start_radius_m: float = 1.2
    seed: int = 0

    def __post_init__(self) -> None:
        if self.kind not in TERRAIN_KINDS:
            raise ConfigError(
                f"unknown terrain {self.kind!r}; choose one of {', '.join(TERRAIN_KINDS)}")
        for name in ("rough_amplitude_m", "step_height_m"):
            if getattr(self, name) < 0:
                raise ConfigError(f"terrain {name} must be >= 0, got {getattr(self, name)}")
        for name in ("rough_wavelength_m", "step_size_m", "half_extent_m", "resolution_m"):
            if getattr(self, name) <= 0:
                raise ConfigError(f"terrain {name} must be > 0, got {getattr(self, name)}")


@dataclass
class Terrain:
    """An elevation grid; ``heights[i, j]`` is the ground height (m) at ``(xs[j], ys[i])``."""

    config: TerrainConfig
    heights: np.ndarray = field(repr=False)  # (n, n) float64, m

    @property
    def n(self) -> int:
        return self.heights.shape[0]

    @property
    def is_flat(self) -> bool:
        return self.config.kind == "flat"

    def height_at(self, xy: np.ndarray) -> np.ndarray:
        """Bilinearly interpolated ground height (m) at world points ``xy`` of shape (..., 2)."""
        if self.is_flat:
            return np.zeros(xy.shape[:-1])
        half, n = self.config.half_extent_m, self.n
        u = np.clip((xy[..., 0] + half) / (2 * half) * (n - 1), 0, n - 1 - 1e-9)
        v = np.clip((xy[..., 1] + half) / (2 * half) * (n - 1), 0, n - 1 - 1e-9)
        j, i = np.floor(u).astype(int), np.floor(v).astype(int)
        fu, fv = u - j, v - i
        h = self.heights
        return ((1 - fv) * ((1 - fu) * h[i, j] + fu * h[i, j + 1])
                + fv * ((1 - fu) * h[i + 1, j] + fu * h[i + 1, j + 1]))


def _grid(config: TerrainConfig) -> tuple[np.ndarray, np.ndarray]:
    n = int(round(2 * config.half_extent_m / config.resolution_m)) + 1
    axis = np.linspace(-config.half_extent_m, config.half_extent_m, n)
    return np.meshgrid(axis, axis)  # xx[i, j] = axis[j], yy[i, j] = axis[i]


def _rough(config: TerrainConfig, rng: np.random.Generator, xx, yy) -> np.ndarray:
    # Random control points every wavelength, smoothly (bilinear, then box-blurred) upsampled.
    n_coarse = int(np.ceil(2 * config.half_extent_m / config.rough_wavelength_m)) + 1
    coarse = rng.uniform(0.0, 1.0, (n_coarse, n_coarse))
    coarse_axis = np.linspace(-config.half_extent_m, config.half_extent_m, n_coarse)
    fine_axis = xx[0]
    rows = np.stack([np.interp(fine_axis, coarse_axis, row) for row in coarse])
    field_ = np.stack([np.interp(fine_axis, coarse_axis, col) for col in rows.T]).T
    width = max(1, int(config.rough_wavelength_m / config.resolution_m / 2))
    kernel = np.ones(width) / width
    field_ = np.apply_along_axis(np.convolve, 0, field_, kernel, mode="same")
    field_ = np.apply_along_axis(np.convolve, 1, field_, kernel, mode="same")
    field_ = (field_ - field_.min()) / max(field_.max() - field_.min(), 1e-12)
    return config.rough_amplitude_m * (field_ - 0.5)


def _steps(config: TerrainConfig, rng: np.random.Generator, xx, yy) -> np.ndarray:
    n_blocks = int(np.ceil(2 * config.half_extent_m / config.step_size_m))
    raised = rng.integers(0, 2, (n_blocks, n_blocks))
    bi = np.clip(((yy + config.half_extent_m) / config.step_size_m).astype(int), 0, n_blocks - 1)
    bj = np.clip(((xx + config.half_extent_m) / config.step_size_m).astype(int), 0, n_blocks - 1)
    return config.step_height_m * raised[bi, bj].astype(float)


def make_terrain(config: TerrainConfig) -> Terrain:
    """Build the elevation grid for ``config`` (deterministic in ``config.seed``)."""
    xx, yy = _grid(config)
    rng = np.random.default_rng(config.seed)
    if config.kind == "flat":
        heights = np.zeros_like(xx)
    elif config.kind == "rough":
        heights = _rough(config, rng, xx, yy)
    else:
        heights = _steps(config, rng, xx, yy)
    start = np.hypot(xx, yy) < config.flat_start_radius_m
    heights[start] = 0.0
    return Terrain(config, heights)
