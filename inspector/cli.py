"""The command line: ``ssao-inspector [gui|render|bench] ...``.

Bad input (a scene or mesh that cannot be read, a parameter out of range, no OpenGL)
gets one line on stderr and exit status 2, and no file in the output folder is touched.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from gl.rays import DEFAULT_RAY_COUNT, DISTRIBUTIONS, MAX_RAYS
from gl.settings import SSAOSettings

EXIT_BAD_INPUT = 2


class UsageError(Exception):
    """Bad input from the user: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not argparse's usage block
        raise UsageError(f"{self.prog}: {message}")


def parse_size(text: str) -> tuple[int, int]:
    from gl.pipeline import MAX_SIZE

    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"size must look like 640x480, got {text!r}")
    w, h = int(parts[0]), int(parts[1])
    if not (1 <= w <= MAX_SIZE and 1 <= h <= MAX_SIZE):
        raise argparse.ArgumentTypeError(
            f"size must be between 1x1 and {MAX_SIZE}x{MAX_SIZE}, got {text}"
        )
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


parse_rays = integer_argument("ray count", 1, MAX_RAYS)


def parse_radius(text: str) -> float:
    try:
        r = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"radius must be a number, got {text!r}") from None
    if not math.isfinite(r) or r <= 0:
        raise argparse.ArgumentTypeError(f"radius must be a positive finite number, got {text}")
    return r


def add_ssao_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = SSAOSettings()
    parser.add_argument("scene", nargs="?", help="a scene file (.toml) or a mesh file; "
                        "default: the built-in default scene")
    parser.add_argument("--size", type=parse_size, default=(640, 480), metavar="WxH")
    parser.add_argument("--rays", type=parse_rays, default=DEFAULT_RAY_COUNT, metavar="N",
                        help=f"rays per pixel, 1 to {MAX_RAYS} (default {DEFAULT_RAY_COUNT})")
    parser.add_argument("--radius", type=parse_radius, default=defaults.radius, metavar="R",
                        help=f"hemisphere radius in scene units (default {defaults.radius})")
    parser.add_argument("--distribution", choices=DISTRIBUTIONS, default=defaults.distribution)
    parser.add_argument("--seed", type=int, default=defaults.seed)
    parser.add_argument("--no-cosine", action="store_true", help="unweighted: 1 - blocked/N")
    parser.add_argument("--interpolate", action="store_true",
                        help="read the position buffer with linear filtering in the SSAO pass")
    parser.add_argument("--no-ssao", action="store_true", help="render with SSAO off")


def settings_from(args: argparse.Namespace) -> SSAOSettings:
    return SSAOSettings(
        enabled=not args.no_ssao, radius=args.radius, ray_count=args.rays,
        distribution=args.distribution, seed=args.seed, cosine=not args.no_cosine,
        interpolate=args.interpolate,
    )


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ssao-inspector", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    render = sub.add_parser("render", help="render the buffers to PNG (and npz) files")
    add_ssao_arguments(render)
    render.add_argument("--out", type=Path, default=Path("out"), metavar="DIR")
    render.add_argument("--npz", action="store_true", help="also write the raw buffers")
    from .bench import add_bench_parser

    add_bench_parser(sub)
    from .launch import add_gui_arguments

    gui = sub.add_parser("gui", help="open the inspector window (the default command)")
    add_gui_arguments(gui, parse_size, parse_rays, parse_radius)
    return parser


def _write_atomic(path: Path, write) -> None:
    """Write through a temporary file in the same folder, then rename over ``path``."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a result file is the user's
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def run_render(args: argparse.Namespace) -> int:
    from PIL import Image

    from gl.context import create_headless_context
    from gl.pipeline import Pipeline
    from gl.reference import covered_pixels
    from gl.scene import load_scene

    from .display import BUFFERS, to_rgb8

    settings = settings_from(args)
    scene = load_scene(args.scene)
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    ctx = create_headless_context()
    renderer = ctx.info["GL_RENDERER"]
    # A standalone context is made current and stays so: `with ctx` makes it current for
    # this work and then restores what was current before (nothing), so that main() run
    # in a process with another GL context (a test run, a window) leaves that one alone.
    try:
        with ctx:
            pipeline = Pipeline(ctx, scene, settings, args.size)
            try:
                report = pipeline.render(("final", "visibility", "depth"), force=True)
                buffers = {name: pipeline.read(name) for name in BUFFERS}
                projection = pipeline.last_frame.projection
                rays = pipeline.last_frame.rays
            finally:
                pipeline.release()
    finally:
        ctx.release()
    foreground = buffers["position"][..., 2] != 0
    cam = scene.camera
    images = {
        name: to_rgb8(name, buffers[name], foreground, cam.near, cam.far) for name in BUFFERS
    }
    args.out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, rgb in images.items():
        path = args.out / f"{name}_{settings.tag}.png"
        _write_atomic(path, lambda tmp, rgb=rgb: Image.fromarray(rgb).save(tmp, format="PNG"))
        written.append(path)
    if args.npz:
        path = args.out / f"buffers_{settings.tag}.npz"
        arrays = {
            "diffuse": buffers["diffuse"].astype(np.float32),
            "position": buffers["position"],
            "normal": buffers["normal"],
            "visibility": buffers["visibility"],
            "material": buffers["material"].astype(np.int32),
            "projection": projection.astype(np.float32),
            "rays": rays,
            "radius": np.float32(settings.radius),
            "cosine": np.bool_(settings.cosine),
            "interpolate": np.bool_(settings.interpolate),
        }

        def save(tmp: str) -> None:
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)

        _write_atomic(path, save)
        written.append(path)
    w, h = args.size
    print(f"{scene.name}: {scene.triangle_count} triangles, {w}x{h}, "
          f"{settings.ray_count} rays ({settings.distribution}), radius {settings.radius:g}")
    print(f"{renderer}: {report.summary()}")
    unusable = int((foreground & ~covered_pixels(buffers["position"], buffers["normal"])).sum())
    if unusable:
        print(f"{unusable} pixels have a zero or non-finite normal (degenerate triangles): "
              "their visibility is 1")
    for path in written:
        print(f"wrote {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    from gl.context import GLUnavailableError
    from gl.programs import ShaderError
    from gl.scene import SceneError

    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    try:
        args = parser.parse_args(argv or ["gui"])  # no command at all: the window
        if args.command == "gui":
            from .launch import run_gui

            return run_gui(args)
        if args.command == "render":
            return run_render(args)
        if args.command == "bench":
            from .bench import run_bench_command

            return run_bench_command(args)
        parser.print_help()
        return 0
    except (UsageError, SceneError, GLUnavailableError, ValueError, OSError) as exc:
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f"error: {message}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ShaderError as exc:
        print(f"error: {exc.log.strip().splitlines()[0]}", file=sys.stderr)
        return EXIT_BAD_INPUT
