"""The kernel SSAO's passes: the kernel pass (shaders/kernel/kernel.glsl, CPU twin twin.py)
and its fetch baseline (the points family's, gl/techniques/points/passes.py, at the
kernel's offsets)."""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ...buffers import NEUTRAL_VALUES
from ...camera import perspective_terms
from ...frame import FrameState
from ...passes.base import UnrolledPass, outputs_of, sampling_defines, written_out
from ..points.passes import PointFloorPass, offset_fetches
from .params import PARAMETERS
from .pattern import DEFAULT_KERNEL_SAMPLES, MAX_KERNEL_SAMPLES, kernel_offsets


def frame_offsets(frame: FrameState) -> np.ndarray:
    """The kernel offsets of this frame's pattern (the technique's, or a captured frame's)."""
    return frame.pattern["offsets"]


class KernelPass(UnrolledPass):
    """The kernel's offsets in the normal-oriented tangent frame, projected; occluded
    where the stored surface is at least the bias in front of the sample, weighted by the
    range check. Writes the visibility the final image is multiplied by.

    Each kernel has a program of its own (the offsets written out), drawn by the uniform-loop
    program while it is built (base.py: UnrolledPass)."""

    name = "kernel"
    shader = "kernel/kernel.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = outputs_of("ssao")
    covered_only = True  # the background is visible: never drawn (base.py: ScreenPass)
    background_value = NEUTRAL_VALUES["visibility"]
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)
    uniforms_set = ("offsets", "noise", "radius", "bias", "projection_xy", "screen_size",
                    "sample_count")
    default_defines: ClassVar = {"SAMPLE_COUNT": DEFAULT_KERNEL_SAMPLES, "KERNEL_SAMPLES":
                                 written_out("SAMPLE", kernel_offsets(DEFAULT_KERNEL_SAMPLES,
                                                                      PARAMETERS.values().seed))}
    constants: ClassVar = {"MAX_KERNEL_SAMPLES": MAX_KERNEL_SAMPLES}
    dynamic_define = "DYNAMIC_SAMPLES"

    def state_key(self, frame: FrameState) -> tuple:
        s = frame.settings
        return (frame.size, s.radius, s.of(PARAMETERS), frame_offsets(frame).tobytes(),
                frame.pattern["noise"].tobytes(), s.interpolate, s.interleave)

    def counts(self, frame: FrameState) -> dict[str, int]:
        return {"SAMPLE_COUNT": len(frame_offsets(frame))}

    def neighbours(self, frame: FrameState) -> list[dict[str, int]]:
        n = len(frame_offsets(frame))
        return [{"SAMPLE_COUNT": m} for m in (n + 1, n - 1) if 1 <= m <= MAX_KERNEL_SAMPLES]

    def unrolled(self, frame: FrameState, counts: dict[str, int] | None = None
                 ) -> dict[str, object]:
        """The count, and the offsets written out (kernel.glsl: KERNEL_SAMPLES): the
        frame's own, or for another count those its settings would give."""
        counts = counts or self.counts(frame)
        offsets = frame_offsets(frame)
        if counts["SAMPLE_COUNT"] != len(offsets):
            offsets = kernel_offsets(counts["SAMPLE_COUNT"], frame.settings.of(PARAMETERS).seed)
        return {**counts, "KERNEL_SAMPLES": written_out("SAMPLE", offsets),
                **self.other_defines(frame)}

    def counted_text(self, frame: FrameState) -> str:
        return f"{len(frame_offsets(frame))}-sample"

    def other_defines(self, frame: FrameState) -> dict[str, object]:
        return sampling_defines(frame)

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        s = frame.settings
        offsets = frame_offsets(frame)
        return {
            "sample_count": len(offsets),
            "offsets": np.ascontiguousarray(offsets, dtype=np.float32),
            "noise": np.ascontiguousarray(frame.pattern["noise"], dtype=np.float32),
            "radius": s.radius,
            "bias": s.of(PARAMETERS).bias,
            "projection_xy": perspective_terms(frame.projection),
            "screen_size": frame.size,
        }


class KernelFloorPass(PointFloorPass):
    """The kernel's fetch baseline (shaders/points/offset_floor.glsl) at its offsets."""

    name = "kernel_floor"
    default_defines: ClassVar = {"OFFSET_COUNT": DEFAULT_KERNEL_SAMPLES,
                                 "OFFSET_FETCHES": offset_fetches(DEFAULT_KERNEL_SAMPLES)}

    def sample_points(self, frame: FrameState) -> np.ndarray:
        return frame_offsets(frame)
