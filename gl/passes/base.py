"""What a pass is: one shader file, the buffers it reads and writes, the effect and toggles
that let it run, the parameters its output depends on, and the uniforms it sets.

A pass gets its programs from the pipeline's one ``ProgramCache`` (a variant per set of
defines) and the scene's vertex buffers from the pipeline's one ``SceneGeometry``; it owns
only its framebuffer (and what it attaches to it), and ``release()`` frees that.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import moderngl
import numpy as np

from ..buffers import BufferSpec, outputs_of
from ..frame import FrameState
from ..programs import ProgramCache, UniformDeclaration
from ..scene.model import MAX_LIGHTS, MAX_MATERIALS
from .geometry import SceneGeometry

__all__ = ["BufferSpec", "outputs_of"]  # what the passes take from here too

# Defines every program gets: constants defined once, in Python (a pass adds its own:
# ``Pass.constants``).
SHADER_DEFINES = {"MAX_LIGHTS": MAX_LIGHTS, "MAX_MATERIALS": MAX_MATERIALS}
# The buffer a ``covered_only`` pass tests against (the g-buffer's window depth), and the
# depth the g-buffer leaves on the background (its clear value): a surface is drawn nearer.
COVERAGE = "depth"
BACKGROUND_DEPTH = 1.0


@dataclass(frozen=True)
class PassResources:
    """What the pipeline lends every pass: its context, its programs, the scene's buffers."""

    ctx: moderngl.Context
    programs: ProgramCache
    geometry: SceneGeometry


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
    # The uniforms it sets (``uniforms()`` and the draw loop), checked against the shader
    # file (gl/programs.py: UniformDeclaration). Input samplers are declared by ``inputs``.
    uniforms_set: ClassVar[tuple[str, ...]] = ()
    # defines of the variant built when the pass is made (so a broken shader shows at once)
    default_defines: ClassVar[dict[str, object]] = {}
    # defines every variant of its shader gets: its constants (MAX_RAYS), defined in Python
    constants: ClassVar[dict[str, object]] = {}
    # runs only where a surface covers the pixel (ScreenPass: how)
    covered_only: ClassVar[bool] = False

    def __init__(self, resources: PassResources):
        self.ctx = resources.ctx
        self.programs = resources.programs
        self.geometry = resources.geometry
        self.framebuffer: moderngl.Framebuffer | None = None
        self.last_key: tuple | None = None
        self.note: str | None = None  # how the last prepared frame is drawn, if unusually
        self.variant_defines: dict[str, object] = {}  # of the variant the last frame used
        self._attachments: list = []  # what bind_framebuffer made beside the textures
        self.coverage: moderngl.Texture | None = None  # the depth a covered_only pass tests
        samplers = [f"{name}_buffer" for name in self.inputs + self.optional_inputs]
        self.declaration = UniformDeclaration(self.name,
                                              frozenset(self.uniforms_set) | frozenset(samplers))
        if self.constants:
            self.programs.constants(self.shader, self.constants)
        self.program = self.variant(self.default_defines)

    # --- what runs -----------------------------------------------------------------------
    def variant(self, defines: dict[str, object]) -> moderngl.Program:
        return self.programs.get(self.shader, defines, self.declaration)

    def defines(self, frame: FrameState) -> dict[str, object]:
        """The defines of the program variant this frame needs (a loop count that is a
        define has a length known at compile time, which llvmpipe unrolls; a path that is
        off is not compiled at all: llvmpipe runs both sides of a branch on a uniform)."""
        return dict(self.default_defines)

    def prepare(self, frame: FrameState) -> None:
        """Called before the inputs are bound: pick the variant this frame needs."""
        self.variant_defines = self.defines(frame)
        self.program = self.variant(self.variant_defines)

    def variants_ahead(self, frame: FrameState) -> list[dict[str, object]]:
        """Defines of the variants the next frames may need, to build while idle."""
        return []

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

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        """Every uniform of this frame, filled from the frame's settings in one place."""
        return {}

    def set_uniforms(self, values: dict[str, object]) -> None:
        self.declaration.write(self.program, values)

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        raise NotImplementedError

    # --- targets -------------------------------------------------------------------------
    def bind_framebuffer(self, textures: dict[str, moderngl.Texture]) -> None:
        color = [textures[n] for n, spec in self.outputs.items() if not spec.depth]
        depth = [textures[n] for n, spec in self.outputs.items() if spec.depth]
        self.framebuffer = self.ctx.framebuffer(
            color_attachments=color, depth_attachment=depth[0] if depth else None
        )

    def attach(self, obj):
        """Keep ``obj`` (a renderbuffer made for the framebuffer) to release with it."""
        self._attachments.append(obj)
        return obj

    def bind_inputs(self, textures: dict[str, moderngl.Texture], active: set[str]) -> None:
        units = {}
        for unit, name in enumerate(self.inputs + self.optional_inputs):
            if name in active:
                textures[name].use(unit)
                units[f"{name}_buffer"] = unit
        self.set_uniforms(units)

    def release_framebuffer(self) -> None:
        if self.framebuffer is not None:
            # moderngl re-binds the last used framebuffer when it makes a new one; if that
            # were this (deleted) one, GL would raise INVALID_OPERATION. Bind 0 first.
            self.ctx.detect_framebuffer(0).use()
            self.framebuffer.release()
            self.framebuffer = None
        self.coverage = None
        for obj in self._attachments:
            obj.release()
        self._attachments.clear()
        self.last_key = None

    def release(self) -> None:
        """Free what this pass owns (its framebuffer); its programs belong to the cache.
        Safe to call twice."""
        self.release_framebuffer()


