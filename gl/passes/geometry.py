"""The scene's vertices, indices and textures on the GPU: uploaded once per scene and
shared by every pass that draws the objects (the g-buffer and forward passes), with the
per-object draw loop they share."""

from __future__ import annotations

import time
from collections.abc import Callable

import moderngl
import numpy as np

from ..frame import FrameState
from ..scene.model import VERTEX_ATTRIBUTES, VERTEX_FORMAT, Texture

GL_SRGB8_ALPHA8 = 0x8C43  # sampled as linear colour: glTF's base colour is sRGB-encoded
BASE_COLOR_UNIT = 0  # the texture unit of the object passes' `base_color` sampler
NORMAL_MAP_UNIT = 1  # and of their `normal_map` (NORMAL_MAP defined)
# the uniforms draw() fills per object, which both object passes declare
OBJECT_UNIFORMS = ("object_to_eye", "normal_matrix", "uv_scale", "base_color",
                   "flip_back_faces", "alpha_factor", "alpha_cutoff", "normal_map",
                   "normal_scale")
_FILTERS = {"nearest": moderngl.NEAREST, "linear": moderngl.LINEAR}
_MIPMAP_FILTERS = {"nearest": moderngl.NEAREST_MIPMAP_LINEAR,
                   "linear": moderngl.LINEAR_MIPMAP_LINEAR}


def proxy_note(frame: FrameState) -> str | None:
    """What an object pass says of a frame drawn by proxies (None when it is not)."""
    if not frame.proxies:
        return None
    scene = frame.scene
    drawn = sum(g.proxy.triangle_count if g.proxy is not None else g.triangle_count
                for g in scene.geometries())
    full = sum(g.triangle_count for g in scene.geometries())
    return f"proxy while moving: {drawn:,} of {full:,} triangles"


def gl_matrix(m: np.ndarray) -> np.ndarray:
    """A row-major float64 matrix as the column-major float32 GLSL expects."""
    return np.ascontiguousarray(m.T, dtype=np.float32)


def texture_image(texture: Texture) -> tuple[np.ndarray, tuple[float, float]]:
    """The image to upload, RGBA (bottom row first, as OpenGL's t runs up) and the scale of the
    texture coordinates: a mirrored axis (GL_MIRRORED_REPEAT, which moderngl does not
    expose) is the image and its mirror side by side, repeated, at half the scale."""
    image = texture.pixels[::-1]
    if image.shape[2] == 3:  # uploaded as RGBA: llvmpipe keeps RGB8 in more memory, not less
        image = np.concatenate([image, np.full(image.shape[:2] + (1,), 255, np.uint8)],
                               axis=2)
    scale = [1.0, 1.0]
    if texture.wrap[0] == "mirror":
        image = np.concatenate([image, image[:, ::-1]], axis=1)
        scale[0] = 0.5
    if texture.wrap[1] == "mirror":
        image = np.concatenate([image, image[::-1]], axis=0)
        scale[1] = 0.5
    return np.ascontiguousarray(image), (scale[0], scale[1])


