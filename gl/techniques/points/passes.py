"""What the passes that sample a point set about the normal share (the hemisphere's rays,
the kernel's offsets: gl/techniques/hemisphere, gl/techniques/kernel): the fetch baseline
the bench times them against (shaders/points/offset_floor.glsl: the same texel fetches,
nothing else). Their shaders share shaders/points/sample_basis.glsl."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...frame import FrameState
from ...passes.base import ScreenPass, outputs_of


def offset_fetches(count: int) -> str:
    """The fetch floor's reads written out (offset_floor.glsl: OFFSET_FETCHES)."""
    return " ".join(f"FETCH({i})" for i in range(count))


class PointFloorPass(ScreenPass):
    """Not part of a frame: the texel fetches of a pass that reads one eye z per point of a
    set about the normal (the hemisphere's rays, the kernel's offsets), and no other work,
    which the bench times beside it (gl/floor.py). Each technique's derives from it, with
    its ``name`` and its points (``sample_points``)."""

    shader = "points/offset_floor.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = outputs_of("fetch_floor")
    covered_only = True  # where its pass runs
    uniforms_set = ("offsets",)
    typical_depth = 1.0  # eye-space distance; gl/floor.py sets the frame's median

    def sample_points(self, frame: FrameState) -> np.ndarray:
        """The (N, 3) points in the normal's frame whose reads it repeats."""
        raise NotImplementedError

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
