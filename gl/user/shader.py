"""The user's own SSAO fragment shader, run on a g-buffer the project made: a student's
``ssao.fp`` (the assignment's contract) or an engine's pass (the engine contract).

The contract is recognised from what the text declares:

- **assignment** (no ``#version``, or 110/120; writes ``gl_FragColor``): the CS5625
  framework's inputs, as its driver set them (``../shared/pa4/README.md``): rectangle
  textures ``DiffuseBuffer`` (rgb diffuse, a = the encoded normal's x) and
  ``PositionBuffer`` (xyz eye-space position, background 0, a = the encoded normal's y),
  read at ``gl_FragCoord.xy`` with interpolation off; ``MAX_RAYS`` from the shader's own
  define; ``NumRays``, ``SampleRays[MAX_RAYS]``, ``SampleRadius``, ``ProjectionMatrix``,
  ``ScreenSize``. Output: ``gl_FragColor``, grey, white = open.
- **engine** (``#version 330`` or later, an ``out`` colour): the inputs of ENGINE_INPUTS,
  by name; the shader declares the subset it reads.

The text compiles as written: Mesa's core-profile context takes GLSL 1.10 unchanged
(FACTS.md). What the project puts around it (its rectangle-texture reads, its version
line) is followed by a ``#line`` so that the compiler's line numbers are the file's, and
errors are quoted with the file's name. A uniform the contract does not know is named once
(it stays zero).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import moderngl
import numpy as np

from ..capture import Capture
from ..conventions import encode_normals as encoded_normals

ASSIGNMENT = "assignment"
ENGINE = "engine"

# The assignment's inputs, by name (its ssao.fp's declarations)
ASSIGNMENT_INPUTS = {
    "DiffuseBuffer": "rgb: diffuse colour; a: the encoded normal's first component",
    "PositionBuffer": "xyz: eye-space position (background 0); a: the encoded normal's "
                      "second component",
    "NumRays": "how many of SampleRays to use",
    "SampleRays": "the rays, unit vectors on the +z hemisphere (z: along the normal)",
    "SampleRadius": "the sample radius, eye-space units",
    "ProjectionMatrix": "eye space to clip space",
    "ScreenSize": "the frame's width and height in pixels",
}

# The engine contract's inputs, by name: what an engine's SSAO pass usually reads
ENGINE_INPUTS = {
    "ViewDepth": "sampler2D, r: view-space depth, positive (-z), background 0",
    "NDCDepth": "sampler2D, r: the window depth in [0, 1] (the depth buffer), background 1",
    "EyePosition": "sampler2D, xyz: eye-space position (z < 0 in front), background 0",
    "ViewNormal": "sampler2D, xyz: unit eye-space normal (z towards the viewer), background 0",
    "Projection": "mat4: eye space to clip space",
    "InverseProjection": "mat4: clip space to eye space",
    "ScreenSize": "vec2: the frame's width and height in pixels",
    "Radius": "float: the sample radius, eye-space units",
    "Rays": "vec3[N]: the rays, unit vectors on the +z hemisphere",
    "RayCount": "int: how many of Rays to use",
    "FrameIndex": "int: the frame's number (0 for a still frame)",
    "NoiseTexture": "sampler2D: a 4x4 tile of random unit rotation vectors (xy), repeated",
}

# the rectangle-texture reads, as 2D textures read at the same texel: the project's
# g-buffers are 2D textures, and a normalised coordinate of the texel's own stays in it
RECT_SCALE = "SSAOInspector_RectScale"
_ASSIGNMENT_PRELUDE = (
    f"uniform vec2 {RECT_SCALE};\n"
    f"#define sampler2DRect sampler2D\n"
    f"#define texture2DRect(s, p) texture2D(s, (p) * {RECT_SCALE})\n"
)
CORNER = "SSAOInspector_corner"
_VERSION = re.compile(r"^[ \t]*#[ \t]*version[ \t]+(\d+)[^\n]*", re.MULTILINE)
_DEFINE = re.compile(r"^[ \t]*#[ \t]*define[ \t]+(\w+)[ \t]+([^\n]*)", re.MULTILINE)
_UNIFORM = re.compile(r"\buniform\s+(?:(?:lowp|mediump|highp)\s+)?(\w+)\s+([^;]+);")
_COMPILER_LINE = re.compile(r"(?m)^\s*\d+:(\d+)\((\d+)\):\s*(error|warning):\s*(.*)$")
_FIRST_BLOCK_COMMENT = re.compile(r"/\*.*?\*/", re.DOTALL)


class UserShaderError(ValueError):
    """The user's shader cannot be read, recognised or built: one line (compile errors: one
    line each, the file's name and line numbers)."""


