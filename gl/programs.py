"""Shader programs from shaders/: one file per pass (a technique's in shaders/<name>/),
stages selected by defines, and the one cache every program of a pipeline comes from.

Each file starts with ``#version`` and holds ``#if defined VERTEX_SHADER ... #elif defined
FRAGMENT_SHADER ... #endif``. Constants (MAX_RAYS, ...) come in as defines, so they are
defined once, in Python. ``#include "file.glsl"`` is resolved recursively, beside the
including file, else from shaders/. Every piece
gets a ``#line`` directive with its own source-string number, so a compiler message
``K:N(..)`` is turned back into ``file.glsl:N``.

A program is named by its file and its defines (a variant: one per ray count, per light
count, ...). ``ProgramCache`` builds each variant on first use, keeps the most recent ones
of each file, checks them against the uniforms their pass declares (``UniformDeclaration``)
and rebuilds them all when the files change.
"""

from __future__ import annotations

import re
from collections import OrderedDict
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import moderngl
import numpy as np

from .resources import shader_dir

STAGES = {"vertex_shader": "VERTEX_SHADER", "fragment_shader": "FRAGMENT_SHADER"}
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
_CONDITIONAL = re.compile(r"^\s*#\s*(if|ifdef|ifndef|elif|else|endif)\b")
_MAX_INCLUDE_DEPTH = 8
# Mesa writes "K:N(C): error: ..." and NVIDIA "K(N) : error ...": source string K, line N
_MESSAGE_LOCATION = re.compile(r"\b(\d+):(\d+)\((\d+)\)")
_NVIDIA_LOCATION = re.compile(r"^(\d+)\((\d+)\) ?:", re.M)


class ShaderError(RuntimeError):
    """A shader that does not compile or link; ``log`` is the compiler's log with file
    names and line numbers of the files in shaders/."""

    def __init__(self, name: str, log: str):
        super().__init__(f"shader {name} failed to build:\n{log}")
        self.name = name
        self.log = log

    def error_lines(self) -> list[str]:
        """The log's errors, one line each, naming the file and line where the log does
        (what a terminal should show); the whole log's first line if none says "error"."""
        lines = [line.strip() for line in self.log.splitlines()
                 if "error" in line.lower() and line.strip() != "GLSL Compiler failed"]
        return lines or [self.log.strip().splitlines()[0] if self.log.strip() else self.name]


def _included(path: Path, name: str) -> Path:
    """The file ``#include "name"`` in ``path`` names: beside it, else from shaders/ (a
    technique's shader in shaders/<name>/ includes what every pass shares, and its
    family's files as "slices/slice_march.glsl")."""
    beside = path.parent / name
    return beside if beside.is_file() else shader_dir() / name


def _expand(path: Path, files: list[Path], depth: int = 0) -> list[str]:
    if depth > _MAX_INCLUDE_DEPTH:
        raise ShaderError(path.name, f"{path.name}: #include nested too deep")
    index = len(files)
    files.append(path)
    lines = path.read_text(encoding="utf-8").splitlines()
    out = []
    for number, line in enumerate(lines, start=1):
        match = _INCLUDE.match(line)
        if match:
            out += _expand(_included(path, match.group(1)), files, depth + 1)
            out.append(f"#line {number + 1} {index}")
        elif number == 1 and depth == 0:
            continue  # the #version line is emitted once, first
        else:
            out.append(line)
            if _CONDITIONAL.match(line):
                # a #line inside a branch not compiled (after an #include in the other
                # stage's branch) is skipped; set the count again where each branch starts
                out.append(f"#line {number + 1} {index}")
    return [f"#line {1 if depth else 2} {index}", *out]


def shader_source(name: str, stage: str, defines: dict[str, object]) -> tuple[str, list[Path]]:
    """Preprocessed source of one stage and the files it was made of (by string number)."""
    path = shader_dir() / name
    first = path.read_text(encoding="utf-8").splitlines()[:1]
    if not first or not first[0].startswith("#version"):
        raise ShaderError(name, f"{name}:1: the first line must be #version")
    files: list[Path] = []
    body = _expand(path, files)
    header = [first[0], f"#define {STAGES[stage]}"]
    header += [f"#define {key} {value}" for key, value in defines.items()]
    return "\n".join(header + body) + "\n", files


