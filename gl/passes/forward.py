"""The forward pass (shaders/forward.glsl): the final image drawn straight from the
objects, a shortcut for the g-buffer and final passes."""

from __future__ import annotations

from typing import ClassVar

import moderngl
import numpy as np

from ..frame import FrameState
from .base import Pass, outputs_of
from .gbuffer import OBJECT_PASS_UNIFORMS, camera_uniforms, surface_defines
from .geometry import proxy_note
from .lighting import LIGHTING_UNIFORMS, lighting_uniforms, material_table


class ForwardPass(Pass):
    """Not a step of the deferred graph but a shortcut for two of its passes (``replaces``):
    the pipeline runs it instead of the g-buffer and final passes when those are all a frame
    needs and only the final image is asked for (SSAO and silhouettes off, no g-buffer
    shown or read), and the g-buffer would have to be drawn. One colour target and a depth
    buffer of its own instead of five targets, and no screen pass (``bench`` times both
    ways). A captured g-buffer has no objects to draw."""

    name = "forward"
    shader = "forward.glsl"
    outputs: ClassVar = outputs_of("final")
    replaces: ClassVar = ("gbuffer", "final")
    uniforms_set = (*OBJECT_PASS_UNIFORMS, *LIGHTING_UNIFORMS, "diffuse", "params")
    default_defines: ClassVar = {"LIGHT_COUNT": 1}
    cull_closed = True

    def inactive_reason(self, frame: FrameState) -> str | None:
        if frame.capture is not None:
            return "a captured g-buffer has no objects to draw"
        if frame.settings.gbuffer != "float32":
            return "the framework's g-buffer lights the picture from its rounded values"
        return None

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.scene_version, frame.camera, frame.proxies)

    def prepare(self, frame: FrameState) -> None:
        super().prepare(frame)
        self.note = proxy_note(frame)

    def defines(self, frame: FrameState) -> dict[str, object]:
        return {"LIGHT_COUNT": len(frame.scene.lights), **surface_defines(frame)}

    def bind_framebuffer(self, textures: dict[str, moderngl.Texture]) -> None:
        target = textures["final"]
        depth = self.attach(self.ctx.depth_renderbuffer(target.size))
        self.framebuffer = self.ctx.framebuffer([target], depth)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        scene = frame.scene
        self.framebuffer.use()
        background = np.clip(np.asarray(scene.background, dtype=float), 0.0, 1.0)
        self.framebuffer.clear(*background, 1.0, depth=1.0)
        self.set_uniforms({**camera_uniforms(frame), **lighting_uniforms(frame)})
        table = material_table(scene)

        def per_object(obj, uniforms) -> None:
            self.set_uniforms({
                **uniforms,
                "diffuse": tuple(float(c) for c in obj.material.diffuse),
                "params": tuple(float(v) for v in table[obj.material.id]),
            })

        self.geometry.draw(self.program, frame, per_object, self.cull_closed)
