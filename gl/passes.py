"""The render passes. Each is a small class with one shader file in shaders/, the buffers
it reads (``inputs``), the buffers it writes (``outputs``), the effect that calls for it
and the parameters its output depends on (``state_key``). The Pipeline decides which run.

Adding an effect means adding a pass (and its shader) to PASS_TYPES, not editing the
others.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar

import moderngl
import numpy as np

from .camera import perspective_terms
from .programs import build_program
from .rays import DEFAULT_RAY_COUNT, MAX_RAYS, interleave_rotations
from .scene import MAX_LIGHTS, MAX_MATERIALS, SHADING_MODELS, VERTEX_ATTRIBUTES, VERTEX_FORMAT

if TYPE_CHECKING:
    from .pipeline import FrameState

SHADER_DEFINES = {"MAX_RAYS": MAX_RAYS, "MAX_LIGHTS": MAX_LIGHTS, "MAX_MATERIALS": MAX_MATERIALS}


@dataclass(frozen=True)
class BufferSpec:
    """A texture a pass writes: components and moderngl dtype ('f1', 'f4', 'i4'), or depth."""

    components: int = 4
    dtype: str = "f4"
    depth: bool = False


def _matrix(m: np.ndarray) -> np.ndarray:
    """A row-major float64 matrix as the column-major float32 GLSL expects."""
    return np.ascontiguousarray(m.T, dtype=np.float32)


def _set(program: moderngl.Program, name: str, value) -> None:
    # a uniform the compiler found unused is absent from the program (after an edit of
    # the shader, any of them may be); skip it
    if name in program:
        program[name].value = value


def _write(program: moderngl.Program, name: str, data: np.ndarray) -> None:
    """Write a uniform (array) from numpy; the compiler may have shortened an array to the
    elements the shader can reach (a loop with a defined bound), so write only those."""
    if name in program:
        uniform = program[name]
        if data.ndim == 2 and data.shape[1] == uniform.dimension:  # an array of vectors
            data = data[: uniform.array_length]
        uniform.write(np.ascontiguousarray(data).tobytes())


class Pass:
    name: ClassVar[str]
    shader: ClassVar[str]
    inputs: ClassVar[tuple[str, ...]] = ()
    # read when their producer is active this frame, otherwise replaced by a neutral value
    optional_inputs: ClassVar[tuple[str, ...]] = ()
    outputs: ClassVar[dict[str, BufferSpec]]
    effect: ClassVar[str | None] = None  # the scene effect that calls for this pass
    # settings that must be on for this pass to run: (SSAOSettings field, why not if off)
    toggles: ClassVar[tuple[tuple[str, str], ...]] = ()

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.program = build_program(ctx, self.shader, SHADER_DEFINES)
        self.framebuffer: moderngl.Framebuffer | None = None
        self.last_key: tuple | None = None

    def prepare(self, frame: FrameState) -> None:
        """Called before the inputs are bound: pick what this frame needs (a variant)."""

    def inactive_reason(self, frame: FrameState) -> str | None:
        """Why this pass does not run in this frame, or None when it may run."""
        for setting, reason in self.toggles:
            if not getattr(frame.settings, setting):
                return reason
        if self.effect is not None and self.effect not in frame.scene.effects:
            return f"the scene does not call for {self.effect}"
        return None

    def state_key(self, frame: FrameState) -> tuple:
        """Everything besides its inputs that its output depends on."""
        return (frame.size,)

    def bind_framebuffer(self, textures: dict[str, moderngl.Texture]) -> None:
        color = [textures[n] for n, spec in self.outputs.items() if not spec.depth]
        depth = [textures[n] for n, spec in self.outputs.items() if spec.depth]
        self.framebuffer = self.ctx.framebuffer(
            color_attachments=color, depth_attachment=depth[0] if depth else None
        )

    def bind_inputs(self, textures: dict[str, moderngl.Texture], active: set[str]) -> None:
        for unit, name in enumerate(self.inputs + self.optional_inputs):
            if name in active:
                textures[name].use(unit)
                _set(self.program, f"{name}_buffer", unit)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        raise NotImplementedError

    def reload(self) -> None:
        """Rebuild the program from the shader file on disk. On a ShaderError the old
        program stays in use (and the error, with its log, goes to the caller)."""
        program = build_program(self.ctx, self.shader, SHADER_DEFINES)
        self.program.release()
        self.program = program
        self.last_key = None

    def release_framebuffer(self) -> None:
        if self.framebuffer is not None:
            self.framebuffer.release()
            self.framebuffer = None
        self.last_key = None

    def release(self) -> None:
        self.release_framebuffer()
        self.program.release()


class ScreenPass(Pass):
    """A pass that draws one triangle over the viewport."""

    def __init__(self, ctx: moderngl.Context):
        super().__init__(ctx)
        self.vao = ctx.vertex_array(self.program, [])

    def draw(self) -> None:
        self.framebuffer.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        self.vao.render(moderngl.TRIANGLES, vertices=3)

    def reload(self) -> None:
        super().reload()
        self.vao.release()
        self.vao = self.ctx.vertex_array(self.program, [])

    def release(self) -> None:
        self.vao.release()
        super().release()


class VariantPass(ScreenPass):
    """A screen pass compiled once per variant of its defines (``variant_defines``):
    a loop count that is a define has a length known at compile time, which llvmpipe
    unrolls, with no dynamic indexing into uniform arrays, and a path that is off is not
    compiled at all (llvmpipe runs both sides of a branch, even on a uniform).
    Variants are built on first use; the most recent ``max_variants`` are kept."""

    max_variants = 8
    default_defines: ClassVar[dict[str, object]] = {}

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.framebuffer = None
        self.last_key = None
        self._variants: dict[tuple, tuple[moderngl.Program, moderngl.VertexArray]] = {}
        self.use_variant(self.default_defines)

    def variant_defines(self, frame: FrameState) -> dict[str, object]:
        raise NotImplementedError

    def use_variant(self, defines: dict[str, object]) -> None:
        key = tuple(sorted(defines.items()))
        if key in self._variants:
            self._variants[key] = self._variants.pop(key)  # most recent last
        else:
            program = build_program(self.ctx, self.shader, {**SHADER_DEFINES, **defines})
            self._variants[key] = (program, self.ctx.vertex_array(program, []))
            while len(self._variants) > self.max_variants:
                old_program, old_vao = self._variants.pop(next(iter(self._variants)))
                old_vao.release()
                old_program.release()
        self.program, self.vao = self._variants[key]

    def prepare(self, frame: FrameState) -> None:
        self.use_variant(self.variant_defines(frame))

    def reload(self) -> None:
        # build the variant in use first: if it fails, every old variant stays
        key = next(k for k, v in self._variants.items() if v[0] is self.program)
        program = build_program(self.ctx, self.shader, {**SHADER_DEFINES, **dict(key)})
        for old_program, old_vao in self._variants.values():
            old_vao.release()
            old_program.release()
        self._variants = {key: (program, self.ctx.vertex_array(program, []))}
        self.program, self.vao = self._variants[key]
        self.last_key = None

    def release(self) -> None:
        self.release_framebuffer()
        for program, vao in self._variants.values():
            vao.release()
            program.release()
        self._variants.clear()


class RayVariantPass(VariantPass):
    """Variants by ray count (RAY_COUNT) and filtering (INTERPOLATE)."""

    default_defines: ClassVar = {"RAY_COUNT": DEFAULT_RAY_COUNT}

    def variant_defines(self, frame: FrameState) -> dict[str, object]:
        defines: dict[str, object] = {"RAY_COUNT": len(frame.rays)}
        if frame.settings.interpolate:
            defines["INTERPOLATE"] = 1
        return defines


class SceneGeometry:
    """The scene's vertices and indices on the GPU, uploaded once per scene, the vertex
    arrays that bind them to programs, and the per-object draw loop. Owned by each pass
    that draws the scene's objects (the g-buffer and forward passes)."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.vbo: moderngl.Buffer | None = None
        self.ibo: moderngl.Buffer | None = None
        self._scene_version: int | None = None
        self._arrays: dict[int, tuple[moderngl.Program, moderngl.VertexArray]] = {}

    def vertex_array(self, program: moderngl.Program, frame: FrameState):
        """The vertex array of ``program`` over the frame's scene (a camera move changes
        only the per-object matrices, not the buffers)."""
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

    def draw(self, program: moderngl.Program, frame: FrameState, per_object,
             cull_closed: bool = True) -> None:
        """Draw every object with ``program`` into the bound framebuffer (depth test on);
        ``per_object(obj)`` sets that object's own uniforms."""
        vao = self.vertex_array(program, frame)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.disable(moderngl.BLEND)
        scene, view = frame.scene, frame.camera.view()
        _write(program, "projection", _matrix(frame.projection))
        # the view is a rigid motion: its rotation turns world normals into eye space
        _write(program, "normal_matrix", _matrix(view[:3, :3]))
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
            _write(program, "object_to_eye", _matrix(to_eye))
            per_object(obj)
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


