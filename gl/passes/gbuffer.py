"""The g-buffer pass (shaders/gbuffer.glsl): the scene's objects into diffuse, eye-space
position, normal, material id, eye z and depth."""

from __future__ import annotations

from typing import ClassVar

import moderngl

from ..frame import FrameState
from .base import BACKGROUND_DEPTH, Pass, outputs_of
from .geometry import OBJECT_UNIFORMS, gl_matrix, proxy_note

# What both object passes set: the projection, and per object (SceneGeometry.draw) its
# matrices and base-colour texture (shaders/object_vertex.glsl, surface.glsl).
OBJECT_PASS_UNIFORMS = ("projection", *OBJECT_UNIFORMS)


def camera_uniforms(frame: FrameState) -> dict[str, object]:
    return {"projection": gl_matrix(frame.projection)}


def surface_defines(frame: FrameState) -> dict[str, object]:
    """ALPHA_TEST when an object's material is alpha-masked (the test, a `discard`, is
    compiled only then: it turns off early depth testing for every object), NORMAL_MAP
    when one is normal-mapped."""
    scene = frame.scene
    defines: dict[str, object] = {}
    if scene is not None and scene.masked:
        defines["ALPHA_TEST"] = 1
    if scene is not None and scene.normal_mapped:
        defines["NORMAL_MAP"] = 1
    return defines


class GBufferPass(Pass):
    name = "gbuffer"
    shader = "gbuffer.glsl"
    outputs: ClassVar = outputs_of("gbuffer")  # gl/buffers.py
    uniforms_set = (*OBJECT_PASS_UNIFORMS, "diffuse", "material")
    cull_closed = True  # cull the back faces of closed objects seen from outside

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.scene_version, frame.camera, frame.proxies,
                frame.settings.gbuffer)

    def defines(self, frame: FrameState) -> dict[str, object]:
        # FRAMEWORK_GBUFFER: the CS5625 framework's precision (shaders/framework_gbuffer.glsl)
        framework = frame.settings.gbuffer == "framework"
        return {**surface_defines(frame), **({"FRAMEWORK_GBUFFER": 1} if framework else {})}

    def prepare(self, frame: FrameState) -> None:
        super().prepare(frame)
        self.note = proxy_note(frame)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        self.framebuffer.use()
        self.framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=BACKGROUND_DEPTH)
        if frame.capture is not None:
            # a replayed frame's buffers (gl/capture.py); one it does not hold stays clear
            for name, data in frame.capture.texture_bytes().items():
                textures[name].write(data)
            return
        self.set_uniforms(camera_uniforms(frame))

        def per_object(obj, uniforms) -> None:
            self.set_uniforms({
                **uniforms,
                "diffuse": tuple(float(c) for c in obj.material.diffuse),
                "material": int(obj.material.id),
            })

        self.geometry.draw(self.program, frame, per_object, self.cull_closed)
