"""Interleaved SSAO's depth-aware 4x4 blur (shaders/blur.glsl; its CPU twin is
gl/twin/blur.py)."""

from __future__ import annotations

from typing import ClassVar

from ..frame import FrameState
from .base import BufferSpec, ScreenPass


class BlurPass(ScreenPass):
    name = "blur"
    shader = "blur.glsl"
    inputs = ("visibility", "normal")
    outputs: ClassVar = {"blurred_visibility": BufferSpec(1, "f4")}
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"), ("interleave", "interleaving is off"))
    uniforms_set = ("depth_tolerance",)

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.settings.radius)

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        # Neighbours further apart in eye z than the AO radius are taken for another
        # surface: what occludes one need not occlude the other.
        return {"depth_tolerance": frame.settings.radius}
