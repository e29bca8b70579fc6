"""What every command's arguments share: one-line usage errors, parsers of sizes and lists,
and the SSAO flags, derived from the declarations (gl/settings.py's shared parameters, each
technique's own in gl/techniques/<name>/params.py, gathered by the registry gl/techniques).

A technique's parameter is one flag (``--slices``); techniques that declare a parameter
with the same flag share it, and the value is checked by the technique it is applied to.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
from pathlib import Path

import numpy as np

from gl.frame import FRAME_BYTES_PER_PIXEL, MAX_SIZE, frame_bytes
from gl.params import Parameter
from gl.ray_file import RAY_FILE_HELP, RayFileError, check_rays, read_rays
from gl.rays import MAX_RAYS
from gl.replay import ReplayFrame, frame_scene, is_frame, load_frame
from gl.scene.assets import MEMORY_VARIABLE, UP_AXES, SceneError, memory_limit
from gl.scene.loading import CAMERA_CHOICES, load_scene
from gl.scene.model import Scene
from gl.settings import SHARED, SHARED_PARAMETERS, SSAOSettings
from gl.techniques import (
    DEFAULT_TECHNIQUE,
    TECHNIQUES,
    Technique,
    as_assignment,
    technique,
    with_scene,
)
from gl.user.preflight import FRAME_LIMIT_S, preflight
from gl.user.shader import UserShaderError, read_user_shader
from gl.user.technique import register_user_shader

EXIT_BAD_INPUT = 2
PREFLIGHT_SIZE = (1280, 962)  # a window's frame: at most the framework's canvas


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not argparse's usage block
        raise UsageError(f"{self.prog}: {message}")


def parse_size(text: str) -> tuple[int, int]:
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"size must look like 640x480, got {text!r}")
    w, h = int(parts[0]), int(parts[1])
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise argparse.ArgumentTypeError(
            f"size must be between 1x1 and {MAX_SIZE}x{MAX_SIZE}, got {text}"
        )
    try:
        need, limit = frame_bytes((w, h)), memory_limit()
    except SceneError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if need > limit:
        raise argparse.ArgumentTypeError(
            f"a {w}x{h} frame needs about {need / 1e9:.2g} GB of memory (its buffers and "
            f"their read-back, {FRAME_BYTES_PER_PIXEL} bytes a pixel); the limit is "
            f"{limit / 1e9:.2g} GB (set {MEMORY_VARIABLE} to change it)")
    return w, h


def integer_argument(what: str, low: int = 1, high: int | None = None):
    """An argparse type: an integer from ``low`` to ``high``, named ``what`` in its error."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{what} must be an integer, got {text!r}") from None
        if n < low or (high is not None and n > high):
            bound = f"between {low} and {high}" if high is not None else f"at least {low}"
            raise argparse.ArgumentTypeError(f"{what} must be {bound}, got {n}")
        return n

    return parse


def parse_pixel(text: str, flag: str = "--select") -> tuple[int, int]:
    """A pixel given as COL,ROW (from the top-left); UsageError naming ``flag``."""
    parts = text.split(",")
    if len(parts) != 2 or not all(p.strip().lstrip("-").isdigit() for p in parts):
        raise UsageError(f"{flag} must look like 320,240, got {text!r}")
    return int(parts[0]), int(parts[1])


def parse_technique(text: str) -> str:
    try:
        return technique(text).name
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def parse_list(item):
    """An argparse type: a comma-separated list of ``item``s, duplicates dropped."""

    def parse(text: str) -> tuple:
        parts = [p.strip() for p in text.split(",")]
        if not parts or any(not p for p in parts):
            raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}")
        return tuple(dict.fromkeys(item(p) for p in parts))

    return parse