def _translate_log(log: str, files: list[Path]) -> str:
    def name(index: int) -> str:
        return files[index].name if index < len(files) else f"string {index}"

    log = _MESSAGE_LOCATION.sub(
        lambda m: f"{name(int(m.group(1)))}:{m.group(2)}({m.group(3)})", log)
    return _NVIDIA_LOCATION.sub(lambda m: f"{name(int(m.group(1)))}:{m.group(2)}:", log)


def build_program(
    ctx: moderngl.Context, name: str, defines: dict[str, object] | None = None
) -> moderngl.Program:
    """Compile and link shaders/<name> for every stage it defines."""
    defines = defines or {}
    text = (shader_dir() / name).read_text(encoding="utf-8")
    sources, files = {}, []
    for stage, macro in STAGES.items():
        if f"defined {macro}" in text:
            sources[stage], files = shader_source(name, stage, defines)
    try:
        return ctx.program(**sources)
    except moderngl.Error as exc:
        raise ShaderError(name, _translate_log(str(exc), files)) from None


_UNIFORM = re.compile(r"^\s*uniform\s+(?:(?:lowp|mediump|highp)\s+)?\w+\s+([^;]+);", re.M)


def declared_uniforms(name: str) -> set[str]:
    """The uniform names the file ``shaders/<name>`` (with its includes) declares, in any
    branch of its preprocessor conditionals."""
    source, _ = shader_source(name, "fragment_shader", {})
    vertex, _ = shader_source(name, "vertex_shader", {})
    names = set()
    for text in _UNIFORM.findall(source + "\n" + vertex):
        for part in text.split(","):
            names.add(part.split("[")[0].strip())
    return names


class UniformError(KeyError):
    """A pass set a uniform it does not declare (a typo on the Python side)."""


@dataclass(frozen=True)
class UniformDeclaration:
    """The uniforms a pass sets, by name. A program is checked against them when it is
    built: the shader file must declare every one (else a typo on either side would set
    nothing, silently), and the pass must declare every uniform the program uses (else
    one would never be set). A declared uniform the compiler removed from a variant (only
    an undefined branch reads it) is skipped when set: it is known to be in the file."""

    pass_name: str
    names: frozenset[str] = frozenset()

    def check(self, shader: str, program: moderngl.Program) -> None:
        """Raise ShaderError unless the file declares every uniform the pass sets and the
        pass declares every uniform the program uses."""
        problems = []
        for name in sorted(self.names - declared_uniforms(shader)):
            problems.append(f"the {self.pass_name} pass sets uniform '{name}', which "
                            f"{shader} does not declare")
        active = {n for n in program if isinstance(program[n], moderngl.Uniform)}
        for name in sorted(active - self.names):
            problems.append(f"{shader} uses uniform '{name}', which the {self.pass_name} "
                            "pass does not declare (and so never sets)")
        if problems:
            raise ShaderError(shader, "\n".join(f"{shader}: {p}" for p in problems))

    def write(self, program: moderngl.Program, values: Mapping[str, object]) -> None:
        """Set uniforms; an undeclared name raises UniformError, a declared one the
        compiler removed is skipped. Arrays are written from numpy (only the elements the
        compiler kept: a loop with a defined bound may shorten an array)."""
        for name, value in values.items():
            if name not in self.names:
                raise UniformError(f"the {self.pass_name} pass sets uniform '{name}', which "
                                   "it does not declare")
            if name not in program:
                continue  # declared in the file (checked), compiled away in this variant
            uniform = program[name]
            if isinstance(value, np.ndarray):
                if value.ndim == 2 and value.shape[1] == uniform.dimension:
                    # as many elements as the program has: a loop with a defined bound may
                    # have shortened the array; one sized for every count is padded
                    rows = uniform.array_length
                    value = np.concatenate([value[:rows], np.zeros(
                        (max(0, rows - len(value)), value.shape[1]), value.dtype)])
                uniform.write(np.ascontiguousarray(value).tobytes())
            else:
                uniform.value = value


def _key(shader: str, defines: Mapping[str, object]) -> tuple:
    return (shader, tuple(sorted(defines.items())))


