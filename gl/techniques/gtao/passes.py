"""The GTAO technique's passes: horizon-based AO (shaders/gtao/gtao.glsl, CPU twin twin.py)
and its fetch baseline (the slices family's, gl/techniques/slices/passes.py, with GTAO's
slices and steps)."""

from __future__ import annotations

from typing import ClassVar

from ...frame import FrameState
from ..slices.constants import HORIZON_EPSILON, falloff_terms
from ..slices.passes import SliceFloorPass, SlicePass
from .params import PARAMETERS


class GtaoPass(SlicePass):
    """Per pixel, ``slices`` screen directions with ``steps`` depth samples each way; the
    cosine-weighted visible arc between the two horizons, in closed form. Writes the
    visibility the final image is multiplied by."""

    name = "gtao"
    shader = "gtao/gtao.glsl"
    parameters: ClassVar = PARAMETERS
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




class GtaoFloorPass(SliceFloorPass):
    """GTAO's fetch baseline (shaders/slices/slice_floor.glsl) for its slices and steps."""

    name = "gtao_floor"
    parameters: ClassVar = PARAMETERS