class GBufferPass(Pass):
    name = "gbuffer"
    shader = "gbuffer.glsl"
    outputs: ClassVar = {
        "diffuse": BufferSpec(4, "f1"),
        "position": BufferSpec(4, "f4"),
        "normal": BufferSpec(4, "f4"),
        "material": BufferSpec(1, "i4"),
        "view_z": BufferSpec(1, "f4"),
        "depth": BufferSpec(1, "f4", depth=True),
    }

    cull_closed = True  # cull the back faces of closed objects seen from outside

    def __init__(self, ctx: moderngl.Context):
        super().__init__(ctx)
        self.geometry = SceneGeometry(ctx)

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.scene_version, frame.camera)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        if frame.capture is not None:
            for name, data in frame.capture.texture_bytes().items():
                textures[name].write(data)
            return
        self.framebuffer.use()
        self.framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        program = self.program

        def per_object(obj) -> None:
            _set(program, "diffuse", tuple(float(c) for c in obj.material.diffuse))
            _set(program, "material", int(obj.material.id))

        self.geometry.draw(program, frame, per_object, self.cull_closed)

    def reload(self) -> None:
        old = self.program
        super().reload()
        self.geometry.forget(old)  # its vertex array belongs to the old program

    def release(self) -> None:
        self.geometry.release()
        super().release()