class ProgramCache:
    """Every program of one pipeline, by shader file and defines.

    A variant is built on first use (its ``UniformDeclaration`` checked) and kept while it
    is among the ``capacity`` most recently used variants of its file; each program's empty
    vertex array (for the screen passes' one triangle) is made with it. Callbacks in
    ``on_release`` hear of every program about to be released (a scene's vertex arrays are
    bound to programs). ``base_defines`` reach every program, ``constants(shader, ...)``
    every program of one file (a technique's maximum counts).
    """

    capacity = 8

    def __init__(self, ctx: moderngl.Context, base_defines: Mapping[str, object]):
        self.ctx = ctx
        self.base_defines = dict(base_defines)
        self._constants: dict[str, dict[str, object]] = {}
        self._programs: dict[str, OrderedDict[tuple, moderngl.Program]] = {}
        self._declarations: dict[tuple, UniformDeclaration | None] = {}
        self._screen_arrays: dict[int, moderngl.VertexArray] = {}
        # Variants that have drawn: llvmpipe compiles a program's machine code at its first
        # draw, not when it is linked, so only these draw at full speed from the start.
        self._drawn: set[tuple] = set()
        self.on_release: list[Callable[[moderngl.Program], None]] = []

    def constants(self, shader: str, constants: Mapping[str, object]) -> None:
        """Defines every variant of ``shader`` gets (a pass's constants, defined once in
        Python)."""
        self._constants.setdefault(shader, {}).update(constants)

    def get(self, shader: str, defines: Mapping[str, object] | None = None,
            uniforms: UniformDeclaration | None = None) -> moderngl.Program:
        defines = self._full_defines(shader, defines)
        key = _key(shader, defines)
        variants = self._programs.setdefault(shader, OrderedDict())
        if key in variants:
            variants.move_to_end(key)
            return variants[key]
        program = self._build(shader, defines, uniforms)
        variants[key] = program
        self._declarations[key] = uniforms
        while len(variants) > self.capacity:
            old_key, old = variants.popitem(last=False)
            self._declarations.pop(old_key, None)
            self._drawn.discard(old_key)
            self._release(old)
        return program

    def cached(self, shader: str, defines: Mapping[str, object] | None = None) -> bool:
        """Whether that variant is built (``get`` would not compile it)."""
        return self._full_key(shader, defines) in self._programs.get(shader, {})

    def drawn(self, shader: str, defines: Mapping[str, object] | None = None) -> bool:
        """Whether that variant is built and has drawn (its first draw, which compiles its
        machine code on llvmpipe, is behind it)."""
        return self._full_key(shader, defines) in self._drawn

    def mark_drawn(self, shader: str, defines: Mapping[str, object] | None = None) -> None:
        key = self._full_key(shader, defines)
        if key in self._programs.get(shader, {}):
            self._drawn.add(key)

    def _full_defines(self, shader: str, defines: Mapping[str, object] | None) -> dict:
        return {**self.base_defines, **self._constants.get(shader, {}), **(defines or {})}

    def _full_key(self, shader: str, defines: Mapping[str, object] | None) -> tuple:
        return _key(shader, self._full_defines(shader, defines))

    def screen_vertex_array(self, program: moderngl.Program) -> moderngl.VertexArray:
        """The program's vertex array with no buffers (a screen pass draws 3 vertices)."""
        vao = self._screen_arrays.get(id(program))
        if vao is None:
            vao = self._screen_arrays[id(program)] = self.ctx.vertex_array(program, [])
        return vao

    def _build(self, shader: str, defines: Mapping[str, object],
               uniforms: UniformDeclaration | None) -> moderngl.Program:
        program = build_program(self.ctx, shader, defines)
        if uniforms is not None:
            try:
                uniforms.check(shader, program)
            except ShaderError:
                program.release()
                raise
        return program

    def reload(self) -> dict[str, str]:
        """Rebuild every cached variant from the files on disk. A file whose variants do
        not all build keeps its old ones; returns {shader file: log} of those."""
        failed = {}
        for shader, variants in self._programs.items():
            built: OrderedDict[tuple, moderngl.Program] = OrderedDict()
            try:
                for key in variants:
                    built[key] = self._build(shader, dict(key[1]), self._declarations.get(key))
            except BaseException as exc:  # a file half written by an editor: OSError
                for program in built.values():
                    program.release()
                if not isinstance(exc, ShaderError):
                    raise
                failed[shader] = exc.log
                continue
            for key, old in variants.items():
                self._drawn.discard(key)
                self._release(old)
            self._programs[shader] = built
        return failed

    def _release(self, program: moderngl.Program) -> None:
        for callback in self.on_release:
            callback(program)
        vao = self._screen_arrays.pop(id(program), None)
        if vao is not None:
            vao.release()
        program.release()

    def release(self) -> None:
        for variants in self._programs.values():
            for program in variants.values():
                self._release(program)
        self._programs.clear()
        self._declarations.clear()
        self._drawn.clear()
