"""``ssao-inspector compare IMAGE [SCENE]``: an example image (a capture of the CS5625
framework's window, or a picture of its canvas) against the inspector's picture of the
same view at the canvas's size and the example's settings, with the noise floor of random
ray sets beside it (inspector/results/compare.py).

The radius and ray count come from the example's name where it follows the assignment's
pattern (``radius0_1-rays50``), the flags over them; a final picture (``-ssao-on``,
``-ssao-off``) is compared lit, SSAO on or off. Nothing is written when the image is not a
picture of the scene's view (it names what was expected, exit 2)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from gl.context import create_headless_context
from gl.pipeline import Pipeline
from gl.settings import SHARED, SSAOSettings
from gl.techniques import (
    EXAMPLE_RAYS_FLAG,
    follows_assignment,
    random_draw,
    random_sets,
    technique,
    with_example_rays,
)

from ..results.compare import (
    ALIGNED,
    REGISTERED_SHARE,
    Comparison,
    ExampleError,
    best_row_shift,
    compare,
    drawn_pixels,
    error_picture,
    read_example,
)
from ..results.files import write_png, write_text
from ..results.pictures import error_rgb8
from .args import (
    UsageError,
    add_assignment_argument,
    add_scene_argument,
    add_shared_arguments,
    add_technique_arguments,
    given,
    input_from,
    integer_argument,
    scene_settings,
    settings_from,
)

DEFAULT_SETS = 8  # random ray sets for the noise floor: 28 pairs
# the error map's half range: an example differs from the inspector by a few hundredths
# (the bench's maps, against the truth, span 0.25)
ERROR_LIMIT = 0.1


def add_parser(sub) -> argparse.ArgumentParser:
    parser = sub.add_parser("compare", help="compare an example image (a capture of the "
                            "framework's window) with the inspector's picture of that view")
    parser.add_argument("image", type=Path, help="the example: a PNG capture of the "
                        "framework's window (its canvas is found under the title bar) or of "
                        "its canvas alone; named like the assignment's "
                        "(initialpos-radius0_1-rays50.png, -ssao-on.png, -ssao-off.png)")
    add_scene_argument(parser)
    add_assignment_argument(parser)
    add_shared_arguments(parser, defaults=True)
    add_technique_arguments(parser, defaults=True)
    parser.add_argument("--sets", type=integer_argument("--sets", 2, 64), default=DEFAULT_SETS,
                        help="random ray sets for the noise floor (the median RMSE over "
                        f"their pairs; default {DEFAULT_SETS})")
    parser.add_argument("--out", type=Path, default=Path("out"), metavar="DIR",
                        help="where the error map and the side-by-side picture go")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write the figures "
                        "as JSON")
    return parser


def _settings(args, example, scene) -> SSAOSettings:
    """The flags' settings, the scene's own starting values under them, the example's name
    (radius, ray count) over those where no flag gives them; SSAO as the picture was."""
    settings = scene_settings(args, settings_from(args), scene)
    if example.radius is not None and not given(args, "--radius"):
        settings = dataclasses.replace(settings, radius=example.radius)
    if example.ray_count is not None and not given(args, EXAMPLE_RAYS_FLAG):
        try:
            settings = with_example_rays(settings, example.ray_count)
        except ValueError as exc:
            raise UsageError(f"{example.path.name}: its name's {example.ray_count} rays: "
                             f"{exc}") from None
    return dataclasses.replace(settings, enabled=example.ssao)


def material_names(scene) -> dict[int, str]:
    """Each material id by its name, or the first object that shows it."""
    names: dict[int, str] = {}
    for obj in scene.objects:
        m = obj.material
        names.setdefault(m.id, m.name or obj.name.split("/")[-1])
    return names


def render_pictures(scene, settings: SSAOSettings, picture: str, size, sets: list[SSAOSettings]):
    """The picture at ``settings`` and at each of ``sets`` (only the AO pass and the lit
    pass run again), with the g-buffer's position and material: (picture, [set pictures],
    position, material, seconds)."""
    ctx = create_headless_context()
    start = time.perf_counter()
    try:
        with ctx:
            pipeline = Pipeline(ctx, scene, settings, size)
            try:
                pipeline.render((picture, "position", "material"), force=True)
                own = pipeline.read(picture)
                position, material = pipeline.read("position"), pipeline.read("material")
                pictures = []
                for s in sets:
                    if s == settings:
                        pictures.append(own)
                        continue
                    pipeline.settings = s
                    pipeline.render((picture,))
                    pictures.append(pipeline.read(picture))
            finally:
                pipeline.release()
    finally:
        ctx.release()
    if picture == "final":
        own, pictures = own[..., :3], [p[..., :3] for p in pictures]
    return own, pictures, position, material, time.perf_counter() - start


def run_compare(args) -> tuple[Comparison, np.ndarray, SSAOSettings, object]:
    """The comparison the arguments describe, the inspector's picture, its settings and
    the scene."""
    try:
        example = read_example(args.image)
    except ExampleError as exc:
        raise UsageError(str(exc)) from None
    settings_from(args)  # a bad flag: one line before the scene is read
    scene, frame = input_from(args)
    if frame is not None:
        raise UsageError(f"{args.scene}: a replayed frame has its own size and camera; compare "
                         "takes a scene seen through its own camera")
    settings = _settings(args, example, scene)
    sets = random_sets(settings, args.sets) if settings.enabled else []
    start = time.perf_counter()
    own, pictures, position, material, _ = render_pictures(scene, settings, example.picture,
                                                          example.size, sets)
    covered = position[..., 2] != 0
    record = {"technique": settings.technique, "enabled": settings.enabled,
              "radius": settings.radius, **{p.name: getattr(settings, p.name)
                                            for p in SHARED.values()},
              **technique(settings.technique).parameters.as_dict(
                  technique(settings.technique).values(settings)),
              "as_assignment": follows_assignment(settings), "sets": len(pictures)}
    comparison = compare(example, own, pictures, covered, material, material_names(scene),
                         scene.background, record, random_draw(settings))
    if comparison.registered < REGISTERED_SHARE or comparison.aligned < ALIGNED:
        how = f"{comparison.registered:.0%} of its drawn pixels fall on the scene's " \
              f"surfaces (a picture of its view puts at least {REGISTERED_SHARE:.0%} " \
              f"there), and the two correlate by {comparison.aligned:.2f} (at least " \
              f"{ALIGNED})"
        rows, best = best_row_shift(example, own,
                                    covered | drawn_pixels(example, scene.background))
        moved = f"; moved {abs(rows)} rows {'down' if rows > 0 else 'up'} it would " \
                f"correlate by {best:.2f} (a title bar left on or cut?)" \
            if best >= ALIGNED and rows else ""
        raise UsageError(
            f"{args.image}: does not show {scene.name}'s view at {example.size[0]}x"
            f"{example.size[1]}: {how}{moved}; expected a capture of the scene's own view, "
            f"here {example.where()}")
    comparison.seconds = time.perf_counter() - start
    return comparison, own, settings, scene


def report(c: Comparison, scene_name: str, settings_text: str) -> list[str]:
    e, ex = c.errors, c.example
    named = [f"radius {ex.radius:g}" if ex.radius is not None else "",
             f"{ex.ray_count} rays" if ex.ray_count is not None else ""]
    named = ", ".join(n for n in named if n)
    what = "visibility (the SSAO buffer alone)" if ex.picture == "visibility" else \
        f"final picture, SSAO {'on' if ex.ssao else 'off'}"
    mean = "mean visibility" if ex.picture == "visibility" else "mean value"
    lines = [f"{ex.path.name}: {what}, {ex.where()}" + (f"; its name: {named}" if named
                                                        else ""),
             f"{scene_name} at {ex.size[0]}x{ex.size[1]}: {settings_text}",
             f"{mean}: example {e.mean_example:.4f}, inspector {e.mean_inspector:.4f} over "
             f"{c.pixels:,} pixels ({c.registered:.1%} of the example's drawn pixels on the "
             "scene's surfaces)"]
    sets = len(c.set_errors)
    if sets > 1 and c.rmse != e.rmse:
        lines.append(f"RMSE {c.rmse:.4f} (the median of {sets} random ray sets; the "
                     f"settings' own {e.rmse:.4f}), bias {e.bias:+.4f}, p99 {e.p99:.4f}")
    else:
        lines.append(f"RMSE {c.rmse:.4f}, bias {e.bias:+.4f}, p99 {e.p99:.4f}")
    if sets > 1:
        pairs = sets * (sets - 1) // 2
        lines.append(f"noise floor {c.noise_floor:.4f} (the median RMSE of the {pairs} pairs "
                     f"of {sets} random ray sets): ratio {c.ratio:.2f}")
    else:
        lines.append(f"noise floor {c.noise_floor:.4f} (no rays: the 8-bit rounding of two "
                     f"renderers of one picture): ratio {c.ratio:.2f}")
    lines.append("per material: pixels, RMSE, bias, noise floor, ratio")
    width = max((len(n) for n in c.materials), default=8)
    for name, m in sorted(c.materials.items(), key=lambda kv: -kv[1]["pixels"]):
        lines.append(f"  {name:<{width}}  {m['pixels']:>9,}  {m['rmse']:.4f}  "
                     f"{m['bias']:+.4f}  {m['noise_floor']:.4f}  {m['ratio']:.2f}")
    return lines


def run(args: argparse.Namespace) -> int:
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    if args.json is not None and args.json.is_dir():
        raise UsageError(f"--json {args.json}: is a folder")
    comparison, own, s, scene = run_compare(args)
    spec = technique(s.technique)
    text = "SSAO off" if not s.enabled else spec.status_text(s) + f", radius {s.radius:g}"
    gbuffer = SHARED["gbuffer"].status_text(s)
    text += (f", {gbuffer}" if gbuffer else "") + (", as the assignment"
                                                   if follows_assignment(s) else "")
    scene_name = scene.name
    for line in report(comparison, scene_name, text):
        print(line)
    diff = error_picture(comparison, own)
    example = comparison.example
    shown = np.isfinite(diff)
    error = error_rgb8(np.nan_to_num(diff), shown, ERROR_LIMIT)
    inspector = np.round(np.clip(own, 0, 1) * 255).astype(np.uint8)
    if inspector.ndim == 2:
        inspector = np.repeat(inspector[..., None], 3, axis=2)
    picture = np.round(example.canvas * 255).astype(np.uint8)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = example.path.stem
    written = [write_png(args.out / f"error_{stem}.png", error),
               write_png(args.out / f"side_{stem}.png",
                         np.concatenate([picture, inspector, error], axis=1))]
    if args.json is not None:
        written.append(write_text(args.json, json.dumps(comparison.to_dict(), indent=2)))
    for path in written:
        print(f"wrote {path}")
    print(f"compared in {comparison.seconds:.1f} s")
    return 0
