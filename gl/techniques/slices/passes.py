"""What the passes that march GTAO's slices and steps share (GTAO's and the visibility
bitmask's: gl/techniques/gtao, gl/techniques/bitmask): the slices' pattern as a program's
constants, the pass of one program per (slices, steps) with its march's uniforms
(shaders/slices/slice_march.glsl), and the fetch baseline the bench times them against
(shaders/slices/slice_floor.glsl). The pattern and its constants: constants.py."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...buffers import NEUTRAL_VALUES
from ...frame import FrameState
from ...passes.base import ScreenPass, UnrolledPass, glsl_array, outputs_of, sampling_defines
from .constants import (
    DEFAULT_SLICES,
    DEFAULT_STEPS,
    MAX_SLICES,
    MAX_STEPS,
    MIN_STEP_PIXELS,
    pixel_radius_scale,
    slice_directions,
    step_fractions,
    unproject_terms,
)


def pattern_defines(slices: int, steps: int) -> dict[str, object]:
    """The defines of a (slices, steps) program: the counts, and the pattern the uniforms of the
    uniform-loop program carry (gl/techniques/slices/constants.py), as constants
    (slice_march.glsl)."""
    return {"SLICES": slices, "STEPS": steps,
            "SLICE_DIRECTIONS": glsl_array("vec2", slice_directions(slices)),
            "STEP_FRACTIONS": glsl_array("float", step_fractions(steps))}


class SlicePass(UnrolledPass):
    """A pass that marches slices and steps (GTAO's, the visibility bitmask's): one program
    per (slices, steps) of its technique's ``parameters`` (they have ``slices`` and
    ``steps``), drawn by the uniform-loop program while it is built
    (gl/passes/base.py: UnrolledPass), and the uniforms of the march
    (shaders/slices/slice_march.glsl)."""

    parameters: ClassVar  # its technique's ParameterSet
    inputs = ("normal", "view_z")
    outputs: ClassVar = outputs_of("ssao")
    covered_only = True  # the background is visible: never drawn (base.py: ScreenPass)
    background_value = NEUTRAL_VALUES["visibility"]
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)
    default_defines: ClassVar = pattern_defines(DEFAULT_SLICES, DEFAULT_STEPS)
    constants: ClassVar = {"MAX_SLICES": MAX_SLICES, "MAX_STEPS": MAX_STEPS}
    dynamic_define = "DYNAMIC_COUNTS"

    def state_key(self, frame: FrameState) -> tuple:
        s = frame.settings
        return (frame.size, s.radius, s.of(self.parameters), s.cosine, s.interpolate,
                s.interleave)

    def counts(self, frame: FrameState) -> dict[str, int]:
        v = frame.settings.of(self.parameters)
        return {"SLICES": v.slices, "STEPS": v.steps}

    def unrolled(self, frame: FrameState, counts: dict[str, int] | None = None
                 ) -> dict[str, object]:
        counts = counts or self.counts(frame)
        return {**pattern_defines(counts["SLICES"], counts["STEPS"]),
                **self.other_defines(frame)}

    def neighbours(self, frame: FrameState) -> list[dict[str, int]]:
        v = frame.settings.of(self.parameters)
        return [{"SLICES": v.slices, "STEPS": k} for k in (v.steps + 1, v.steps - 1)
                if 1 <= k <= MAX_STEPS]

    def counted_text(self, frame: FrameState) -> str:
        v = frame.settings.of(self.parameters)
        return f"{v.slices}x{v.steps}"

    def other_defines(self, frame: FrameState) -> dict[str, object]:
        return sampling_defines(frame)

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        s = frame.settings
        v = s.of(self.parameters)
        return {
            "slice_count": v.slices,
            "step_count": v.steps,
            "directions": frame.pattern["directions"],
            "fractions": frame.pattern["fractions"][:, None],
            "min_step": MIN_STEP_PIXELS,
            "unproject": tuple(unproject_terms(frame.projection, frame.size).tolist()),
            "radius_scale": pixel_radius_scale(frame.projection, frame.size, s.radius),
            "radius": s.radius,
            "rotations": frame.pattern["rotations"],
            "screen_size": frame.size,
            "cosine_weighted": s.cosine,
        }


class SliceFloorPass(ScreenPass):
    """Not part of a frame: a slice pass's texel fetches (its own z and normal, then one z
    per step and side, four with INTERPOLATE) at offsets like its steps', each with one
    compare and one accumulate, and no other work; the bench times it beside the pass.
    Each technique that marches slices has one, with its own ``parameters`` (their slices
    and steps) and ``name``."""

    shader = "slices/slice_floor.glsl"
    parameters: ClassVar  # its technique's ParameterSet
    inputs = ("normal", "view_z")
    outputs: ClassVar = outputs_of("fetch_floor")
    covered_only = True  # where its pass runs
    uniforms_set = ("offsets",)
    default_defines: ClassVar = {"SLICES": DEFAULT_SLICES, "STEPS": DEFAULT_STEPS}
    typical_depth = 1.0  # eye-space distance; gl/floor.py sets the frame's median

    def defines(self, frame: FrameState) -> dict[str, object]:
        v = frame.settings.of(self.parameters)
        return {"SLICES": v.slices, "STEPS": v.steps,
                **({"INTERPOLATE": 1} if frame.settings.interpolate else {})}

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        # the steps' offsets on the +d side at the median covered depth (the -d side reads
        # the negated ones), slice-major as the pass marches
        s = frame.settings
        v = s.of(self.parameters)
        pixels = pixel_radius_scale(frame.projection, frame.size, s.radius) / self.typical_depth
        reach = step_fractions(v.steps).astype(np.float64) * pixels + MIN_STEP_PIXELS
        d = slice_directions(v.slices).astype(np.float64)
        offsets = np.floor(d[:, None, :] * reach[None, :, None] + 0.5).reshape(-1, 2)
        return {"offsets": offsets.astype(np.int32)}
