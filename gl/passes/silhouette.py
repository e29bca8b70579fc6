"""The silhouette pass (shaders/silhouette.glsl), the "silhouette" effect: material, normal
and depth edges."""

from __future__ import annotations

from typing import ClassVar

from .base import ScreenPass, outputs_of


class SilhouettePass(ScreenPass):
    name = "silhouette"
    shader = "silhouette.glsl"
    inputs = ("position", "normal", "material")
    outputs: ClassVar = outputs_of("silhouette")
    effect = "silhouette"
    toggles = (("silhouette", "silhouettes are off"),)
