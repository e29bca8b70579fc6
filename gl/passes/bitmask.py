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
from ..slices import (
    DEFAULT_SLICES,
    DEFAULT_STEPS,
    MAX_SLICES,
    MAX_STEPS,
    MIN_STEP_PIXELS,
    pixel_radius_scale,
    unproject_terms,
)
from .base import BufferSpec, UnrolledPass, sampling_defines
from .gtao import GtaoFloorPass


class BitmaskPass(UnrolledPass):
    """Per pixel, ``slices`` screen directions with ``steps`` depth samples each way; per
    slice a bitmask of sectors that the steps occlude, and the cosine-weighted integral of
    the open ones. One program per (slices, steps), drawn by the uniform-loop program while
    it is built (base.py: UnrolledPass)."""

    name = "bitmask"
    shader = "bitmask.glsl"
    inputs = ("normal", "view_z")
    outputs: ClassVar = {"visibility": BufferSpec(1, "f4")}
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)
    uniforms_set = ("directions", "fractions", "min_step", "unproject", "radius_scale",
                    "radius", "thickness", "sector_offsets", "sector_turns", "sector_weights",
                    "sector_nibbles", "sector_epsilon",
                    "rotations", "screen_size", "cosine_weighted", "slice_count",
                    "step_count")
    default_defines: ClassVar = {"SLICES": DEFAULT_SLICES, "STEPS": DEFAULT_STEPS}
    constants: ClassVar = {"MAX_SLICES": MAX_SLICES, "MAX_STEPS": MAX_STEPS,
                           "SECTORS": SECTORS}
    dynamic_define = "DYNAMIC_COUNTS"

    def state_key(self, frame: FrameState) -> tuple:
        s = frame.settings
        return (frame.size, s.radius, s.of(PARAMETERS), s.cosine, s.interpolate, s.interleave)

    def counts(self, frame: FrameState) -> dict[str, int]:
        v = frame.settings.of(PARAMETERS)
        return {"SLICES": v.slices, "STEPS": v.steps}

    def neighbours(self, frame: FrameState) -> list[dict[str, int]]:
        v = frame.settings.of(PARAMETERS)
        return [{"SLICES": v.slices, "STEPS": k} for k in (v.steps + 1, v.steps - 1)
                if 1 <= k <= MAX_STEPS]

    def counted_text(self, frame: FrameState) -> str:
        v = frame.settings.of(PARAMETERS)
        return f"{v.slices}x{v.steps}"

    def other_defines(self, frame: FrameState) -> dict[str, object]:
        return sampling_defines(frame)

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        s = frame.settings
        v = s.of(PARAMETERS)
        return {
            "slice_count": v.slices,
            "step_count": v.steps,
            "directions": frame.pattern["directions"],
            "fractions": frame.pattern["fractions"][:, None],
            "min_step": MIN_STEP_PIXELS,
            "unproject": tuple(unproject_terms(frame.projection, frame.size).tolist()),
            "radius_scale": pixel_radius_scale(frame.projection, frame.size, s.radius),
            "radius": s.radius,
            "thickness": v.thickness,
            "sector_offsets": sector_offsets()[:, None],
            "sector_turns": sector_turns(),
            "sector_weights": sector_weights(s.cosine),
            "sector_nibbles": sector_nibbles(s.cosine),
            "sector_epsilon": SECTOR_EPSILON,
            "rotations": frame.pattern["rotations"],
            "screen_size": frame.size,
            "cosine_weighted": s.cosine,
        }


class BitmaskFloorPass(GtaoFloorPass):
    """The bitmask's fetch baseline: GTAO's (shaders/gtao_floor.glsl) for its slices and
    steps."""

    name = "bitmask_floor"
    parameters: ClassVar = PARAMETERS
