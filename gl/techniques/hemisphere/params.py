"""The hemisphere technique's parameters: how many rays, laid out how (gl/rays.py)."""

from __future__ import annotations

from ...params import Parameter, ParameterSet
from ...rays import DEFAULT_RAY_COUNT, DISTRIBUTIONS, MAX_RAYS

PARAMETERS = ParameterSet("hemisphere", (
    Parameter("ray_count", int, DEFAULT_RAY_COUNT, "rays", f"rays per pixel, 1 to {MAX_RAYS}",
              low=1, high=MAX_RAYS, flag="--rays", role="samples", status=None),
    # on the accuracy-per-millisecond Pareto front at the default 64 rays
    # (docs/pages/results/rays.md)
    Parameter("distribution", str, "fibonacci", "distribution",
              "how the rays cover the hemisphere: a seeded random set or a low-discrepancy "
              "one", choices=DISTRIBUTIONS, role="pattern", status=None),
    Parameter("seed", int, 0, "seed", "seed of the uniform (random) rays", low=0,
              high=2**31 - 1, role="pattern", status="seed {value}",
              shown_if=("distribution", "uniform")),
    # the inspector's one rule beyond the assignment's text (shaders/hemisphere/hemisphere.glsl):
    # without it a tiny radius on a tilted plane gives self-occlusion acne
    Parameter("own_texel", bool, True, "own-texel rule",
              "on a surface facing the camera, a sample in the pixel's own texel is never "
              "blocked (the inspector's rule against acne at tiny radii); off: the "
              "assignment's rule alone", status="no own-texel rule", quiet_default=True),
))