class ScreenPass(Pass):
    """A pass that draws one triangle over the viewport.

    ``covered_only``: it runs only where a surface covers the pixel (the AO passes and their
    fetch floors). The g-buffer's depth (``COVERAGE``) is attached to its framebuffer, read
    and never written, and the triangle is drawn at window depth 1 (the background's, the
    g-buffer's clear value; every surface is nearer) with the test GREATER, so that the
    rasteriser's early depth test drops the background before the shader runs: llvmpipe
    skips a block of pixels that all fail it, where a return in the shader only masks the
    lanes and runs the rest (measured: a GTAO 1x8 pass on an all-background frame took 60 %
    of its time on an all-covered one). The background keeps ``background_value``, cleared
    before the draw. A target without that depth (a scratch texel without one) draws
    every pixel."""

    background_value: ClassVar[float] = 0.0

    def bind_framebuffer(self, textures: dict[str, moderngl.Texture]) -> None:
        self.coverage = textures.get(COVERAGE) if self.covered_only else None
        if self.coverage is None:
            super().bind_framebuffer(textures)
            return
        self.framebuffer = self.ctx.framebuffer(
            color_attachments=[textures[n] for n in self.outputs],
            depth_attachment=self.coverage)
        self.framebuffer.depth_mask = False  # the g-buffer's depth: tested, never written

    def draw(self, framebuffer: moderngl.Framebuffer | None = None) -> None:
        target = framebuffer or self.framebuffer
        target.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        covered = self.covered_only and target.depth_attachment is not None
        if covered:
            target.depth_mask = False
            target.clear(self.background_value)  # the colour only: depth writes are off
            self.ctx.enable(moderngl.DEPTH_TEST)
            self.ctx.depth_func = ">"
            self.ctx.depth_clamp_range = (BACKGROUND_DEPTH, BACKGROUND_DEPTH)  # every fragment
        try:
            self.programs.screen_vertex_array(self.program).render(moderngl.TRIANGLES,
                                                                   vertices=3)
        finally:
            if covered:  # the state every other pass expects
                self.ctx.depth_clamp_range = None
                self.ctx.depth_func = "<"
                self.ctx.disable(moderngl.DEPTH_TEST)

    def draw_once(self, frame: FrameState, defines: dict[str, object],
                  textures: dict[str, moderngl.Texture], target: moderngl.Framebuffer) -> None:
        """Draw the variant ``defines`` once into ``target`` (one texel of this pass's
        output format), with this frame's inputs and uniforms: what makes llvmpipe compile
        its machine code, ahead of the frame that needs it. This pass's own framebuffer and
        program are left as they were."""
        previous = self.program
        self.program = self.variant(defines)
        try:
            self.bind_inputs(textures, set(textures))
            self.set_uniforms(self.uniforms(frame))
            self.draw(target)  # its own one-texel viewport (moderngl keeps one per framebuffer)
            self.ctx.finish()
            self.programs.mark_drawn(self.shader, defines)
        finally:
            self.program = previous

    def run(self, frame: FrameState, textures: dict[str, moderngl.Texture]) -> None:
        self.set_uniforms(self.uniforms(frame))
        self.draw()