def _strip_comments(text: str) -> str:
    """The text without comments, line breaks kept (so positions keep their lines)."""
    text = _FIRST_BLOCK_COMMENT.sub(lambda m: "\n" * m.group(0).count("\n"), text)
    return re.sub(r"//[^\n]*", "", text)


@dataclass(frozen=True)
class Uniform:
    type: str
    name: str
    size: str | None  # the array size as written ("MAX_RAYS", "64"), None: not an array


@dataclass
class UserShader:
    """A fragment shader of the user's, read and recognised (not yet built)."""

    path: Path
    source: str
    contract: str
    version: int | None  # the #version line's number, None: none (GLSL 1.10)
    uniforms: tuple[Uniform, ...]
    defines: dict[str, str] = field(default_factory=dict)

    @property
    def name(self) -> str:
        """The technique's name: the file's name without its suffix."""
        return self.path.stem

    @property
    def max_rays(self) -> int | None:
        """The shader's own MAX_RAYS define (the assignment's) or the size of its ray
        array; None where neither is a number."""
        array = next((u for u in self.uniforms
                      if u.name in ("SampleRays", "Rays") and u.size), None)
        for text in (self.defines.get("MAX_RAYS"), array.size if array else None):
            text = self.defines.get(text, text) if text else text
            if text and text.strip().isdigit():
                return int(text.strip())
        return None

    @property
    def known_inputs(self) -> dict[str, str]:
        return ASSIGNMENT_INPUTS if self.contract == ASSIGNMENT else ENGINE_INPUTS

    @property
    def unknown_uniforms(self) -> tuple[str, ...]:
        """The uniforms it declares that its contract does not set (they stay zero)."""
        return tuple(u.name for u in self.uniforms if u.name not in self.known_inputs)

    def notes(self) -> list[str]:
        """What the user should know before reading its output: one line each."""
        out = []
        if self.unknown_uniforms:
            names = self.unknown_uniforms
            out.append(f"{self.path.name}: the {self.contract} contract does not set "
                       f"{', '.join(names)}: {'it stays' if len(names) == 1 else 'they stay'}"
                       " zero "
                       f"(the inputs it sets: {', '.join(self.known_inputs)})")
        return out


