"""The passes of a user's shader in the pipeline: the layouts its contract reads, made from
the pipeline's g-buffer (shaders/user/), and the user's own pass, which draws the user's
fragment shader (gl/user/shader.py) and writes ``visibility`` as every AO pass does.

The layout passes run only in a frame whose AO pass reads them: the pipeline runs the
passes its outputs need."""

from __future__ import annotations

from typing import ClassVar

import moderngl
import numpy as np

from ..buffers import outputs_of
from ..frame import FrameState
from ..passes.base import ScreenPass
from .preflight import preflight
from .shader import (
    ASSIGNMENT,
    UserShader,
    UserShaderError,
    build,
    contract_uniforms,
    corner_vertex_array,
    noise_tile,
    ray_slots,
    read_user_shader,
    write_uniforms,
)

PREFLIGHT_SIZE = (1280, 962)  # a frame not drawn yet: at most the framework's canvas


class FrameworkLayoutPass(ScreenPass):
    """DiffuseBuffer and PositionBuffer in the CS5625 framework's layout (the assignment's
    contract)."""

    name = "framework_layout"
    shader = "user/framework_layout.glsl"
    inputs = ("position", "normal", "diffuse")
    outputs: ClassVar = outputs_of("framework_layout")


class EngineLayoutPass(ScreenPass):
    """The positive view-space depth the engine contract's ViewDepth reads."""

    name = "engine_layout"
    shader = "user/engine_layout.glsl"
    inputs = ("position",)
    outputs: ClassVar = outputs_of("engine_layout")


# the contract's texture names, and the pipeline's buffer each reads
ASSIGNMENT_TEXTURES = {"DiffuseBuffer": "framework_diffuse",
                       "PositionBuffer": "framework_position"}
ENGINE_TEXTURES = {"ViewDepth": "view_depth", "NDCDepth": "depth", "EyePosition": "position",
                   "ViewNormal": "normal"}


class UserPass(ScreenPass):
    """The user's fragment shader over the whole frame (its background pixels are its own
    to write: the framework drew them too). A subclass per shader (``user_pass_type``)."""

    user: ClassVar[UserShader]
    outputs: ClassVar = outputs_of("ssao")
    effect = "ssao"
    toggles = (("enabled", "SSAO is off"),)
    covered_only = False

    def __init__(self, resources):
        self._vbo = None
        self._vao = None
        self._noise = None
        super().__init__(resources)

    @property
    def textures_read(self) -> dict[str, str]:
        names = ASSIGNMENT_TEXTURES if self.user.contract == ASSIGNMENT else ENGINE_TEXTURES
        return {k: v for k, v in names.items() if k in self.program}

    # --- the program: the user's text, not the project's cache ---------------------------
    def variant(self, defines):
        if getattr(self, "_program", None) is None:
            self._adopt(build(self.ctx, self.user))
        return self._program

    def _adopt(self, program: moderngl.Program) -> None:
        """Draw with ``program`` from now on (its full-screen triangle made for it)."""
        self._program = program
        self._vbo, self._vao = corner_vertex_array(self.ctx, program)

    def reload(self) -> str | None:
        """Read the user's file again and rebuild its program (after a save); the compiler's
        lines (the file's name and line numbers) when it no longer builds, and then the last
        good program stays. A save that changes the contract or the textures it reads is
        refused the same way (they decide the passes the pipeline was made with)."""
        try:
            fresh = read_user_shader(self.user.path)
            # drawn once where it can be stopped first (a save may add a loop that never
            # ends; llvmpipe has no watchdog)
            preflight(self.user.path, self.framebuffer.size if self.framebuffer is not None
                      else PREFLIGHT_SIZE)
            if fresh.contract != self.user.contract or buffers_read(fresh) != self.inputs:
                return (f"{self.user.path.name}: its contract or the textures it reads "
                        "changed: start again with --shader to use them")
            program = build(self.ctx, fresh)
        except UserShaderError as exc:
            return str(exc)
        old = (self._vao, self._vbo, self._program)
        type(self).user = fresh
        self._adopt(program)
        self.program = program
        for obj in old:
            if obj is not None:
                obj.release()
        self.last_key = None
        return None

    def set_uniforms(self, values: dict[str, object]) -> None:
        write_uniforms(self.program, values)

    def bind_inputs(self, textures: dict[str, moderngl.Texture], active: set[str]) -> None:
        units = {}
        unit = 0
        for sampler, buffer in self.textures_read.items():
            if buffer == "depth":  # read depth values, not comparison results (present.py)
                textures[buffer].compare_func = ""
            textures[buffer].use(unit)
            units[sampler] = unit
            unit += 1
        if "NoiseTexture" in self.program:
            if self._noise is None:
                self._noise = self.ctx.texture((4, 4), 3, noise_tile().astype(np.float32)
                                               .tobytes(), dtype="f4")
                self._noise.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._noise.use(unit)
            units["NoiseTexture"] = unit
        self.set_uniforms(units)

    # --- what it depends on ---------------------------------------------------------------
    def state_key(self, frame: FrameState) -> tuple:
        s = frame.settings
        return (frame.size, s.radius, frame.pattern["rays"].tobytes(), frame.camera)

    def uniforms(self, frame: FrameState) -> dict[str, object]:
        contract = self.user.contract
        return contract_uniforms(contract, frame.size, frame.pattern["rays"],
                                 frame.settings.radius, frame.projection,
                                 ray_slots(self.program, contract))

    def draw(self, framebuffer: moderngl.Framebuffer | None = None) -> None:
        target = framebuffer or self.framebuffer
        target.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND)
        self._vao.render(moderngl.TRIANGLES, vertices=3)

    def release(self) -> None:
        super().release()
        for obj in (self._vao, self._vbo, self._noise, getattr(self, "_program", None)):
            if obj is not None:
                obj.release()
        self._vao = self._vbo = self._noise = self._program = None


def buffers_read(user: UserShader) -> tuple[str, ...]:
    """The pipeline's buffers of the textures ``user`` declares: only their layouts run."""
    names = ASSIGNMENT_TEXTURES if user.contract == ASSIGNMENT else ENGINE_TEXTURES
    declared = {u.name for u in user.uniforms}
    return tuple(dict.fromkeys(b for t, b in names.items() if t in declared))


def user_pass_type(user: UserShader, name: str) -> type[UserPass]:
    """The pass class of ``user``'s shader, called ``name`` (the technique's)."""
    return type(f"UserPass_{name}", (UserPass,), {
        "name": f"user_{name}", "shader": str(user.path), "user": user,
        "inputs": buffers_read(user)})


__all__ = ["EngineLayoutPass", "FrameworkLayoutPass", "UserPass", "UserShaderError",
           "user_pass_type"]
