"""The bench's fetch floor: the AO pass timed back to back with a pass that makes the same
texel fetches and does no other work (its technique's ``floor_type``), on the same frame,
so both see the same machine state. The AO pass's time over the floor's says how close it
is to the cost of its memory reads alone."""

from __future__ import annotations

import numpy as np

from .pipeline import Pipeline
from .techniques import technique


def time_against_floor(pipeline: Pipeline, repeat: int = 5) -> dict[str, list[float]]:
    """Wall times (ms) of the settings' AO pass (``"pass"``) and of its fetch floor
    (``"floor"``), alternating, ``repeat`` of each after one warm-up run of each."""
    pipeline.render(("visibility",))
    if not pipeline.is_active("visibility"):
        raise RuntimeError("the fetch floor is measured against an active AO pass")
    ao = pipeline.ambient_pass
    floor = pipeline.instrument(technique(pipeline.settings.technique).floor_type)
    z = pipeline.read("position")[..., 2]
    floor.typical_depth = float(np.median(-z[z != 0])) if (z != 0).any() else 1.0
    frame = pipeline.last_frame
    textures = set(pipeline.textures)
    times: dict[str, list[float]] = {"pass": [], "floor": []}
    for i in range(repeat + 1):
        for key, p in (("pass", ao), ("floor", floor)):
            ms = pipeline.run_pass(p, frame, textures)
            if i > 0:
                times[key].append(ms)
    return times
