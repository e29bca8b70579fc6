"""What every command's arguments share: one-line usage errors, and parsers of sizes, ray
counts, radii and lists that name the bad value."""

from __future__ import annotations

import argparse
import math

from gl.frame import MAX_SIZE
from gl.rays import DEFAULT_RAY_COUNT, DISTRIBUTIONS, MAX_RAYS
from gl.scene.assets import UP_AXES
from gl.settings import SSAOSettings
from gl.slices import DEFAULT_SLICES, DEFAULT_STEPS, MAX_SLICES, MAX_STEPS
from gl.techniques import TECHNIQUES

EXIT_BAD_INPUT = 2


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


def parse_distribution(text: str) -> str:
    if text not in DISTRIBUTIONS:
        raise argparse.ArgumentTypeError(
            f"unknown ray distribution {text!r} (expected one of {', '.join(DISTRIBUTIONS)})"
        )
    return text


def parse_technique(text: str) -> str:
    if text not in TECHNIQUES:
        raise argparse.ArgumentTypeError(
            f"unknown AO technique {text!r} (expected one of {', '.join(TECHNIQUES)})")
    return text


def parse_gtao_setting(text: str) -> tuple[int, int]:
    """SxK: GTAO's slices and steps per side."""
    parts = text.lower().split("x")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        raise argparse.ArgumentTypeError(f"GTAO settings look like 4x8 (slices x steps), "
                                         f"got {text!r}")
    slices, steps = int(parts[0]), int(parts[1])
    if not (1 <= slices <= MAX_SLICES and 1 <= steps <= MAX_STEPS):
        raise argparse.ArgumentTypeError(f"GTAO slices must be 1 to {MAX_SLICES} and steps 1 "
                                         f"to {MAX_STEPS}, got {text}")
    return slices, steps


def parse_falloff(text: str) -> float:
    try:
        f = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"falloff must be a number, got {text!r}") from None
    if not 0 <= f <= 1:
        raise argparse.ArgumentTypeError(f"falloff must be a fraction from 0 to 1, got {text}")
    return f


def parse_list(item):
    """An argparse type: a comma-separated list of ``item``s, duplicates dropped."""

    def parse(text: str) -> tuple:
        parts = [p.strip() for p in text.split(",")]
        if not parts or any(not p for p in parts):
            raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}")
        return tuple(dict.fromkeys(item(p) for p in parts))

    return parse


def add_scene_argument(parser: argparse.ArgumentParser, default: str = "the built-in "
                       "default scene") -> None:
    parser.add_argument("scene", nargs="?", help=f"a scene file (.toml) or a mesh file; "
                        f"default: {default}")
    parser.add_argument("--up", choices=UP_AXES, default=None,
                        help="the up axis of the mesh files (z: Z-up CAD and STL exports; "
                        "default: the scene's own, y for a mesh file, as glTF specifies)")


def add_ssao_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = SSAOSettings()
    add_scene_argument(parser)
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
    parser.add_argument("--technique", type=parse_technique, default=defaults.technique,
                        help=f"AO technique: {', '.join(TECHNIQUES)} (default "
                        f"{defaults.technique}, the assignment's)")
    parser.add_argument("--slices", type=integer_argument("--slices", 1, MAX_SLICES),
                        default=DEFAULT_SLICES, metavar="S",
                        help=f"GTAO: screen directions per pixel (default {DEFAULT_SLICES})")
    parser.add_argument("--steps", type=integer_argument("--steps", 1, MAX_STEPS),
                        default=DEFAULT_STEPS, metavar="K",
                        help=f"GTAO: depth samples per side of a slice (default {DEFAULT_STEPS})")
    parser.add_argument("--falloff", type=parse_falloff, default=defaults.falloff, metavar="F",
                        help="GTAO: fade samples out over the last F of the radius (default 0: "
                        "a hard cutoff, as the ray-traced truth)")


def settings_from(args: argparse.Namespace) -> SSAOSettings:
    return SSAOSettings(
        enabled=not args.no_ssao, technique=args.technique, radius=args.radius,
        ray_count=args.rays, distribution=args.distribution, seed=args.seed,
        cosine=not args.no_cosine, interpolate=args.interpolate, slices=args.slices,
        steps=args.steps, falloff=args.falloff,
    )


def one_line(exc: BaseException) -> str:
    """An exception's message as one line (its type's name when it has none)."""
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
