"""GTAO's parameters: slices (screen directions), steps per side, the falloff and the azimuth
weights (gl/techniques/slices/constants.py holds the constants its shader and twin share)."""

from __future__ import annotations

from ...params import Parameter, ParameterSet
from ..slices.constants import DEFAULT_SLICES, DEFAULT_STEPS, MAX_SLICES, MAX_STEPS

PARAMETERS = ParameterSet("gtao", (
    Parameter("slices", int, DEFAULT_SLICES, "slices",
              "screen directions per pixel (each has two sides)", low=1, high=MAX_SLICES,
              role="samples", status=None),
    Parameter("steps", int, DEFAULT_STEPS, "steps", "depth samples per side of a slice",
              low=1, high=MAX_STEPS, role="samples", status=None),
    Parameter("falloff", float, 0.0, "falloff",
              "fade samples out over the last F of the radius (0: a hard cutoff, as the "
              "ray-traced truth's)", low=0.0, high=1.0, step=0.05, status="falloff {value}",
              quiet_default=True),
    # Off the optical axis, slice directions spread evenly over the screen are not spread
    # evenly in azimuth about the view vector: slice k covers an azimuth span proportional
    # to cos(beta) / (1 - (d . v)^2) (beta: the view ray's angle to the optical axis), and
    # weighting its integrals by that makes the slices' sum the azimuth integral.
    Parameter("azimuth_weights", bool, False, "azimuth weights",
              "weight each slice by the azimuth span about the view vector its screen "
              "direction covers (off the optical axis screen directions are not spread "
              "evenly in azimuth)", status="azimuth-weighted", quiet_default=True),
))
