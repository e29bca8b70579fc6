"""The final pass (shaders/final.glsl), the ubershader: the lit colour times visibility."""

from __future__ import annotations

from typing import ClassVar

from ..frame import FrameState
from .base import ScreenPass, outputs_of
from .lighting import LIGHTING_UNIFORMS, lighting_uniforms, material_table


class FinalPass(ScreenPass):
    name = "final"
    shader = "final.glsl"
    inputs = ("diffuse", "position", "normal", "material")
    optional_inputs = ("visibility", "blurred_visibility", "silhouette")
    outputs: ClassVar = outputs_of("final")
    uniforms_set = (*LIGHTING_UNIFORMS, "materials", "background")
    default_defines: ClassVar = {"LIGHT_COUNT": 1}

    def defines(self, frame: FrameState) -> dict[str, object]:
        # what multiplies the lit colour is a define too: a uniform `if` costs every branch
        active = frame.active_outputs
        defines: dict[str, object] = {"LIGHT_COUNT": len(frame.scene.lights)}
        if "blurred_visibility" in active:
            defines["USE_BLURRED"] = 1
        elif "visibility" in active:
            defines["USE_VISIBILITY"] = 1
        if "silhouette" in active:
            defines["USE_SILHOUETTE"] = 1
        return defines

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.scene_version, frame.camera, frozenset(frame.active_outputs))

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        scene = frame.scene
        return {**lighting_uniforms(frame), "materials": material_table(scene),
                "background": tuple(scene.background)}
