"""The hemisphere technique's passes: the assignment's SSAO pass (shaders/hemisphere.glsl,
CPU twin gl/twin/hemisphere.py) and the fetch floor the bench times it against
(shaders/offset_floor.glsl, which the kernel's baseline shares)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..camera import perspective_terms
from ..frame import NEUTRAL_VALUES, FrameState
from ..params.hemisphere import PARAMETERS
from ..rays import DEFAULT_RAY_COUNT, MAX_RAYS, sample_rays
from .base import BufferSpec, ScreenPass, UnrolledPass, sampling_defines, written_out


def frame_rays(frame: FrameState) -> np.ndarray:
    """The rays of this frame's pattern (the technique's, or a captured frame's)."""
    return frame.pattern["rays"]


def offset_fetches(count: int) -> str:
    """The fetch floor's reads written out (offset_floor.glsl: OFFSET_FETCHES)."""
    return " ".join(f"FETCH({i})" for i in range(count))


class HemispherePass(UnrolledPass):
    """Rays on the normal-oriented hemisphere, projected; blocked where the stored surface
    is in front of the sample. Writes the visibility the final image is multiplied by.

    Each ray set has a program of its own (the rays written out), drawn by the uniform-loop
    program while it is built (base.py: UnrolledPass)."""

    name = "hemisphere"
    shader = "hemisphere.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = {"visibility": BufferSpec(1, "f4")}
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


class HemisphereFloorPass(ScreenPass):
    """Not part of a frame: the same texel fetches as the hemisphere pass and no other work,
    which the bench times beside it (gl/floor.py). A pass that reads one eye z per point
    of a set derives from it and says which points (``sample_points``)."""

    name = "hemisphere_floor"
    shader = "offset_floor.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = {"fetch_floor": BufferSpec(1, "f4")}
    covered_only = True  # where its pass runs
    uniforms_set = ("offsets",)
    typical_depth = 1.0  # eye-space distance; gl/floor.py sets the frame's median
    default_defines: ClassVar = {"OFFSET_COUNT": DEFAULT_RAY_COUNT,
                                 "OFFSET_FETCHES": offset_fetches(DEFAULT_RAY_COUNT)}

    def sample_points(self, frame: FrameState) -> np.ndarray:
        """The (N, 3) points in the normal's frame whose reads it repeats: the rays."""
        return frame_rays(frame)

    def defines(self, frame: FrameState) -> dict[str, object]:
        count = len(self.sample_points(frame))
        return {"OFFSET_COUNT": count, "OFFSET_FETCHES": offset_fetches(count),
                **({"INTERPOLATE": 1} if frame.settings.interpolate else {})}

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        # The points' typical pixel offsets: their xy at the projected radius of the median
        # covered depth (``typical_depth``), so the floor reads texels as spread out as the
        # samples do.
        scale = frame.settings.radius * frame.projection[1, 1] / self.typical_depth \
            * frame.size[1] / 2.0
        return {"offsets": np.round(self.sample_points(frame)[:, :2] * scale).astype(np.int32)}
