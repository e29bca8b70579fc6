"""The uniforms of shaders/lighting.glsl, which the final and forward passes share: the
scene's lights in eye space and each material's shading parameters by id."""

from __future__ import annotations

import numpy as np

from ..frame import FrameState
from ..scene.model import MAX_LIGHTS, MAX_MATERIALS, SHADING_MODELS, Scene

LIGHTING_UNIFORMS = ("ambient", "light_vectors", "light_colors")


def lighting_uniforms(frame: FrameState) -> dict[str, object]:
    """ambient, light_vectors (eye space: w = 0 a direction to the light, w = 1 a point
    light's position) and light_colors (colour times intensity)."""
    scene, view = frame.scene, frame.camera.view()
    vectors = np.zeros((MAX_LIGHTS, 4), dtype=np.float32)
    colors = np.zeros((MAX_LIGHTS, 3), dtype=np.float32)
    for i, light in enumerate(scene.lights):
        if light.kind == "directional":
            to_light = -view[:3, :3] @ np.asarray(light.direction, dtype=np.float64)
            vectors[i, :3] = to_light / np.linalg.norm(to_light)
        else:
            vectors[i] = (*(view @ np.array([*light.position, 1.0]))[:3], 1.0)
        colors[i] = np.asarray(light.color) * light.intensity
    return {"ambient": scene.ambient, "light_vectors": vectors, "light_colors": colors}


def material_table(scene: Scene) -> np.ndarray:
    """(MAX_MATERIALS, 3) float32 by material id: shading model, specular, shininess (an id
    two objects share gets the later one's, in both the final and the forward pass)."""
    table = np.zeros((MAX_MATERIALS, 3), dtype=np.float32)
    for mid, material in scene.materials().items():
        table[mid] = (SHADING_MODELS.index(material.shading), material.specular,
                      material.shininess)
    return table
