"""The silhouette pass (shaders/silhouette.glsl), the "silhouette" effect: material, normal
and depth edges."""

from __future__ import annotations

from typing import ClassVar

from .base import BufferSpec, ScreenPass


class SilhouettePass(ScreenPass):
    name = "silhouette"
    shader = "silhouette.glsl"
    inputs = ("position", "normal", "material")
    outputs: ClassVar = {"silhouette": BufferSpec(1, "f1")}
    effect = "silhouette"
    toggles = (("silhouette", "silhouettes are off"),)
