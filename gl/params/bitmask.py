"""The visibility bitmask's parameters (Therrien, Levesque, Gilet 2023: GTAO's slices and
steps with a bitmask of sectors in place of two horizons): slices, steps per side and the
thickness each sample's surface is taken to have, and the constants its shader and twin
share: the sectors of a slice's half circle."""

from __future__ import annotations

import numpy as np

from ..slices import DEFAULT_SLICES, DEFAULT_STEPS, MAX_SLICES, MAX_STEPS
from . import Parameter, ParameterSet

SECTORS = 32  # bits of the mask: sectors of the normal's half circle in a slice
# A step occludes the sectors its interval overlaps by more than this much of a sector (the
# paper rounds the interval's width up: touching a sector is enough); the margin keeps
# float32's rounding of a step on the pixel's own plane from touching the end sector.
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


def sector_offsets() -> np.ndarray:
    """(SECTORS + 1,) float32: sector boundary k lies at gamma + offsets[k] from the view
    vector, offsets[k] = -pi/2 + k pi / SECTORS (the normal's half circle, -d end first)."""
    k = np.arange(SECTORS + 1, dtype=np.float64)
    return (-np.pi / 2 + k * np.pi / SECTORS).astype(np.float32)


def sector_turns() -> np.ndarray:
    """(SECTORS + 1, 2) float32 (cos, sin) of ``sector_offsets``, exact at -pi/2, 0 and
    pi/2: boundary k's cosine and sine are the normal's angle's turned by them."""
    u = np.arange(SECTORS + 1, dtype=np.float64) / SECTORS - 0.5  # in half turns
    cos = np.cos(np.pi * u)
    sin = np.sin(np.pi * u)
    cos[[0, SECTORS // 2, SECTORS]] = 0.0, 1.0, 0.0
    sin[[0, SECTORS // 2, SECTORS]] = -1.0, 0.0, 1.0
    return np.stack([cos, sin], axis=1).astype(np.float32)
