"""The hemisphere technique's passes: the assignment's SSAO pass (shaders/hemisphere.glsl,
CPU twin gl/twin/hemisphere.py) and the fetch floor the bench times it against
(shaders/hemisphere_floor.glsl)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..camera import perspective_terms
from ..frame import FrameState
from ..rays import DEFAULT_RAY_COUNT, MAX_RAYS, interleave_rotations
from .base import BufferSpec, ScreenPass


class _RayVariants(ScreenPass):
    """Variants by ray count (RAY_COUNT) and filtering (INTERPOLATE)."""

    default_defines: ClassVar = {"RAY_COUNT": DEFAULT_RAY_COUNT}

    def defines(self, frame: FrameState) -> dict[str, object]:
        defines: dict[str, object] = {"RAY_COUNT": len(frame.rays)}
        if frame.settings.interpolate:
            defines["INTERPOLATE"] = 1
        return defines


class HemispherePass(_RayVariants):
    """Rays on the normal-oriented hemisphere, projected; blocked where the stored surface
    is in front of the sample. Writes the visibility the final image is multiplied by.

    Each ray count has a program of its own (unrolled); while the one a frame needs is not
    built yet, a program with the count as a uniform draws the frame instead (the same
    visibility), and ``variants_ahead`` names what to build when the window is idle."""

    name = "hemisphere"
    shader = "hemisphere.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = {"visibility": BufferSpec(1, "f4")}
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)
    uniforms_set = ("rays", "rotations", "radius", "projection_xy", "screen_size",
                    "cosine_weighted", "ray_count")

    def state_key(self, frame: FrameState) -> tuple:
        s = frame.settings
        return (frame.size, s.radius, s.ray_count, s.distribution, s.seed, s.cosine,
                s.interpolate, s.interleave)

    def unrolled(self, frame: FrameState, count: int | None = None) -> dict[str, object]:
        defines = super().defines(frame)
        if count is not None:
            defines["RAY_COUNT"] = count
        if frame.settings.interleave:
            defines["INTERLEAVE"] = 1
        return defines

    def dynamic(self, frame: FrameState) -> dict[str, object]:
        defines = {k: v for k, v in self.unrolled(frame).items() if k != "RAY_COUNT"}
        return {**defines, "DYNAMIC_RAYS": 1}

    def defines(self, frame: FrameState) -> dict[str, object]:
        unrolled = self.unrolled(frame)
        if self.programs.drawn(self.shader, unrolled) \
                or not self.programs.drawn(self.shader, self.dynamic(frame)):
            self.note = None
            return unrolled
        self.note = f"uniform loop while the {len(frame.rays)}-ray program is built"
        return self.dynamic(frame)

    def variants_ahead(self, frame: FrameState) -> list[dict[str, object]]:
        """What the next frames may need, most wanted first: this count's own program, the
        uniform-loop one, and the neighbouring counts' (what e and E step to)."""
        n = len(frame.rays)
        return [self.unrolled(frame), self.dynamic(frame),
                *(self.unrolled(frame, m) for m in (n + 1, n - 1) if 1 <= m <= MAX_RAYS)]

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        s = frame.settings
        return {
            "ray_count": len(frame.rays),
            "rays": np.ascontiguousarray(frame.rays, dtype=np.float32),
            "rotations": interleave_rotations(),
            "radius": s.radius,
            "projection_xy": perspective_terms(frame.projection),
            "screen_size": frame.size,
            "cosine_weighted": s.cosine,
        }


class HemisphereFloorPass(_RayVariants):
    """Not part of a frame: the same texel fetches as the hemisphere pass and no other work,
    which the bench times beside it (gl/floor.py)."""

    name = "hemisphere_floor"
    shader = "hemisphere_floor.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = {"fetch_floor": BufferSpec(1, "f4")}
    uniforms_set = ("offsets",)
    typical_depth = 1.0  # eye-space distance; gl/floor.py sets the frame's median

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        # The rays' typical pixel offsets: their xy at the projected radius of the median
        # covered depth (``typical_depth``), so the floor reads texels as spread out as the
        # samples do.
        scale = frame.settings.radius * frame.projection[1, 1] / self.typical_depth \
            * frame.size[1] / 2.0
        return {"offsets": np.round(frame.rays[:, :2] * scale).astype(np.int32)}
