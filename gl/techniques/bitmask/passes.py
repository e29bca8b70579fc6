"""The visibility bitmask's passes: the AO pass (shaders/bitmask/bitmask.glsl, CPU twin
twin.py) and its fetch baseline (the slices family's, gl/techniques/slices/passes.py, with
the bitmask's slices and steps: they read the same texels as GTAO's)."""

from __future__ import annotations

from typing import ClassVar

from ...frame import FrameState
from ..slices.passes import SliceFloorPass, SlicePass
from .params import (
    PARAMETERS,
    SECTOR_EPSILON,
    SECTORS,
    sector_nibbles,
    sector_offsets,
    sector_turns,
    sector_weights,
)


class BitmaskPass(SlicePass):
    """Per pixel, ``slices`` screen directions with ``steps`` depth samples each way; per
    slice a bitmask of sectors that the steps occlude, and the cosine-weighted integral of
    the open ones."""

    name = "bitmask"
    shader = "bitmask/bitmask.glsl"
    parameters: ClassVar = PARAMETERS
    uniforms_set = ("directions", "fractions", "min_step", "unproject", "radius_scale",
                    "radius", "thickness", "sector_offsets", "sector_turns", "sector_weights",
                    "sector_nibbles", "sector_epsilon",
                    "rotations", "screen_size", "cosine_weighted", "slice_count",
                    "step_count")
    constants: ClassVar = {**SlicePass.constants, "SECTORS": SECTORS}

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        cosine = frame.settings.cosine
        return {
            **super().uniforms(frame),
            "thickness": frame.settings.of(PARAMETERS).thickness,
            "sector_offsets": sector_offsets()[:, None],
            "sector_turns": sector_turns(),
            "sector_weights": sector_weights(cosine),
            "sector_nibbles": sector_nibbles(cosine),
            "sector_epsilon": SECTOR_EPSILON,
        }


class BitmaskFloorPass(SliceFloorPass):
    """The bitmask's fetch baseline (shaders/slices/slice_floor.glsl) for its slices and
    steps."""

    name = "bitmask_floor"
    parameters: ClassVar = PARAMETERS
