"""The visibility bitmask's passes: the AO pass (shaders/bitmask.glsl, CPU twin
gl/twin/bitmask.py) and its fetch baseline, GTAO's (the same slices and steps read the same
texels: gl/passes/gtao.py GtaoFloorPass with the bitmask's parameters)."""

from __future__ import annotations

from typing import ClassVar

from ..frame import FrameState
from ..params.bitmask import (
    PARAMETERS,
    SECTOR_EPSILON,
    SECTORS,
    sector_nibbles,
    sector_offsets,
    sector_turns,
    sector_weights,
)
from .gtao import GtaoFloorPass, SlicePass


class BitmaskPass(SlicePass):
    """Per pixel, ``slices`` screen directions with ``steps`` depth samples each way; per
    slice a bitmask of sectors that the steps occlude, and the cosine-weighted integral of
    the open ones."""

    name = "bitmask"
    shader = "bitmask.glsl"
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


class BitmaskFloorPass(GtaoFloorPass):
    """The bitmask's fetch baseline: GTAO's (shaders/gtao_floor.glsl) for its slices and
    steps."""

    name = "bitmask_floor"
    parameters: ClassVar = PARAMETERS