class SSAOPass(RayVariantPass):
    name = "ssao"
    shader = "ssao.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = {"visibility": BufferSpec(1, "f4")}
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)

    def state_key(self, frame: FrameState) -> tuple:
        s = frame.settings
        return (frame.size, s.radius, s.ray_count, s.distribution, s.seed, s.cosine,
                s.interpolate, s.interleave)

    def variant_defines(self, frame: FrameState) -> dict[str, object]:
        defines = super().variant_defines(frame)
        if frame.settings.interleave:
            defines["INTERLEAVE"] = 1
        return defines

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        s = frame.settings
        rays = np.ascontiguousarray(frame.rays, dtype=np.float32)
        _write(self.program, "rays", rays)
        if s.interleave:
            _write(self.program, "rotations", interleave_rotations())
        _set(self.program, "radius", s.radius)
        _set(self.program, "projection_xy", perspective_terms(frame.projection))
        _set(self.program, "screen_size", frame.size)
        _set(self.program, "cosine_weighted", s.cosine)
        self.draw()


class BlurPass(ScreenPass):
    """Interleaved SSAO's depth-aware 4x4 blur (shaders/blur.glsl)."""

    name = "blur"
    shader = "blur.glsl"
    inputs = ("visibility", "normal")
    outputs: ClassVar = {"blurred_visibility": BufferSpec(1, "f4")}
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"), ("interleave", "interleaving is off"))

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.settings.radius)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        _set(self.program, "depth_tolerance", frame.settings.radius)
        self.draw()


class SilhouettePass(ScreenPass):
    name = "silhouette"
    shader = "silhouette.glsl"
    inputs = ("position", "normal", "material")
    outputs: ClassVar = {"silhouette": BufferSpec(1, "f1")}
    effect = "silhouette"
    toggles = (("silhouette", "silhouettes are off"),)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        self.draw()


class FinalPass(VariantPass):
    name = "final"
    shader = "final.glsl"
    inputs = ("diffuse", "position", "normal", "material")
    optional_inputs = ("visibility", "blurred_visibility", "silhouette")
    outputs: ClassVar = {"final": BufferSpec(4, "f1")}
    default_defines: ClassVar = {"LIGHT_COUNT": 1}

    def variant_defines(self, frame: FrameState) -> dict[str, object]:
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

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        scene = frame.scene
        p = self.program
        _set_lights(p, frame)
        _set(p, "materials", [tuple(m) for m in material_table(scene)])
        _set(p, "background", tuple(scene.background))
        self.draw()


def _set_lights(program: moderngl.Program, frame: FrameState) -> None:
    """The lighting uniforms of lighting.glsl: the scene's lights in eye space."""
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
    _write(program, "light_vectors", vectors)
    _write(program, "light_colors", colors)
    _set(program, "ambient", scene.ambient)


def material_table(scene) -> np.ndarray:
    """(MAX_MATERIALS, 3) float32 by material id: shading model, specular, shininess (an id
    two objects share gets the later one's, in both the final and the forward pass)."""
    table = np.zeros((MAX_MATERIALS, 3), dtype=np.float32)
    for mid, material in scene.materials().items():
        table[mid] = (SHADING_MODELS.index(material.shading), material.specular,
                      material.shininess)
    return table


def unorm8(color) -> tuple[float, float, float]:
    """A colour as an 8-bit normalised target stores it (the g-buffer's diffuse)."""
    return tuple(float(v) for v in np.round(np.clip(np.asarray(color, float), 0, 1) * 255) / 255)