def read_user_shader(path: Path | str) -> UserShader:
    """The shader at ``path``, its contract recognised; UserShaderError (one line) for a
    file that is not a fragment shader of either contract."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise UserShaderError(f"{path}: cannot read it ({exc.strerror or exc})") from None
    if b"\0" in raw:
        raise UserShaderError(f"{path}: not a GLSL fragment shader (a binary file)")
    # a comment in another encoding than UTF-8 (Latin-1, say) is kept as it is
    source = raw.decode("utf-8", errors="replace") if _is_utf8(raw) else raw.decode("latin-1")
    code = _strip_comments(source)
    if not re.search(r"\bvoid\s+main\s*\(", code):
        raise UserShaderError(f"{path}: not a GLSL fragment shader (no main function)")
    if re.search(r"\bgl_Position\b", code):
        raise UserShaderError(f"{path}: a vertex shader (it writes gl_Position); give the "
                              "SSAO pass's fragment shader")
    match = _VERSION.search(code)
    version = int(match.group(1)) if match else None
    uniforms = tuple(_uniforms(code))
    defines = {m.group(1): m.group(2).strip() for m in _DEFINE.finditer(code)}
    writes_frag_color = re.search(r"\bgl_Frag(Color|Data)\b", code) is not None
    declares_out = re.search(r"(?m)^\s*(layout\s*\([^)]*\)\s*)?out\s+(\w+)\s+\w+", code)
    if (version is None or version < 130) and writes_frag_color:
        contract = ASSIGNMENT
    elif version is not None and version >= 330 and declares_out:
        contract = ENGINE
    else:
        said = f"#version {version}" if version is not None else "no #version (GLSL 1.10)"
        raise UserShaderError(
            f"{path}: declares neither contract's output ({said}; the assignment's writes "
            "gl_FragColor with no #version or 110/120, an engine's declares an out colour "
            "with #version 330 or later)")
    return UserShader(path, source, contract, version, uniforms, defines)


def _is_utf8(raw: bytes) -> bool:
    try:
        raw.decode("utf-8")
    except UnicodeDecodeError:
        return False
    return True


def declared_uniforms(source: str) -> tuple[Uniform, ...]:
    """The uniforms a GLSL text declares (comments left out), in order."""
    return tuple(_uniforms(_strip_comments(source)))


def _uniforms(code: str):
    for match in _UNIFORM.finditer(code):
        kind = match.group(1)
        for item in match.group(2).split(","):
            m = re.match(r"\s*(\w+)\s*(?:\[\s*([^\]]*)\s*\])?", item)
            if m:
                yield Uniform(kind, m.group(1), m.group(2).strip() if m.group(2) else None)


# --- building ---------------------------------------------------------------------------
def _split_version(shader: UserShader) -> tuple[str, str, int]:
    """(the version line or '', the text after it, the file's line the text starts on)."""
    match = _VERSION.search(shader.source)
    if match is None:
        return "", shader.source, 1
    head = shader.source[:match.end()]
    return head, shader.source[match.end():], head.count("\n") + 1


def fragment_text(shader: UserShader) -> str:
    """The text the project compiles: the user's, with what the driver needs before it and
    a #line so that the compiler counts the file's own lines."""
    head, body, line = _split_version(shader)
    prelude = _ASSIGNMENT_PRELUDE if shader.contract == ASSIGNMENT else ""
    # before GLSL 3.30, #line N numbers the line of the directive itself (Mesa, GLSL 1.10)
    numbered = line - 1 if (shader.version or 110) < 330 else line
    if head:
        return f"{head}\n{prelude}#line {numbered}\n{body}"
    return f"{prelude}#line {numbered}\n{body}"


def vertex_text(shader: UserShader) -> str:
    """The project's vertex stage, a full-screen triangle, in the shader's GLSL version."""
    if shader.contract == ASSIGNMENT:
        version = f"#version {shader.version}\n" if shader.version else ""
        return (f"{version}attribute vec2 {CORNER};\n"
                f"void main() {{ gl_Position = vec4({CORNER}, 0.0, 1.0); }}\n")
    return (f"#version {shader.version}\nin vec2 {CORNER};\n"
            f"void main() {{ gl_Position = vec4({CORNER}, 0.0, 1.0); }}\n")


def compile_errors(shader: UserShader, message: str) -> list[str]:
    """The compiler's message as lines ``FILE:LINE:COL: error: ...`` (the file's lines)."""
    out = []
    for m in _COMPILER_LINE.finditer(message):
        out.append(f"{shader.path.name}:{m.group(1)}:{m.group(2)}: {m.group(3)}: "
                   f"{m.group(4).strip()}")
    if not out:
        text = " ".join(line.strip() for line in message.splitlines() if line.strip()
                        and not set(line.strip()) <= {"="})
        out.append(f"{shader.path.name}: {text}")
    return out


def build(ctx: moderngl.Context, shader: UserShader) -> moderngl.Program:
    """The shader with the project's vertex stage, linked; UserShaderError whose lines are
    the compiler's, with the file's name and line numbers."""
    try:
        return ctx.program(vertex_shader=vertex_text(shader),
                           fragment_shader=fragment_text(shader))
    except moderngl.Error as exc:
        raise UserShaderError("\n".join(compile_errors(shader, str(exc)))) from None


# --- the inputs -------------------------------------------------------------------------
def encode_normals(normal: np.ndarray) -> np.ndarray:
    """The framework's two-value encoding of unit eye-space normals (H, W, 2):
    e = normalize(n.xy) sqrt(0.5 n.z + 0.5). Along +-z exactly it has no value
    (normalize of a zero vector): there the limit e = (sqrt(0.5 n.z + 0.5), 0) is written,
    which decodes to n along +z (and to (0, 0), undecodable, along -z)."""
    return encoded_normals(normal, "spheremap").astype(np.float32)  # gl/conventions.py


AXIS_NORMALS_NOTE = ("normals along ±z exactly (which the framework's encoding cannot hold) "
                     "are written as its limit e = (sqrt(0.5 n.z + 0.5), 0)")


def assignment_buffers(capture: Capture) -> dict[str, np.ndarray]:
    """DiffuseBuffer and PositionBuffer (H, W, 4), top row first, as the framework wrote
    them (background: 0 everywhere)."""
    covered = capture.position[..., 2] != 0
    e = np.where(covered[..., None], encode_normals(capture.normal), 0.0)
    diffuse = capture.diffuse if capture.diffuse is not None \
        else np.full_like(capture.position, 0.8)
    diffuse = np.where(covered[..., None], diffuse, 0.0)
    return {
        "DiffuseBuffer": np.concatenate([diffuse, e[..., :1]], axis=-1).astype(np.float32),
        "PositionBuffer": np.concatenate([np.where(covered[..., None], capture.position, 0.0),
                                          e[..., 1:]], axis=-1).astype(np.float32),
    }


def engine_buffers(capture: Capture) -> dict[str, np.ndarray]:
    """The engine contract's textures (H, W, C), top row first."""
    covered = capture.position[..., 2] != 0
    normal = np.where(covered[..., None], capture.normal, 0.0)
    return {
        "ViewDepth": np.where(covered, -capture.position[..., 2], 0.0)[..., None],
        "NDCDepth": np.clip(capture.window_depth(), 0.0, 1.0)[..., None],
        "EyePosition": np.where(covered[..., None], capture.position, 0.0),
        "ViewNormal": normal,
    }


def noise_tile(seed: int = 0) -> np.ndarray:
    """The engine contract's NoiseTexture: 4x4 random unit vectors in the xy plane."""
    angle = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, (4, 4))
    return np.stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)], axis=-1)