class SceneGeometry:
    """Owned by the pipeline. A camera move changes only the per-object matrices, not the
    buffers; a new scene (``frame.scene_version``) uploads new ones. ``upload_ms`` is how
    long the last upload took (vertices, indices, textures and their mipmaps)."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.vbo: moderngl.Buffer | None = None
        self.ibo: moderngl.Buffer | None = None
        self.textures: dict[int, tuple[moderngl.Texture, tuple[float, float]]] = {}
        self.white: moderngl.Texture | None = None
        self.upload_ms: float | None = None
        self._scene_version: int | None = None
        self._arrays: dict[int, tuple[moderngl.Program, moderngl.VertexArray]] = {}

    def _upload(self, frame: FrameState) -> None:
        self.release()
        start = time.perf_counter()
        scene = frame.scene
        # from the arrays themselves (a bytes copy would double a big mesh's memory)
        self.vbo = self.ctx.buffer(scene.vertex_data())
        self.ibo = self.ctx.buffer(scene.triangle_indices())
        self.white = self.ctx.texture((1, 1), 4, bytes([255, 255, 255, 255]),
                                      internal_format=GL_SRGB8_ALPHA8)
        for texture in scene.textures():
            image, scale = texture_image(texture)
            gpu = self.ctx.texture((image.shape[1], image.shape[0]), 4, image,
                                   internal_format=GL_SRGB8_ALPHA8 if texture.srgb else None)
            del image  # the upload's copy
            texture.forget()  # the GPU has it: decoded again from the file's bytes if needed
            minify = _MIPMAP_FILTERS if texture.mipmaps else _FILTERS
            if texture.mipmaps:
                gpu.build_mipmaps()
            gpu.filter = (minify[texture.min_filter], _FILTERS[texture.mag_filter])
            gpu.repeat_x = texture.wrap[0] != "clamp"
            gpu.repeat_y = texture.wrap[1] != "clamp"
            self.textures[id(texture)] = (gpu, scale)
        self.ctx.finish()
        self.upload_ms = (time.perf_counter() - start) * 1e3
        self._scene_version = frame.scene_version

    def vertex_array(self, program: moderngl.Program, frame: FrameState) -> moderngl.VertexArray:
        """``program``'s vertex array over the frame's scene."""
        if frame.scene_version != self._scene_version or self.vbo is None:
            self._upload(frame)
        entry = self._arrays.get(id(program))
        if entry is None or entry[0] is not program:
            # attributes a program does not read (compiled away) are skipped
            present = [name for name in VERTEX_ATTRIBUTES if name in program]
            layout = " ".join(
                fmt if name in present else f"{int(fmt[:-1]) * 4}x"
                for fmt, name in zip(VERTEX_FORMAT.split(), VERTEX_ATTRIBUTES, strict=True))
            vao = self.ctx.vertex_array(
                program, [(self.vbo, layout, *present)],
                index_buffer=self.ibo, index_element_size=4,
            )
            entry = self._arrays[id(program)] = (program, vao)
        return entry[1]

    def draw(self, program: moderngl.Program, frame: FrameState,
             per_object: Callable[[object, dict[str, object]], None],
             cull_closed: bool = True) -> None:
        """Draw every object with ``program`` into the bound framebuffer (depth test on);
        ``per_object(obj, uniforms)`` sets that object's uniforms: its own, and those of
        OBJECT_UNIFORMS given in ``uniforms``. The object's base-colour texture (white
        without one) is bound to BASE_COLOR_UNIT."""
        vao = self.vertex_array(program, frame)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.BLEND)
        scene, view = frame.scene, frame.camera.view()
        # Back faces as the material says (Material.back_faces): culled for a single-sided
        # one; otherwise drawn, with the normal as stored or turned toward the viewer, and
        # culled only where they are always hidden (a closed object seen from outside:
        # culling them halves llvmpipe's setup work for those objects). A mirrored object's
        # front faces are its clockwise ones.
        cull = scene.cullable(frame.camera, frame.size[0] / frame.size[1], frame.proxies)
        if not cull_closed:
            cull = [o.material.back_faces == "cull" for o in scene.objects]
        parts = zip(scene.objects, scene.object_to_eye(view), scene.normal_to_eye(view),
                    scene.index_ranges(frame.proxies), cull, strict=True)
        for obj, to_eye, normals, (first, count), on in parts:
            if on:
                self.ctx.enable(moderngl.CULL_FACE)
            else:
                self.ctx.disable(moderngl.CULL_FACE)
            self.ctx.front_face = "cw" if obj.mirrored else "ccw"
            material = obj.material
            texture = material.texture
            gpu, scale = self.textures.get(id(texture), (self.white, (1.0, 1.0))) \
                if texture is not None else (self.white, (1.0, 1.0))
            gpu.use(location=BASE_COLOR_UNIT)
            bumps = material.normal_texture
            bent = bumps is not None and obj.geometry.tangents is not None
            self.textures.get(id(bumps), (self.white, None))[0].use(location=NORMAL_MAP_UNIT)
            per_object(obj, {"object_to_eye": gl_matrix(to_eye),
                             "normal_matrix": gl_matrix(normals), "uv_scale": scale,
                             "base_color": BASE_COLOR_UNIT,
                             "flip_back_faces": material.back_faces == "flip",
                             "alpha_factor": float(material.alpha),
                             "alpha_cutoff": material.cutoff,
                             "normal_map": NORMAL_MAP_UNIT,
                             "normal_scale": float(material.normal_scale) if bent else 0.0})
            vao.render(moderngl.TRIANGLES, vertices=count, first=first)
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.CULL_FACE)
        self.ctx.front_face = "ccw"

    def forget(self, program: moderngl.Program) -> None:
        """Release the vertex array of a program about to be released."""
        entry = self._arrays.pop(id(program), None)
        if entry is not None:
            entry[1].release()

    def release(self) -> None:
        for _, vao in self._arrays.values():
            vao.release()
        self._arrays.clear()
        for gpu, _ in self.textures.values():
            gpu.release()
        self.textures.clear()
        for resource in (self.vbo, self.ibo, self.white):
            if resource is not None:
                resource.release()
        self.vbo = self.ibo = self.white = None
        self._scene_version = None
