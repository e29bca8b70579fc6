"""The GTAO technique's passes: horizon-based AO (shaders/gtao.glsl, CPU twin
gl/twin/gtao.py) and the fetch floor the bench times it against (shaders/gtao_floor.glsl).
The sampling pattern and every constant the two share are in gl/slices.py."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..frame import NEUTRAL_VALUES, FrameState
from ..params.gtao import PARAMETERS
from ..slices import (
    DEFAULT_SLICES,
    DEFAULT_STEPS,
    HORIZON_EPSILON,
    MAX_SLICES,
    MAX_STEPS,
    MIN_STEP_PIXELS,
    falloff_terms,
    pixel_radius_scale,
    slice_directions,
    step_fractions,
    unproject_terms,
)
from .base import BufferSpec, ScreenPass, UnrolledPass, glsl_array, sampling_defines


def pattern_defines(slices: int, steps: int) -> dict[str, object]:
    """The defines of a (slices, steps) program: the counts, and the pattern the uniforms
    of the uniform-loop program carry (gl/slices.py), as constants (slice_march.glsl)."""
    return {"SLICES": slices, "STEPS": steps,
            "SLICE_DIRECTIONS": glsl_array("vec2", slice_directions(slices)),
            "STEP_FRACTIONS": glsl_array("float", step_fractions(steps))}


class SlicePass(UnrolledPass):
    """What the passes that march GTAO's slices and steps share (GTAO's and the visibility
    bitmask's, gl/passes/bitmask.py): one program per (slices, steps) of its own
    ``parameters``, drawn by the uniform-loop program while it is built (base.py:
    UnrolledPass), and the uniforms of the march (shaders/slice_march.glsl)."""

    parameters: ClassVar = PARAMETERS
    inputs = ("normal", "view_z")
    outputs: ClassVar = {"visibility": BufferSpec(1, "f4")}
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


class GtaoPass(SlicePass):
    """Per pixel, ``slices`` screen directions with ``steps`` depth samples each way; the
    cosine-weighted visible arc between the two horizons, in closed form. Writes the
    visibility the final image is multiplied by."""

    name = "gtao"
    shader = "gtao.glsl"
    uniforms_set = ("directions", "fractions", "min_step", "horizon_epsilon", "unproject",
                    "radius_scale", "radius", "falloff_terms", "rotations", "screen_size",
                    "cosine_weighted", "slice_count", "step_count")

    def other_defines(self, frame: FrameState) -> dict[str, object]:
        v = frame.settings.of(PARAMETERS)
        return {**super().other_defines(frame), **({"FALLOFF": 1} if v.falloff > 0 else {}),
                **({"AZIMUTH_WEIGHTS": 1} if v.azimuth_weights else {})}

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        v = frame.settings.of(PARAMETERS)
        return {**super().uniforms(frame), "horizon_epsilon": HORIZON_EPSILON,
                "falloff_terms": tuple(falloff_terms(frame.settings.radius,
                                                     v.falloff).tolist())}


class GtaoFloorPass(ScreenPass):
    """Not part of a frame: the GTAO pass's texel fetches (its own z and normal, then one z
    per step and side, four with INTERPOLATE) at offsets like its steps', each with one
    compare and one accumulate, and no other work; the bench times it beside the pass.
    A technique that marches the same slices and steps reads the same texels: its baseline
    is this one with its own ``parameters`` (their slices and steps)."""

    name = "gtao_floor"
    shader = "gtao_floor.glsl"
    parameters: ClassVar = PARAMETERS
    inputs = ("normal", "view_z")
    outputs: ClassVar = {"fetch_floor": BufferSpec(1, "f4")}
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