# --- the contract's uniforms, and the drawing, for a capture or the pipeline -------------
def ray_slots(program: moderngl.Program, contract: str) -> int | None:
    """How many rays the shader's ray array holds (None: it declares none it uses)."""
    name = "SampleRays" if contract == ASSIGNMENT else "Rays"
    return max(program[name].array_length, 1) if name in program else None


def contract_uniforms(contract: str, size: tuple[int, int], rays, radius: float, projection,
                      slots: int | None = None, frame_index: int = 0) -> dict[str, object]:
    """The uniforms ``contract`` sets, by name, for a frame of ``size``: the rays (at most
    ``slots``, what the shader's array holds) and their count, the radius, the projection
    (and its inverse), the screen size."""
    w, h = size
    rays = np.ascontiguousarray(rays, dtype=np.float32).reshape(-1, 3)
    if slots is not None and len(rays) > slots:  # its array holds no more (a note said so)
        rays = rays[:slots]
    projection = np.asarray(projection, np.float64)
    if contract == ASSIGNMENT:
        return {"NumRays": len(rays), "SampleRays": rays, "SampleRadius": float(radius),
                "ProjectionMatrix": projection, "ScreenSize": (float(w), float(h)),
                RECT_SCALE: (1.0 / w, 1.0 / h)}
    return {"RayCount": len(rays), "Rays": rays, "Radius": float(radius),
            "Projection": projection, "InverseProjection": np.linalg.inv(projection),
            "ScreenSize": (float(w), float(h)), "FrameIndex": int(frame_index)}


def write_uniforms(program: moderngl.Program, values: dict[str, object]) -> None:
    """``values`` into the uniforms ``program`` uses (the others: declared and unused, or not
    declared, which the notes named): a 4x4 matrix column by column, an (N, 3) array into
    the shader's array (zero beyond N), the rest as they are."""
    for name, value in values.items():
        if name not in program:
            continue
        uniform = program[name]
        if isinstance(value, np.ndarray) and value.shape == (4, 4):
            uniform.write(np.asarray(value, np.float32).T.tobytes())  # GLSL's column order
        elif isinstance(value, np.ndarray):
            slots = max(uniform.array_length, 1)
            data = np.zeros((slots, 3), dtype=np.float32)
            data[:min(slots, len(value))] = value[:slots]
            uniform.write(data.tobytes())
        else:
            uniform.value = value


