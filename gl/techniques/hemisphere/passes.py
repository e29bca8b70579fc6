"""The hemisphere technique's passes: the assignment's SSAO pass
(shaders/hemisphere/hemisphere.glsl, CPU twin twin.py) and its fetch baseline (the points
family's, gl/techniques/points/passes.py, at its rays)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...buffers import NEUTRAL_VALUES
from ...camera import perspective_terms
from ...frame import FrameState
from ...passes.base import UnrolledPass, outputs_of, sampling_defines, written_out
from ...rays import DEFAULT_RAY_COUNT, MAX_RAYS, sample_rays
from ..points.passes import PointFloorPass, offset_fetches
from .params import PARAMETERS


def frame_rays(frame: FrameState) -> np.ndarray:
    """The rays of this frame's pattern (the technique's, or a captured frame's)."""
    return frame.pattern["rays"]


class HemispherePass(UnrolledPass):
    """Rays on the normal-oriented hemisphere, projected; blocked where the stored surface
    is in front of the sample. Writes the visibility the final image is multiplied by.

    Each ray set has a program of its own (the rays written out), drawn by the uniform-loop
    program while it is built (base.py: UnrolledPass)."""

    name = "hemisphere"
    shader = "hemisphere/hemisphere.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = outputs_of("ssao")
    covered_only = True  # the background is visible: never drawn (base.py: ScreenPass)
    background_value = NEUTRAL_VALUES["visibility"]
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)
    uniforms_set = ("rays", "rotations", "radius", "projection_xy", "screen_size",
                    "cosine_weighted", "ray_count")
    default_defines: ClassVar = {"RAY_COUNT": DEFAULT_RAY_COUNT, "RAY_SAMPLES": written_out(
        "RAY", sample_rays(DEFAULT_RAY_COUNT, PARAMETERS.values().distribution)),
        "OWN_TEXEL": 1}
    constants: ClassVar = {"MAX_RAYS": MAX_RAYS}
    dynamic_define = "DYNAMIC_RAYS"

    def state_key(self, frame: FrameState) -> tuple:
        s = frame.settings
        return (frame.size, s.radius, s.of(PARAMETERS), frame_rays(frame).tobytes(), s.cosine,
                s.interpolate, s.interleave)

    def counts(self, frame: FrameState) -> dict[str, int]:
        return {"RAY_COUNT": len(frame_rays(frame))}

    def neighbours(self, frame: FrameState) -> list[dict[str, int]]:
        n = len(frame_rays(frame))
        return [{"RAY_COUNT": m} for m in (n + 1, n - 1) if 1 <= m <= MAX_RAYS]

    def unrolled(self, frame: FrameState, counts: dict[str, int] | None = None
                 ) -> dict[str, object]:
        """The count, and the rays written out (hemisphere.glsl: RAY_SAMPLES): the frame's
        own, or for another count those its settings would give."""
        counts = counts or self.counts(frame)
        rays = frame_rays(frame)
        if counts["RAY_COUNT"] != len(rays):
            v = frame.settings.of(PARAMETERS)
            rays = sample_rays(counts["RAY_COUNT"], v.distribution, v.seed)
        return {**counts, "RAY_SAMPLES": written_out("RAY", rays),
                **self.other_defines(frame)}

    def counted_text(self, frame: FrameState) -> str:
        return f"{len(frame_rays(frame))}-ray"

    def other_defines(self, frame: FrameState) -> dict[str, object]:
        # OWN_TEXEL: the inspector's own-texel rule (off: the assignment's rule alone)
        own = frame.settings.of(PARAMETERS).own_texel
        return {**sampling_defines(frame), **({"OWN_TEXEL": 1} if own else {})}

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        s = frame.settings
        rays = frame_rays(frame)
        return {
            "ray_count": len(rays),
            "rays": np.ascontiguousarray(rays, dtype=np.float32),
            "rotations": frame.pattern["rotations"],
            "radius": s.radius,
            "projection_xy": perspective_terms(frame.projection),
            "screen_size": frame.size,
            "cosine_weighted": s.cosine,
        }


class HemisphereFloorPass(PointFloorPass):
    """The hemisphere's fetch baseline (shaders/points/offset_floor.glsl) at its rays."""

    name = "hemisphere_floor"
    default_defines: ClassVar = {"OFFSET_COUNT": DEFAULT_RAY_COUNT,
                                 "OFFSET_FETCHES": offset_fetches(DEFAULT_RAY_COUNT)}

    def sample_points(self, frame: FrameState) -> np.ndarray:
        """The rays."""
        return frame_rays(frame)