def glsl_number(x) -> str:
    """A float32 as a GLSL literal that parses back to the same float32."""
    return repr(float(np.float32(x)))


def glsl_vector(row) -> str:
    """A row of float32s as a GLSL vector constructor (vec2, vec3, vec4)."""
    return f"vec{len(row)}({', '.join(glsl_number(x) for x in row)})"


def glsl_array(kind: str, values) -> str:
    """A GLSL array constructor of float32 ``values``: (N,) floats or (N, k) vectors."""
    rows = np.asarray(values, dtype=np.float32)
    items = [glsl_number(x) if rows.ndim == 1 else glsl_vector(x) for x in rows]
    return f"{kind}[]({', '.join(items)})"


def written_out(macro: str, values) -> str:
    """``macro(v)`` for every row v of ``values`` (each a GLSL constant), in order: a loop
    over a pattern written out for the preprocessor, so that the shader has no loop (the
    GLSL compiler of llvmpipe unrolls none longer than 32) and no uniform reads."""
    rows = np.asarray(values, dtype=np.float32)
    return " ".join(f"{macro}({glsl_vector(row)})" for row in rows)


def sampling_defines(frame: FrameState) -> dict[str, object]:
    """The defines every AO pass (and its fetch baseline) takes from the shared settings:
    bilinear depth reads (INTERPOLATE), the 4x4 per-pixel rotation (INTERLEAVE)."""
    s = frame.settings
    return {**({"INTERPOLATE": 1} if s.interpolate else {}),
            **({"INTERLEAVE": 1} if s.interleave else {})}


class UnrolledPass(ScreenPass):
    """A screen pass whose sample counts are defines (loops of known length, which llvmpipe
    unrolls: one program per count), with a stand-in: one program whose counts are
    uniforms (``dynamic_define``), which draws a frame while the program of its counts is
    not built yet (the same arithmetic in the same order: the same result), so that a
    changed count answers at once. ``variants_ahead`` names what to build when idle."""

    dynamic_define: ClassVar[str]

    def counts(self, frame: FrameState) -> dict[str, int]:
        """The count defines of this frame (e.g. {"RAY_COUNT": 64})."""
        raise NotImplementedError

    def neighbours(self, frame: FrameState) -> list[dict[str, int]]:
        """The counts the next frames may step to (what e and E change)."""
        return []

    def counted_text(self, frame: FrameState) -> str:
        """The counts as the status says them: "64-ray"."""
        raise NotImplementedError

    def other_defines(self, frame: FrameState) -> dict[str, object]:
        """Every define besides the counts."""
        return {}

    def unrolled(self, frame: FrameState, counts: dict[str, int] | None = None
                 ) -> dict[str, object]:
        return {**(counts or self.counts(frame)), **self.other_defines(frame)}

    def dynamic(self, frame: FrameState) -> dict[str, object]:
        return {**self.other_defines(frame), self.dynamic_define: 1}

    def defines(self, frame: FrameState) -> dict[str, object]:
        unrolled = self.unrolled(frame)
        if self.programs.drawn(self.shader, unrolled) \
                or not self.programs.drawn(self.shader, self.dynamic(frame)):
            self.note = None
            return unrolled
        self.note = f"uniform loop while the {self.counted_text(frame)} program is built"
        return self.dynamic(frame)

    def variants_ahead(self, frame: FrameState) -> list[dict[str, object]]:
        """This frame's own program, the uniform-loop one, then the neighbours'."""
        return [self.unrolled(frame), self.dynamic(frame),
                *(self.unrolled(frame, c) for c in self.neighbours(frame))]
