"""How evenly a ray set covers the hemisphere: the figures the ray hemisphere dock shows.

A set uniform over the hemisphere's area has z uniform on [0, 1], so its mean z is 1/2
with a standard error of sqrt(1/12 / N). Equal-area bins are z bands of equal height times
equal azimuth sectors; over them a *random* uniform set gives a chi-square with mean
``dof`` and spread sqrt(2 dof). Low-discrepancy sets (Hammersley, Fibonacci) are more even
than random on purpose and land far below that: the chi-square does not apply to them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RANDOM_DISTRIBUTIONS = ("uniform",)
MIN_EXPECTED_PER_BIN = 5  # the usual rule for the chi-square approximation


@dataclass(frozen=True)
class Uniformity:
    count: int
    mean_z: float
    mean_z_expected: float  # 1/2
    mean_z_error: float  # standard error of the mean z of a uniform random set
    chi_square: float | None  # None when there are too few rays for two bins
    dof: int
    z_bins: int
    phi_bins: int

    @property
    def chi_square_spread(self) -> float:
        return math.sqrt(2.0 * self.dof)


def equal_area_bins(count: int) -> tuple[int, int]:
    """(z bands, azimuth sectors) with at least MIN_EXPECTED_PER_BIN rays expected in each,
    as many as that allows (at most 8 x 8); (1, 1) when fewer than two bins fit."""
    best = (1, 1)
    for z_bins, phi_bins in ((1, 2), (2, 2), (2, 4), (4, 4), (4, 8), (8, 8)):
        if count / (z_bins * phi_bins) >= MIN_EXPECTED_PER_BIN:
            best = (z_bins, phi_bins)
    return best


def uniformity(rays: np.ndarray) -> Uniformity:
    """Figures for unit vectors with z >= 0, shape (N, 3)."""
    rays = np.asarray(rays, dtype=np.float64)
    n = len(rays)
    z = np.clip(rays[:, 2], 0.0, 1.0)
    z_bins, phi_bins = equal_area_bins(n)
    chi = None
    dof = z_bins * phi_bins - 1
    if dof > 0:
        phi = np.mod(np.arctan2(rays[:, 1], rays[:, 0]), 2.0 * np.pi)
        zi = np.minimum((z * z_bins).astype(int), z_bins - 1)
        pi = np.minimum((phi / (2.0 * np.pi) * phi_bins).astype(int), phi_bins - 1)
        counts = np.bincount(zi * phi_bins + pi, minlength=z_bins * phi_bins)
        expected = n / (z_bins * phi_bins)
        chi = float(np.sum((counts - expected) ** 2) / expected)
    return Uniformity(
        count=n, mean_z=float(z.mean()), mean_z_expected=0.5,
        mean_z_error=math.sqrt(1.0 / 12.0 / n), chi_square=chi, dof=max(dof, 0),
        z_bins=z_bins, phi_bins=phi_bins,
    )
