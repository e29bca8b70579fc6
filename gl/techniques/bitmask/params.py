"""The visibility bitmask's parameters (Therrien, Levesque, Gilet 2023: GTAO's slices and
steps with a bitmask of sectors in place of two horizons): slices, steps per side and the
thickness each sample's surface is taken to have, and the constants its shader and twin
share: the sectors of a slice's half circle."""

from __future__ import annotations

from functools import cache

import numpy as np

from ...params import Parameter, ParameterSet
from ..slices.constants import DEFAULT_SLICES, DEFAULT_STEPS, MAX_SLICES, MAX_STEPS

SECTORS = 32  # bits of the mask: sectors of the normal's half circle in a slice
# A step occludes every sector its interval overlaps by more than this much of a sector: a
# sector the interval touches is occluded, as the authors' article says in words. Their
# listing's code does not quite do that: start = floor(32 min), count = ceil(32 (max - min))
# can leave out the last sector touched (min 0.9, max 1.2 sectors: sector 0 alone), so this
# is the article's rule, not the listing's rounding. The margin keeps float32's rounding of
# a step on the pixel's own plane from touching the end sector.
SECTOR_EPSILON = 1.0 / 64.0

PARAMETERS = ParameterSet("bitmask", (
    Parameter("slices", int, DEFAULT_SLICES, "slices",
              "screen directions per pixel (each has two sides)", low=1, high=MAX_SLICES,
              role="samples", status=None),
    Parameter("steps", int, DEFAULT_STEPS, "steps", "depth samples per side of a slice",
              low=1, high=MAX_STEPS, role="samples", status=None),
    Parameter("thickness", float, 0.05, "thickness",
              "how far behind its visible surface (along the view vector, scene units) each "
              "sample's occluder is taken to reach: light passes behind it", low=0.0,
              above=True, high=1e4, step=0.01, decimals=4, status="thickness {value}",
              length=True),
))


def _constant(values) -> np.ndarray:
    """A float32 table, read-only: the tables below are made once (cached) and shared by
    every frame's uniforms and the twin."""
    table = np.asarray(values, dtype=np.float32)
    table.flags.writeable = False
    return table


@cache
def sector_offsets() -> np.ndarray:
    """(SECTORS + 1,) float32: sector boundary k lies at gamma + offsets[k] from the view
    vector, offsets[k] = -pi/2 + k pi / SECTORS (the normal's half circle, -d end first)."""
    k = np.arange(SECTORS + 1, dtype=np.float64)
    return _constant(-np.pi / 2 + k * np.pi / SECTORS)


@cache
def sector_turns() -> np.ndarray:
    """(SECTORS + 1, 2) float32 (cos, sin) of ``sector_offsets``, exact at -pi/2, 0 and
    pi/2: boundary k's cosine and sine are the normal's angle's turned by them."""
    u = np.arange(SECTORS + 1, dtype=np.float64) / SECTORS - 0.5  # in half turns
    cos = np.cos(np.pi * u)
    sin = np.sin(np.pi * u)
    cos[[0, SECTORS // 2, SECTORS]] = 0.0, 1.0, 0.0
    sin[[0, SECTORS // 2, SECTORS]] = -1.0, 0.0, 1.0
    return _constant(np.stack([cos, sin], axis=1))


@cache
def sector_weights(cosine: bool) -> np.ndarray:
    """(SECTORS, 2) float32 (X_k, Y_k): sector k's integral is sigma (cos gamma X_k +
    sin gamma Y_k) where it lies on one side of the view vector (sigma: that side's sign,
    +1 where theta > 0), whatever gamma: with theta = gamma + phi and phi over the sector's
    [a, b], cos(theta - gamma) |sin theta| = sigma cos(phi) (sin gamma cos phi + cos gamma
    sin phi), whose integrals over [a, b] are Y = (b - a)/2 + (sin 2b - sin 2a)/4 and
    X = (sin^2 b - sin^2 a)/2; unweighted, |sin theta| = sigma sin(gamma + phi), X = cos a -
    cos b and Y = sin b - sin a. The sector holding theta = 0 is integrated exactly apart."""
    k = np.arange(SECTORS, dtype=np.float64)
    a = -np.pi / 2 + k * np.pi / SECTORS
    b = a + np.pi / SECTORS
    if cosine:
        x = (np.sin(b) ** 2 - np.sin(a) ** 2) / 2
        y = (b - a) / 2 + (np.sin(2 * b) - np.sin(2 * a)) / 4
    else:
        x = np.cos(a) - np.cos(b)
        y = np.sin(b) - np.sin(a)
    return _constant(np.stack([x, y], axis=1))


NIBBLES = SECTORS // 4  # the mask read four bits at a time


@cache
def sector_nibbles(cosine: bool) -> np.ndarray:
    """(NIBBLES * 16, 2) float32: entry g * 16 + n is the sum of ``sector_weights`` over
    the set bits of the nibble n in the mask's bits 4g .. 4g + 3, so that the weights of a
    whole mask are NIBBLES look-ups (its occluded integral: gl/techniques/bitmask/twin.py)."""
    weights = sector_weights(cosine).astype(np.float64)
    table = np.zeros((NIBBLES, 16, 2))
    for g in range(NIBBLES):
        for n in range(16):
            for b in range(4):
                if (n >> b) & 1:
                    table[g, n] += weights[4 * g + b]
    return _constant(table.reshape(-1, 2))