class ForwardPass(Pass):
    """The final image drawn straight from the objects (shaders/forward.glsl). Not a step
    of the deferred graph but a shortcut for two of its passes (``replaces``): the pipeline
    runs it instead of the g-buffer and final passes when those are all a frame needs and
    only the final image is asked for (SSAO and silhouettes off, no g-buffer shown or
    read), and the g-buffer would have to be drawn. One colour target and a depth buffer
    of its own instead of five targets, and no screen pass: 1.3-1.8x faster than the two
    passes on llvmpipe at 640x480 (``bench``). A captured g-buffer has no objects to draw."""

    name = "forward"
    shader = "forward.glsl"
    outputs: ClassVar = {"final": BufferSpec(4, "f1")}
    replaces: ClassVar = ("gbuffer", "final")
    cull_closed = True

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.framebuffer: moderngl.Framebuffer | None = None
        self.last_key: tuple | None = None
        self.geometry = SceneGeometry(ctx)
        self._depth: moderngl.Renderbuffer | None = None
        self._programs: dict[int, moderngl.Program] = {}  # by light count
        self.program = self._variant(1)  # a shader that does not build shows at once

    def _build(self, light_count: int) -> moderngl.Program:
        return build_program(self.ctx, self.shader, {**SHADER_DEFINES,
                                                     "LIGHT_COUNT": light_count})

    def _variant(self, light_count: int) -> moderngl.Program:
        if light_count not in self._programs:
            self._programs[light_count] = self._build(light_count)
        return self._programs[light_count]

    def inactive_reason(self, frame: FrameState) -> str | None:
        if frame.capture is not None:
            return "a captured g-buffer has no objects to draw"
        return None

    def state_key(self, frame: FrameState) -> tuple:
        return (frame.size, frame.scene_version, frame.camera)

    def prepare(self, frame: FrameState) -> None:
        self.program = self._variant(len(frame.scene.lights))

    def bind_framebuffer(self, textures: dict[str, moderngl.Texture]) -> None:
        target = textures["final"]
        self._depth = self.ctx.depth_renderbuffer(target.size)
        self.framebuffer = self.ctx.framebuffer([target], self._depth)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        scene, program = frame.scene, self.program
        self.framebuffer.use()
        background = np.clip(np.asarray(scene.background, dtype=float), 0.0, 1.0)
        self.framebuffer.clear(*background, 1.0, depth=1.0)
        _set_lights(program, frame)
        table = material_table(scene)

        def per_object(obj) -> None:
            _set(program, "diffuse", unorm8(obj.material.diffuse))
            _set(program, "params", tuple(float(v) for v in table[obj.material.id]))

        self.geometry.draw(program, frame, per_object, self.cull_closed)

    def reload(self) -> None:
        # build every variant first: if one fails, the old ones all stay
        built = {count: self._build(count) for count in self._programs}
        for program in self._programs.values():
            self.geometry.forget(program)
            program.release()
        self._programs = built
        self.program = next(iter(built.values()))
        self.last_key = None

    def release_framebuffer(self) -> None:
        super().release_framebuffer()
        if self._depth is not None:
            self._depth.release()
            self._depth = None

    def release(self) -> None:
        self.release_framebuffer()
        self.geometry.release()
        for program in self._programs.values():
            program.release()
        self._programs.clear()


PASS_TYPES: tuple[type[Pass], ...] = (
    GBufferPass, SSAOPass, BlurPass, SilhouettePass, FinalPass)
# Passes that stand for a chain of the ones above (``replaces``) where that chain is all
# a frame needs; they produce no buffer of their own in the graph.
SHORTCUT_TYPES: tuple[type[Pass], ...] = (ForwardPass,)


class FetchFloorPass(RayVariantPass):
    """Not part of a frame: the bench times it beside the SSAO pass (shaders/fetch_floor.glsl)."""

    name = "fetch_floor"
    shader = "fetch_floor.glsl"
    inputs = ("position", "normal", "view_z")
    outputs: ClassVar = {"fetch_floor": BufferSpec(1, "f4")}
    typical_depth = 1.0  # eye-space distance; the pipeline sets the frame's median

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        s = frame.settings
        # the rays' typical pixel offsets: their xy at the projected radius of the median
        # covered depth, so the floor reads texels as spread out as the samples are
        scale = s.radius * frame.projection[1, 1] / self.typical_depth * frame.size[1] / 2.0
        offsets = np.round(frame.rays[:, :2] * scale).astype(np.int32)
        _write(self.program, "offsets", offsets)
        self.draw()
