"""Every buffer of the pipeline, declared once (``BUFFER_VIEWS``).

A declaration says which pass writes the buffer and its texture's format, how it is shown
(its display mapping: the viewport's presenter, gl/present.py, and the PNG pictures,
inspector/results/pictures.py, map it alike), its title and what it holds, whether
``render`` writes its PNG and the G-buffers dock pictures it, its key in ``render --npz``,
its number key in the window, and what it reads as where its pass does not run. The
passes' outputs (``outputs_of``), the presenter's mappings, the neutral values, the
pictures, the window's list of buffers and keys, the dock's views and render's files are
derived from these declarations: adding a g-buffer view is its declaration here and its
``out`` in the shader that writes it (a writer's colour outputs are its shader's
``layout(location = i)`` outputs, in the order declared here).
"""

from __future__ import annotations

from dataclasses import dataclass

# How a buffer is shown: as colour, one channel as gray, a unit normal remapped from
# [-1, 1], positions stretched per channel over their range, window depth stretched and
# through a colour map, material ids through a palette (shaders/present.glsl's modes, with
# "constant": a uniform gray for a buffer whose pass is inactive).
DISPLAYS = ("color", "gray", "normal", "position", "depth", "material")
NPZ_TYPES = ("float32", "int32")


@dataclass(frozen=True)
class BufferSpec:
    """A texture a pass writes: components and moderngl dtype ('f1', 'f4', 'i4'), or depth."""

    components: int = 4
    dtype: str = "f4"
    depth: bool = False


@dataclass(frozen=True)
class BufferView:
    """One buffer of the pipeline as every part of the inspector sees it.

    ``writer``: the pass that writes it (its ``name``). ``display``: one of DISPLAYS, None
    for a buffer only passes read. ``picture``: ``render`` writes its PNG and the G-buffers
    dock pictures it (both need ``display``). ``npz``: the numpy type ``render --npz``
    writes it as, None for a buffer it leaves out. ``key``: the window's key that shows it.
    ``neutral``: what it reads as where its pass does not run (SSAO off), None for a buffer
    that is always there when asked for."""

    name: str
    writer: str
    spec: BufferSpec
    about: str
    display: str | None = None
    picture: bool = False
    npz: str | None = None
    key: str | None = None
    neutral: float | None = None

    def __post_init__(self) -> None:
        if self.display is not None and self.display not in DISPLAYS:
            raise ValueError(f"buffer {self.name}: display {self.display!r} is not one of "
                             f"{', '.join(DISPLAYS)}")
        if self.picture and self.display is None:
            raise ValueError(f"buffer {self.name}: a picture needs a display mapping")
        if self.npz is not None and self.npz not in NPZ_TYPES:
            raise ValueError(f"buffer {self.name}: npz type {self.npz!r} is not one of "
                             f"{', '.join(NPZ_TYPES)}")


# In the order the window lists them (the G-buffers dock's views, the number keys).
BUFFER_VIEWS: tuple[BufferView, ...] = (
    BufferView("diffuse", "gbuffer", BufferSpec(4, "f1"), display="color", picture=True,
               npz="float32", key="1",
               about="the material's diffuse colour times its texture and vertex colour "
                     "(8 bits a channel)"),
    BufferView("position", "gbuffer", BufferSpec(4, "f4"), display="position", picture=True,
               npz="float32", key="2",
               about="the eye-space position (background 0), each channel stretched over "
                     "its range"),
    BufferView("normal", "gbuffer", BufferSpec(4, "f4"), display="normal", picture=True,
               npz="float32", key="3",
               about="the eye-space unit normal, remapped from [-1, 1] (w: the eye z again)"),
    BufferView("depth", "gbuffer", BufferSpec(1, "f4", depth=True), display="depth",
               picture=True, key="4",
               about="the window depth (affine in 1 / distance), stretched over the "
                     "surfaces' range"),
    BufferView("material", "gbuffer", BufferSpec(1, "i4"), display="material", picture=True,
               npz="int32", key="5", about="the material's id (0: the background)"),
    BufferView("view_z", "gbuffer", BufferSpec(1, "f4"),
               about="the eye-space z alone: what the AO passes' samples read"),
    BufferView("visibility", "ssao", BufferSpec(1, "f4"), display="gray", picture=True,
               npz="float32", key="6", neutral=1.0,
               about="the AO pass's visibility (1: open)"),
    BufferView("final", "final", BufferSpec(4, "f1"), display="color", picture=True,
               key="0", about="the shaded image"),
    BufferView("blurred_visibility", "blur", BufferSpec(1, "f4"), display="gray",
               neutral=1.0, about="the interleaved visibility after its blur"),
    BufferView("silhouette", "silhouette", BufferSpec(1, "f1"), display="gray",
               neutral=0.0, about="the silhouette effect's edges"),
    BufferView("framework_diffuse", "framework_layout", BufferSpec(4, "f4"),
               about="a user's shader in the assignment's contract reads it as "
                     "DiffuseBuffer: the diffuse colour, and the encoded normal's x"),
    BufferView("framework_position", "framework_layout", BufferSpec(4, "f4"),
               about="a user's shader in the assignment's contract reads it as "
                     "PositionBuffer: the eye-space position, and the encoded normal's y"),
    BufferView("view_depth", "engine_layout", BufferSpec(1, "f4"),
               about="a user's shader in the engine contract reads it as ViewDepth: the "
                     "view-space depth, positive (background 0)"),
    BufferView("fetch_floor", "fetch_floor", BufferSpec(1, "f4"),
               about="the bench's fetch baseline (the AO pass's reads alone)"),
)
VIEW_OF: dict[str, BufferView] = {v.name: v for v in BUFFER_VIEWS}

# Derived: the buffers shown at all, pictured (PNG, dock), written to npz, the keys.
SHOWN = tuple(v.name for v in BUFFER_VIEWS if v.display is not None)
PICTURED = tuple(v.name for v in BUFFER_VIEWS if v.picture)
NPZ_BUFFERS = {v.name: v.npz for v in BUFFER_VIEWS if v.npz is not None}
KEYS = {v.key: v.name for v in BUFFER_VIEWS if v.key is not None}
DISPLAY_OF = {v.name: v.display for v in BUFFER_VIEWS if v.display is not None}
NEUTRAL_VALUES = {v.name: v.neutral for v in BUFFER_VIEWS if v.neutral is not None}


def outputs_of(writer: str) -> dict[str, BufferSpec]:
    """The buffers a pass writes, in declaration order (its shader's output locations)."""
    outputs = {v.name: v.spec for v in BUFFER_VIEWS if v.writer == writer}
    if not outputs:
        raise KeyError(f"no buffer is declared with writer {writer!r}")
    return outputs


def _check() -> None:
    names = [v.name for v in BUFFER_VIEWS]
    twice = sorted({n for n in names if names.count(n) > 1})
    keys = [v.key for v in BUFFER_VIEWS if v.key is not None]
    if twice or len(set(keys)) != len(keys):
        raise ValueError(f"buffers declared twice: {twice}, or a key given twice: {keys}")


_check()