def corner_vertex_array(ctx: moderngl.Context, program: moderngl.Program):
    """(buffer, vertex array) of the full-screen triangle the project's vertex stage reads."""
    corners = np.array([-1.0, -1.0, 3.0, -1.0, -1.0, 3.0], dtype=np.float32)
    vbo = ctx.buffer(corners.tobytes())
    vao = ctx.vertex_array(program, [(vbo, "2f", CORNER)]) if CORNER in program \
        else ctx.vertex_array(program, [])
    return vbo, vao


# --- running ----------------------------------------------------------------------------
@dataclass
class UserRun:
    """The user's shader built once in ``ctx``, run on any capture."""

    ctx: moderngl.Context
    shader: UserShader
    program: moderngl.Program = field(init=False)

    def __post_init__(self) -> None:
        self.program = build(self.ctx, self.shader)
        self._fbo: moderngl.Framebuffer | None = None
        self._vbo, self._vao = corner_vertex_array(self.ctx, self.program)

    def _target(self, size) -> moderngl.Framebuffer:
        """The RGBA32F framebuffer the shader draws into, kept while the size is the same."""
        if self._fbo is None or self._fbo.size != tuple(size):
            self._release_target()
            self._fbo = self.ctx.framebuffer(
                color_attachments=[self.ctx.texture(tuple(size), 4, dtype="f4")])
        return self._fbo

    def _release_target(self) -> None:
        if self._fbo is not None:
            # moderngl re-binds the last framebuffer used when it makes a new one: were it
            # this deleted one, GL would raise INVALID_OPERATION (gl/passes/base.py)
            self.ctx.detect_framebuffer(0).use()
            self._fbo.color_attachments[0].release()
            self._fbo.release()
            self._fbo = None

    def release(self) -> None:
        self._release_target()
        self._vao.release()
        self._vbo.release()
        self.program.release()

    def run(self, capture: Capture, rays: np.ndarray, radius: float,
            scissor: tuple[int, int, int, int] | None = None,
            frame_index: int = 0, extra: dict | None = None) -> np.ndarray:
        """The visibility (H, W) the shader writes (its output's first channel), top row
        first. ``scissor`` (x, y, w, h) from the top-left: only those pixels are drawn
        (the rest read 1). ``extra``: uniforms of the shader's own, by name."""
        width, height = capture.size
        contract = self.shader.contract
        values = contract_uniforms(contract, capture.size, rays, radius, capture.projection,
                                   ray_slots(self.program, contract), frame_index)
        arrays = assignment_buffers(capture) if contract == ASSIGNMENT \
            else engine_buffers(capture)
        textures = []
        try:
            for name, array in arrays.items():
                if name in self.program:
                    values[name] = len(textures)  # the sampler's unit
                    textures.append(self._texture(array, (width, height)))
                    textures[-1].use(values[name])
            if "NoiseTexture" in self.program:
                values["NoiseTexture"] = len(textures)
                textures.append(self._texture(noise_tile(), (4, 4), repeat=True))
                textures[-1].use(values["NoiseTexture"])
            write_uniforms(self.program, {**values, **(extra or {})})
            fbo = self._target((width, height))
            fbo.use()
            fbo.clear(1.0, 1.0, 1.0, 1.0)
            if scissor is not None:
                x, y, w, h = scissor
                fbo.scissor = (x, height - (y + h), w, h)
            self._vao.render(moderngl.TRIANGLES, vertices=3)
            fbo.scissor = None
            out = np.frombuffer(fbo.read(components=4, dtype="f4"), dtype=np.float32)
        finally:
            for texture in textures:
                texture.release()
        return out.reshape(height, width, 4)[::-1, :, 0].copy()

    def _texture(self, array: np.ndarray, size, repeat: bool = False) -> moderngl.Texture:
        array = np.asarray(array, dtype=np.float32)
        components = array.shape[-1]
        texture = self.ctx.texture(size, components,
                                   np.ascontiguousarray(array[::-1]).tobytes(), dtype="f4")
        texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        texture.repeat_x = texture.repeat_y = repeat
        return texture