def parse_vector(text: str) -> tuple[float, float, float]:
    """'X,Y,Z' as three finite numbers."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"expected X,Y,Z (three numbers), got {text!r}")
    return values  # type: ignore[return-value]


def parse_camera(text: str) -> int | str:
    if text == "fit":
        return text
    try:
        index = int(text)
    except ValueError:
        index = -1
    if index < 0:
        raise argparse.ArgumentTypeError(f"expected {CAMERA_CHOICES}, got {text!r}")
    return index


def add_scene_argument(parser: argparse.ArgumentParser, default: str = "the built-in "
                       "default scene") -> None:
    parser.add_argument("scene", nargs="?", help=f"a scene file (.toml), a mesh file, or a "
                        f"frame of another renderer to replay (a frame TOML, or an .npz of "
                        f"render --npz); default: {default}")
    parser.add_argument("--accept-frame", action="store_true",
                        help="replay a frame whose depth and normals do not hold together as "
                        "declared (a wrong convention, said in one line) all the same")
    parser.add_argument("--up", choices=UP_AXES, default=None,
                        help="the up axis of the mesh files (z: Z-up CAD and STL exports; "
                        "default: the scene's own, y for a mesh file, as glTF specifies)")
    parser.add_argument("--ground", action=argparse.BooleanOptionalAction, default=None,
                        help="add a ground plane under the objects, or not (default: a "
                        "scene file's 'ground' key; under a mesh file unless it has its own "
                        "floor or camera)")
    parser.add_argument("--normal-maps", action=argparse.BooleanOptionalAction, default=True,
                        help="bend the normals by the files' normal maps (default: on; the "
                        "g-buffer, the techniques and the truth then use the bent normal)")
    parser.add_argument("--camera", type=parse_camera, default=None, metavar="N|fit",
                        help="a glTF file's camera N (from 0; default: its first), or 'fit' "
                        "to frame the whole file")
    parser.add_argument("--eye", type=parse_vector, default=None, metavar="X,Y,Z",
                        help="the camera's position, in the scene's coordinates (a mesh "
                        "file is fitted into a unit cube; the window's View > Copy camera "
                        "gives them)")
    parser.add_argument("--target", type=parse_vector, default=None, metavar="X,Y,Z",
                        help="the point the camera looks at")
    parser.add_argument("--fov", type=float, default=None, metavar="DEG",
                        help="the camera's vertical field of view, degrees")


def given(args: argparse.Namespace, flag: str) -> bool:
    """Was ``flag`` (or its --no- form) on the command line (not its default)?"""
    forms = (flag, "--no-" + flag[2:])
    return any(a in forms or a.startswith(flag + "=") for a in getattr(args, "argv", ()))


def input_from(args: argparse.Namespace, proxies: bool = False
               ) -> tuple[Scene, ReplayFrame | None]:
    """What SCENE names: a scene (``scene_from``), or a frame of another renderer to
    replay (gl/replay.py) with a scene that holds its camera and no triangles. A frame's
    AO radius is the radius unless --radius is given. Notes on stderr."""
    if not is_frame(args.scene):
        return scene_from(args, proxies), None
    for flag in ("--camera", "--eye", "--target", "--fov", "--ground", "--up"):
        if given(args, flag):
            raise UsageError(f"{flag}: a replayed frame is seen through its own camera, "
                             "with its own surfaces")
    frame = load_frame(args.scene)
    if frame.problem is not None and not getattr(args, "accept_frame", False):
        raise UsageError(f"{Path(args.scene).name}: {frame.problem} (--accept-frame replays "
                         "it as declared)")
    scene = frame_scene(frame)
    print_notes(scene)
    return scene, scene.replay


def scene_settings(args: argparse.Namespace, settings: SSAOSettings,
                   scene: Scene) -> SSAOSettings:
    """The settings, with the scene's own starting values where no flag gives them: its AO
    radius (a replayed frame's AO pass's, a file camera's, a scene file's [ssao]) unless
    --radius was given, its techniques' values ([ssao.<technique>]) unless their flags
    were; UsageError on a value above the scene's most (the framework's MAX_RAYS)."""
    def flagged(name: str | None, param: str) -> bool:
        flag = SHARED[param].flag if name is None else technique(name).parameters[param].flag
        return given(args, flag)

    try:
        return with_scene(settings, scene, flagged)
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def scene_from(args: argparse.Namespace, proxies: bool = False) -> Scene:
    """The scene the scene arguments name, seen through the camera they describe; its
    notes on stderr. SceneError (one line) on a bad file or camera."""
    scene = load_scene(args.scene, args.up, proxies=proxies, ground=args.ground,
                       camera=args.camera, normal_maps=args.normal_maps)
    changes = {name: getattr(args, name) for name in ("eye", "target", "fov")
               if getattr(args, name) is not None}
    if changes:
        try:
            scene = dataclasses.replace(scene, camera=dataclasses.replace(scene.camera,
                                                                          **changes))
        except ValueError as exc:
            raise SceneError(f"--eye/--target/--fov: {exc}") from None
    print_notes(scene)
    return scene


# --- the SSAO flags, from the declarations ----------------------------------------------

def _add_flag(parser: argparse.ArgumentParser, p: Parameter, help_text: str,
              default, typed: bool) -> None:
    """One parameter's flag: a bool as --name / --no-name, others taking a value (parsed
    here when ``typed``, else kept as text for the technique it applies to)."""
    if p.kind is bool:
        parser.add_argument(p.flag, dest=p.dest, action=argparse.BooleanOptionalAction,
                            default=default, help=help_text)
        return
    parser.add_argument(p.flag, dest=p.dest, default=default,
                        type=p.argument_type() if typed else str,
                        metavar="|".join(p.choices) if p.choices else p.name.upper()[:1],
                        help=help_text)


def technique_flags(skip: set[str] = frozenset()) -> dict[str, list[tuple[Technique, Parameter]]]:
    """Every technique parameter's flag and the (technique, parameter) pairs that take it,
    in the registry's order; ``skip`` leaves out parameters by name per technique
    ("name" or "technique.name")."""
    flags: dict[str, list[tuple[Technique, Parameter]]] = {}
    for spec in TECHNIQUES.values():
        for p in spec.parameters:
            if f"{spec.name}.{p.name}" in skip:
                continue
            flags.setdefault(p.flag, []).append((spec, p))
    return flags


def add_technique_arguments(parser: argparse.ArgumentParser, *, defaults: bool,
                            skip: set[str] = frozenset(), choose: bool = True) -> None:
    """--technique (with ``choose``) and every technique's parameters (not those in
    ``skip``); their values stay None unless given. ``defaults``: --technique defaults to
    the registry's default (else None: the saved one)."""
    names = ", ".join(TECHNIQUES)
    if choose:
        parser.add_argument("--technique", type=parse_technique,
                            default=DEFAULT_TECHNIQUE if defaults else None,
                            help=f"AO technique: {names} (default "
                            f"{DEFAULT_TECHNIQUE if defaults else 'the saved one'})")
    for owners in technique_flags(skip).values():
        parts = [f"{spec.name}: {p.help} ({p.allowed()}; default {p.text(p.default)})"
                 for spec, p in owners]
        _add_flag(parser, owners[0][1], "; ".join(parts), None, typed=False)


