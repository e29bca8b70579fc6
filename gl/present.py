"""The presenter: draws one pipeline buffer onto a framebuffer someone else owns (a Qt
widget's), with a display mapping, through shaders/present.glsl.

Each buffer's mapping is its declaration's (gl/buffers.py), as in
``inspector.results.pictures.to_rgb8`` (the PNG files): colour as it is, gray, normals
remapped from [-1, 1], positions remapped by a per-channel range, depth (window depth,
affine in 1 / distance) stretched over a range and through a colour map, material ids
through a palette. Colour maps and palettes are plain arrays from the caller:
the engine knows no colour-map library.
"""

from __future__ import annotations

from collections.abc import Mapping

import moderngl
import numpy as np

from .buffers import DISPLAY_OF, DISPLAYS
from .programs import ProgramCache, UniformDeclaration
from .scene.model import MAX_MATERIALS

# Display mappings (gl/buffers.py: DISPLAYS, each buffer's DISPLAY_OF), and "constant": an
# inactive buffer's neutral value; they reach present.glsl as defines (PRESENT_COLOR, ...).
MODES = (*DISPLAYS, "constant")
PRESENT_DEFINES = {f"PRESENT_{mode.upper()}": i for i, mode in enumerate(MODES)}
# Pixels no surface covers, in the remapped buffers (inspector.results.pictures).
DEFAULT_BACKGROUND = (24 / 255, 24 / 255, 28 / 255)
# The grey round a picture that does not fill its framebuffer.
DEFAULT_CLEAR = (0.16, 0.16, 0.17)

_UNITS = {"value_buffer": 0, "id_buffer": 1, "position_buffer": 2, "color_table": 3,
          "palette": 4}
_UNIFORMS = UniformDeclaration("present", frozenset(
    (*_UNITS, "has_mask", "target", "buffer_size", "range_low", "range_high", "background",
     "constant_value")))


def _as_rgb_float(table: np.ndarray, what: str) -> np.ndarray:
    table = np.asarray(table)
    if table.ndim != 2 or table.shape[1] not in (3, 4) or len(table) < 2:
        raise ValueError(f"{what} must be an (N, 3) or (N, 4) array with N >= 2, "
                         f"got shape {table.shape}")
    rgb = table[:, :3]
    if np.issubdtype(rgb.dtype, np.integer):
        rgb = rgb.astype(np.float32) / 255.0
    return np.ascontiguousarray(rgb, dtype=np.float32)


def fit_rect(content: tuple[int, int], area: tuple[int, int]) -> tuple[int, int, int, int]:
    """The largest rectangle of ``content``'s aspect ratio centred in ``area``, as
    (x, y, width, height) in whole pixels (x, y from the bottom-left, GL's convention; the
    rectangle is symmetric, so from the top-left too)."""
    cw, ch = content
    aw, ah = area
    scale = min(aw / cw, ah / ch)
    w, h = max(1, round(cw * scale)), max(1, round(ch * scale))
    return (aw - w) // 2, (ah - h) // 2, w, h


