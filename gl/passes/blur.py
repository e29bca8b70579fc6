"""The blur of interleaved AO (shaders/blur.glsl; its CPU twin is gl/twin/blur.py): the
4x4 tile that holds one pixel of each rotation, averaged. Depth-aware (the neighbours on
the same surface) for the techniques that ask for it, a plain box (every texel of the
tile) for the kernel SSAO, as its implementations ship it (FrameState.blur)."""

from __future__ import annotations

from typing import ClassVar

from ..frame import FrameState
from .base import ScreenPass, outputs_of


class BlurPass(ScreenPass):
    name = "blur"
    shader = "blur.glsl"
    inputs = ("visibility", "normal")
    outputs: ClassVar = outputs_of("blur")
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)
    uniforms_set = ("depth_tolerance",)

    def inactive_reason(self, frame: FrameState) -> str | None:
        if frame.blur is None:
            return "interleaving is off"
        return super().inactive_reason(frame)

    def defines(self, frame: FrameState) -> dict[str, object]:
        return {"BOX": 1} if frame.blur == "box" else {}

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.settings.radius, frame.blur)

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        # Neighbours further apart in eye z than the AO radius are taken for another
        # surface: what occludes one need not occlude the other.
        return {"depth_tolerance": frame.settings.radius}