def technique_changes(args: argparse.Namespace, skip: set[str] = frozenset()
                      ) -> dict[str, dict[str, object]]:
    """The technique parameters given on the command line, per technique that takes them:
    {technique: {parameter: value}}; UsageError (one line, naming the flag and what is
    allowed) on a bad value."""
    out: dict[str, dict[str, object]] = {}
    for owners in technique_flags(skip).values():
        raw = getattr(args, owners[0][1].dest, None)
        if raw is None:
            continue
        alike = len({p.allowed() for _, p in owners}) == 1  # one range for every owner
        for spec, p in owners:
            try:
                value = raw if p.kind is bool else p.parse(raw)
            except ValueError as exc:
                raise UsageError(str(exc) + ("" if alike else f" (for {spec.name})")) from None
            out.setdefault(spec.name, {})[p.name] = value
    return out


def check_applies(chosen: list[str], changes: dict[str, dict[str, object]]) -> None:
    """UsageError if a technique parameter was given that none of ``chosen`` takes."""
    taken = {p.flag for c in chosen for p in technique(c).parameters}
    for name, values in changes.items():
        if name in chosen:
            continue
        flags = [f for f in (technique(name).parameters[p].flag for p in values)
                 if f not in taken]
        if flags:
            takes = "; ".join(f"{c} takes " + (", ".join(p.flag for p in technique(c).parameters)
                                              or "no flags of its own") for c in chosen)
            raise UsageError(f"{', '.join(flags)} {'is' if len(flags) == 1 else 'are'} "
                             f"{name}'s, not {' or '.join(chosen)}'s ({takes})")


def add_shared_arguments(parser: argparse.ArgumentParser, *, defaults: bool,
                         names: tuple[str, ...] = tuple(SHARED)) -> None:
    """The shared parameters' flags (--radius, --cosine/--no-cosine, ...)."""
    for name in names:
        p = SHARED[name]
        default = p.default if defaults else None
        help_text = f"{p.help} ({p.allowed()}; default {p.text(p.default)})"
        _add_flag(parser, p, help_text, default, typed=True)


AS_ASSIGNMENT_HELP = (
    "follow the assignment's text alone: its hemisphere rays, uniform random unit rays, no "
    "own-texel rule, the framework's g-buffer precision, cosine weighting, nearest reads; "
    "flags given with it change one of these (--distribution fibonacci: the inspector's rays)")


def add_assignment_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--as-assignment", action="store_true", help=AS_ASSIGNMENT_HELP)


def add_ssao_arguments(parser: argparse.ArgumentParser) -> None:
    """render's arguments: the scene, the size, SSAO on or off, the technique and every
    parameter, the user's own shader and rays."""
    add_scene_argument(parser)
    parser.add_argument("--size", type=parse_size, default=(640, 480), metavar="WxH")
    parser.add_argument("--no-ssao", action="store_true", help="render with SSAO off")
    add_assignment_argument(parser)
    add_shared_arguments(parser, defaults=True)
    add_technique_arguments(parser, defaults=True)
    add_user_arguments(parser)


