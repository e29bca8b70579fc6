"""The scene's vertices and indices on the GPU: uploaded once per scene and shared by every
pass that draws the objects (the g-buffer and forward passes), with the per-object draw
loop they share."""

from __future__ import annotations

from collections.abc import Callable

import moderngl
import numpy as np

from ..frame import FrameState
from ..scene.model import VERTEX_ATTRIBUTES, VERTEX_FORMAT


class SceneGeometry:
    """Owned by the pipeline. A camera move changes only the per-object matrices, not the
    buffers; a new scene (``frame.scene_version``) uploads new ones."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.vbo: moderngl.Buffer | None = None
        self.ibo: moderngl.Buffer | None = None
        self._scene_version: int | None = None
        self._arrays: dict[int, tuple[moderngl.Program, moderngl.VertexArray]] = {}

    def vertex_array(self, program: moderngl.Program, frame: FrameState) -> moderngl.VertexArray:
        """``program``'s vertex array over the frame's scene."""
        if frame.scene_version != self._scene_version or self.vbo is None:
            self.release()
            scene = frame.scene
            self.vbo = self.ctx.buffer(scene.vertex_data().tobytes())
            self.ibo = self.ctx.buffer(scene.triangle_indices().tobytes())
            self._scene_version = frame.scene_version
        entry = self._arrays.get(id(program))
        if entry is None or entry[0] is not program:
            vao = self.ctx.vertex_array(
                program, [(self.vbo, VERTEX_FORMAT, *VERTEX_ATTRIBUTES)],
                index_buffer=self.ibo, index_element_size=4,
            )
            entry = self._arrays[id(program)] = (program, vao)
        return entry[1]

    def draw(self, program: moderngl.Program, frame: FrameState,
             per_object: Callable[[object, np.ndarray], None], cull_closed: bool = True) -> None:
        """Draw every object with ``program`` into the bound framebuffer (depth test on);
        ``per_object(obj, object_to_eye)`` sets that object's uniforms."""
        vao = self.vertex_array(program, frame)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.BLEND)
        scene, view = frame.scene, frame.camera.view()
        # Faces are drawn from both sides (the ground plane seen from below keeps its +y
        # normal), except the back faces of closed objects seen from outside, which are
        # always hidden: culling them halves llvmpipe's setup work for those objects.
        cull = scene.cullable(frame.camera, frame.size[0] / frame.size[1]) \
            if cull_closed else [False] * len(scene.objects)
        parts = zip(scene.objects, scene.object_to_eye(view), scene.index_ranges(), cull,
                    strict=True)
        for obj, to_eye, (first, count), on in parts:
            if on:
                self.ctx.enable(moderngl.CULL_FACE)
            else:
                self.ctx.disable(moderngl.CULL_FACE)
            per_object(obj, to_eye)
            vao.render(moderngl.TRIANGLES, vertices=count, first=first)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)

    def forget(self, program: moderngl.Program) -> None:
        """Release the vertex array of a program about to be released."""
        entry = self._arrays.pop(id(program), None)
        if entry is not None:
            entry[1].release()

    def release(self) -> None:
        for _, vao in self._arrays.values():
            vao.release()
        self._arrays.clear()
        for buffer in (self.vbo, self.ibo):
            if buffer is not None:
                buffer.release()
        self.vbo = self.ibo = None
        self._scene_version = None
