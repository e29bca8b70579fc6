"""Shader programs from shaders/*.glsl: one file per pass, stages selected by defines.

Each file starts with ``#version`` and holds ``#if defined VERTEX_SHADER ... #elif defined
FRAGMENT_SHADER ... #endif``. Constants (MAX_RAYS, ...) come in as defines, so they are
defined once, in Python. ``#include "file.glsl"`` is resolved recursively. Every piece
gets a ``#line`` directive with its own source-string number, so a compiler message
``K:N(..)`` is turned back into ``file.glsl:N``.
"""

from __future__ import annotations

import re
from pathlib import Path

import moderngl

from .resources import shader_dir

STAGES = {"vertex_shader": "VERTEX_SHADER", "fragment_shader": "FRAGMENT_SHADER"}
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
_CONDITIONAL = re.compile(r"^\s*#\s*(if|ifdef|ifndef|elif|else|endif)\b")
_MAX_INCLUDE_DEPTH = 8
_MESSAGE_LOCATION = re.compile(r"\b(\d+):(\d+)\((\d+)\)")


class ShaderError(RuntimeError):
    """A shader that does not compile or link; ``log`` is the compiler's log with file
    names and line numbers of the files in shaders/."""

    def __init__(self, name: str, log: str):
        super().__init__(f"shader {name} failed to build:\n{log}")
        self.name = name
        self.log = log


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
            out += _expand(path.parent / match.group(1), files, depth + 1)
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
    def replace(match: re.Match) -> str:
        index, line = int(match.group(1)), int(match.group(2))
        name = files[index].name if index < len(files) else f"string {index}"
        return f"{name}:{line}({match.group(3)})"

    return _MESSAGE_LOCATION.sub(replace, log)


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