def add_user_arguments(parser: argparse.ArgumentParser) -> None:
    """--shader FILE (the user's own SSAO fragment shader, a technique of its own) and
    --rays-file FILE (the user's own rays, for it and the hemisphere pass)."""
    parser.add_argument("--shader", type=Path, metavar="FILE",
                        help="your own SSAO fragment shader (the assignment's ssao.fp, or "
                        "an engine's pass, #version 330+): run as a technique named after "
                        "the file, at the same rays, radius and frame")
    parser.add_argument("--rays-file", type=Path, metavar="FILE", help=RAY_FILE_HELP)
    add_frame_limit_argument(parser)


def add_frame_limit_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--frame-limit", type=float, default=FRAME_LIMIT_S, metavar="S",
                        help="with --shader: refuse a shader one frame of which would take "
                        f"longer (it is timed first in a process of its own, which is "
                        f"stopped if it runs over; default {FRAME_LIMIT_S:g} s)")


def user_technique_from(args: argparse.Namespace) -> str | None:
    """Register the technique of --shader FILE and make it the chosen one; its name, or
    None without --shader. UsageError (one line) for a file that is not a fragment shader
    of either contract, or with another --technique."""
    path = getattr(args, "shader", None)
    if path is None:
        return None
    if given(args, "--technique"):
        raise UsageError("--shader runs your shader as the technique: leave out --technique")
    try:
        shader = read_user_shader(path)
        # drawn once where it can be stopped first: llvmpipe has no watchdog
        preflight(path, getattr(args, "size", None) or PREFLIGHT_SIZE,
                  getattr(args, "frame_limit", FRAME_LIMIT_S))
    except UserShaderError as exc:
        raise UsageError(str(exc)) from None
    args.technique = register_user_shader(shader).name
    for note in shader.notes():
        print(f"note: {note}", file=sys.stderr)
    return args.technique


def rays_from(args: argparse.Namespace, settings: SSAOSettings) -> dict | None:
    """The pattern override of --rays-file FILE ({"rays": (N, 3) float32}), its findings
    on stderr (one line each; a set that fails only the distribution checks still runs);
    None without it. UsageError for a file that is not N x 3 finite numbers, more rays
    than the pass holds, or a technique that takes no rays."""
    path = getattr(args, "rays_file", None)
    if path is None:
        return None
    spec = technique(settings.technique)
    if "ray_count" not in {p.name for p in spec.parameters}:
        raise UsageError(f"--rays-file gives rays to the hemisphere pass or your own shader, "
                         f"not {spec.name}")
    try:
        rays = read_rays(path)
    except RayFileError as exc:
        raise UsageError(str(exc)) from None
    slots = getattr(spec, "user", None)
    most = slots.max_rays if slots is not None and slots.max_rays else MAX_RAYS
    check = check_rays(rays, most)
    if not check.within_count:
        raise UsageError(f"{path}: {check.count} rays; the pass holds at most {most}")
    for finding in check.findings:
        print(f"note: {path.name}: {finding}", file=sys.stderr)
    return {"rays": rays.astype(np.float32)}


def assignment_technique(args: argparse.Namespace) -> None:
    """UsageError when --as-assignment comes with another technique than the
    assignment's."""
    assignment = as_assignment(SSAOSettings()).technique
    if getattr(args, "as_assignment", False) and args.technique not in (None, assignment):
        raise UsageError(f"--as-assignment follows the assignment's {assignment} rays; "
                         f"--technique {args.technique} is another technique")


def settings_from(args: argparse.Namespace) -> SSAOSettings:
    """The settings render's arguments describe; UsageError on a parameter the chosen
    technique does not take. With --as-assignment, the assignment's text (gl.techniques
    as_assignment) and over it the flags given."""
    user_technique_from(args)
    changes = technique_changes(args)
    check_applies([args.technique], changes)
    assignment_technique(args)
    no_ssao = getattr(args, "no_ssao", False)
    if getattr(args, "as_assignment", False):
        shared = {p.name: getattr(args, p.dest) for p in SHARED_PARAMETERS
                  if given(args, p.flag)}
        base = dataclasses.replace(as_assignment(SSAOSettings(enabled=not no_ssao)),
                                   **shared)
    else:
        shared = {p.name: getattr(args, p.dest) for p in SHARED_PARAMETERS}
        base = dataclasses.replace(SSAOSettings(enabled=not no_ssao, **shared),
                                   technique=args.technique)
    try:
        return technique(base.technique).configure(base, **changes.get(base.technique, {}))
    except ValueError as exc:
        raise UsageError(str(exc)) from None


def print_notes(scene) -> None:
    """What loading the scene changed or left out, one line each, on stderr."""
    for note in scene.notes:
        print(f"note: {scene.name}: {note}", file=sys.stderr)


def one_line(exc: BaseException) -> str:
    """An exception's message as one line (its type's name when it has none)."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