class _TableTexture:
    """A small RGB float texture re-uploaded only when its contents change."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.texture: moderngl.Texture | None = None
        self._bytes: bytes | None = None

    def update(self, rgb: np.ndarray) -> moderngl.Texture:
        data = rgb.tobytes()
        if self.texture is None or self.texture.size != (len(rgb), 1):
            self.release()
            self.texture = self.ctx.texture((len(rgb), 1), 3, dtype="f4")
            self.texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
            self._bytes = None
        if data != self._bytes:
            self.texture.write(data)
            self._bytes = data
        return self.texture

    def release(self) -> None:
        if self.texture is not None:
            self.texture.release()
            self.texture = None
        self._bytes = None


class Presenter:
    """Draws with present.glsl, one program per display mapping (from the pipeline's
    program cache), and owns the colour tables."""

    shader = "present.glsl"

    def __init__(self, ctx: moderngl.Context, programs: ProgramCache):
        self.ctx = ctx
        self.programs = programs
        self.program = self._use("color")  # a shader error shows at once
        self._color_table = _TableTexture(ctx)
        self._palette = _TableTexture(ctx)
        self._picture: moderngl.Texture | None = None  # a picture made on the CPU

    def _use(self, mode: str) -> moderngl.Program:
        defines = {**PRESENT_DEFINES, "PRESENT_MODE": MODES.index(mode)}
        self.program = self.programs.get(self.shader, defines, _UNIFORMS)
        return self.program

    def draw(
        self,
        framebuffer: moderngl.Framebuffer,
        buffer: str,
        textures: Mapping[str, moderngl.Texture],
        buffer_size: tuple[int, int],
        rect: tuple[int, int, int, int],
        *,
        lut: np.ndarray | None = None,
        palette: np.ndarray | None = None,
        value_range=None,
        constant: float | None = None,
        background=DEFAULT_BACKGROUND,
        clear=DEFAULT_CLEAR,
    ) -> None:
        """Draw ``textures[buffer]`` into ``rect`` (x, y, w, h from the bottom-left) of
        ``framebuffer``; the rest of the framebuffer is cleared to ``clear``.

        ``value_range`` is ((lo_x, lo_y, lo_z), (hi_x, hi_y, hi_z)) for position and
        (lo, hi) window depth for depth. ``constant`` draws a uniform gray instead (a
        buffer whose pass is inactive and reads as a neutral value).
        """
        if constant is not None:
            mode = "constant"
        elif buffer in DISPLAY_OF:
            mode = DISPLAY_OF[buffer]
        else:  # a buffer added since: one channel as gray, more as colour
            mode = "gray" if textures[buffer].components == 1 else "color"
        program = self._use(mode)
        framebuffer.use()
        self.ctx.disable(moderngl.DEPTH_TEST | moderngl.BLEND | moderngl.CULL_FACE)
        self.ctx.scissor = None
        framebuffer.clear(*clear, 1.0)
        if mode != "constant":
            texture = textures[buffer]
            if mode == "depth":
                texture.compare_func = ""  # read depth values, not comparison results
            texture.use(_UNITS["id_buffer" if mode == "material" else "value_buffer"])
        has_mask = mode in ("normal", "position", "depth") and "position" in textures
        if has_mask:
            textures["position"].use(_UNITS["position_buffer"])
        if mode == "depth":
            if lut is None:
                raise ValueError("showing depth needs a colour map (lut)")
            self._color_table.update(_as_rgb_float(lut, "lut")).use(_UNITS["color_table"])
        if mode == "material":
            if palette is None:
                raise ValueError("showing material ids needs a palette")
            rgb = _as_rgb_float(palette, "palette")
            table = np.zeros((MAX_MATERIALS, 3), dtype=np.float32)
            table[: min(len(rgb), MAX_MATERIALS)] = rgb[:MAX_MATERIALS]
            self._palette.update(table).use(_UNITS["palette"])
        low, high = (0.0, 0.0, 0.0), (1.0, 1.0, 1.0)
        if mode in ("position", "depth"):
            if value_range is None:
                raise ValueError(f"showing {buffer} needs its value range")
            lo, hi = value_range
            low = tuple(float(v) for v in np.broadcast_to(np.asarray(lo, dtype=float), 3))
            high = tuple(float(v) for v in np.broadcast_to(np.asarray(hi, dtype=float), 3))
        _UNIFORMS.write(program, {
            **_UNITS,  # two sampler types must never share a unit, even when one is unused
            "has_mask": has_mask,
            "target": tuple(int(v) for v in rect),
            "buffer_size": tuple(int(v) for v in buffer_size),
            "range_low": low,
            "range_high": high,
            "background": tuple(float(v) for v in background),
            "constant_value": float(constant if constant is not None else 0.0),
        })
        self.ctx.viewport = tuple(int(v) for v in rect)
        self.programs.screen_vertex_array(program).render(moderngl.TRIANGLES, vertices=3)

    def draw_picture(self, framebuffer: moderngl.Framebuffer, rgb: np.ndarray,
                     rect: tuple[int, int, int, int], clear=DEFAULT_CLEAR) -> None:
        """Draw an (H, W, 3) uint8 picture made on the CPU (an error map), top row first,
        into ``rect`` as ``draw`` draws a buffer."""
        rgb = np.asarray(rgb, dtype=np.uint8)
        h, w = rgb.shape[:2]
        if self._picture is None or self._picture.size != (w, h):
            if self._picture is not None:
                self._picture.release()
            self._picture = self.ctx.texture((w, h), 3, dtype="f1", alignment=1)
            self._picture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._picture.write(np.ascontiguousarray(rgb[::-1]).tobytes())  # bottom row first
        self.draw(framebuffer, "picture", {"picture": self._picture}, (w, h), rect, clear=clear)

    def release(self) -> None:
        """Free the colour tables and the picture (the programs belong to the cache)."""
        self._color_table.release()
        self._palette.release()
        if self._picture is not None:
            self._picture.release()
            self._picture = None
