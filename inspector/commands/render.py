"""``ssao-inspector render``: the buffers of one frame as PNG files (and, with ``--npz``, as
the arrays the GPU computed)."""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

from gl.buffers import NPZ_BUFFERS
from gl.capture import PATTERN_KEYS
from gl.context import create_headless_context
from gl.estimate import covered_pixels
from gl.pipeline import Pipeline
from gl.reach import off_screen_share, radius_note
from gl.references import TRUTH_RAYS, error_stats, raytraced_visibility
from gl.settings import SHARED
from gl.techniques import changed, file_tag, follows_assignment, technique
from gl.user.diagnosis import diagnose, reference_run
from gl.user.inspect import best_turn, ray_verdicts

from ..results.files import write_atomic, write_png
from ..results.pictures import BUFFERS, error_rgb8, to_rgb8
from .args import (
    UsageError,
    add_ssao_arguments,
    input_from,
    parse_pixel,
    rays_from,
    scene_settings,
    settings_from,
)


def add_parser(sub) -> argparse.ArgumentParser:
    render = sub.add_parser("render", help="render the buffers to PNG (and npz) files")
    add_ssao_arguments(render)
    render.add_argument("--out", type=Path, default=Path("out"), metavar="DIR")
    render.add_argument("--npz", action="store_true", help="also write the raw buffers")
    render.add_argument("--inspect", metavar="COL,ROW",
                        help="with --shader: each ray's verdict at this pixel (from the "
                        "top-left), your shader run with that ray alone, beside the "
                        "assignment's reference at its best turn of the frame")
    render.add_argument("--truth", action="store_true",
                        help="also ray-trace the truth (the AO the technique estimates, "
                        f"{TRUTH_RAYS} cosine rays a pixel against the scene's triangles, "
                        "alpha masks followed) and write it beside the visibility (PNG, and "
                        "'truth' in the npz)")
    return render


def safe_stem(path: Path) -> str:
    """A file's stem as a part of a file name: letters, digits, _ and - only."""
    return re.sub(r"[^A-Za-z0-9_-]+", "_", path.stem).strip("_") or "rays"


def run(args: argparse.Namespace) -> int:
    settings = settings_from(args)  # a bad flag is refused before any work
    scene, frame = input_from(args)
    settings = scene_settings(args, settings, scene)
    override = rays_from(args, settings)
    inspect = None
    if args.inspect is not None:
        if getattr(technique(settings.technique), "user", None) is None:
            raise UsageError("--inspect needs --shader (the project's own techniques: the "
                             "window's pixel inspector)")
        inspect = parse_pixel(args.inspect, "--inspect")
    spec = technique(settings.technique)
    tag = file_tag(settings)
    samples = spec.status_text(settings)
    if override is not None:  # the file's rays, not the settings': the names say so
        count, ray_file = len(override["rays"]), args.rays_file
        tag = f"{file_tag(changed(settings, ray_count=count))}_{safe_stem(ray_file)}"
        samples = f"{count} rays from {ray_file.name}"
    size = args.size if frame is None else frame.size
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a folder")
    ctx = create_headless_context()
    renderer = ctx.info["GL_RENDERER"]
    # A standalone context is made current and stays so: `with ctx` makes it current for
    # this work and then restores what was current before (nothing), so that main() run
    # in a process with another GL context (a test run, a window) leaves that one alone.
    try:
        with ctx:
            pipeline = Pipeline(ctx, scene, settings, size)  # a frame: replayed (Scene.replay)
            pipeline.pattern_override = override
            try:
                report = pipeline.render(("final", "visibility", "depth"), force=True)
                buffers = {name: pipeline.read(name)
                           for name in (*BUFFERS, *(n for n in NPZ_BUFFERS if n not in BUFFERS))}
                projection = pipeline.last_frame.projection
                pattern = dict(pipeline.last_frame.pattern)
                reference = None
                verdicts = None
                if inspect is not None:  # the user's shader, one ray at a time
                    started = time.perf_counter()
                    verdicts = ray_verdicts(pipeline, inspect)
                    verdict_seconds = time.perf_counter() - started
                if getattr(spec, "user", None) is not None:  # the user's shader: its reference
                    reference, floor = reference_run(pipeline)
            finally:
                pipeline.release()
    finally:
        ctx.release()
    foreground = buffers["position"][..., 2] != 0
    truth = None
    if frame is not None:
        truth = frame.truth  # the other renderer's AO pass (None: absent, said in a note)
    elif args.truth:
        truth = raytraced_visibility(scene, scene.camera, buffers["position"][..., :3],
                                     buffers["normal"][..., :3], settings.radius, TRUTH_RAYS,
                                     settings.cosine)
    cam = scene.camera
    images = {name: to_rgb8(name, buffers[name], foreground, cam.near, cam.far)
              for name in BUFFERS}
    args.out.mkdir(parents=True, exist_ok=True)
    if truth is not None:
        images["truth"] = to_rgb8("visibility", truth, foreground, cam.near, cam.far)
    if reference is not None:
        images["reference"] = to_rgb8("visibility", reference, foreground, cam.near, cam.far)
        images["minus_reference"] = error_rgb8(buffers["visibility"] - reference, foreground)
    written = [write_png(args.out / f"{name}_{tag}.png", rgb) for name, rgb in images.items()]
    if args.npz:
        arrays = {
            # the buffers declared with an npz type (gl/buffers.py), and the truth
            **{name: buffers[name].astype(kind) for name, kind in NPZ_BUFFERS.items()},
            **({} if truth is None else {"truth": truth}),
            "projection": projection.astype(np.float32),
            # the camera (eye, target, up, fov, near, far): what a replay of the file needs
            "camera": np.array([*cam.eye, *cam.target, *cam.up, cam.fov, cam.near, cam.far],
                               dtype=np.float64),
            "radius": np.float32(settings.radius),
            "technique": np.str_(settings.technique),
            "cosine": np.bool_(settings.cosine),
            "interpolate": np.bool_(settings.interpolate),
            "interleave": np.bool_(settings.interleave),
        }
        # the technique's parameters, and the arrays its pass uploaded (its sample
        # pattern), named in PATTERN_KEYS: what an outside implementation needs
        for name, value in spec.parameters.as_dict(spec.values(settings)).items():
            arrays[name] = np.str_(value) if isinstance(value, str) else np.asarray(value)
        arrays.update({name: np.asarray(a) for name, a in pattern.items()})
        arrays[PATTERN_KEYS] = np.array(sorted(pattern), dtype=np.str_)

        def save(tmp: str) -> None:
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)

        written.append(write_atomic(args.out / f"buffers_{tag}.npz", save))
    w, h = size
    what = "a replayed frame" if frame is not None else f"{scene.triangle_count} triangles"
    gbuffer = SHARED["gbuffer"].status_text(settings)
    print(f"{scene.name}: {what}, {w}x{h}, {samples}, "
          f"radius {settings.radius:g}" + (f", {gbuffer}" if gbuffer else "")
          + (", as the assignment" if follows_assignment(settings) else ""))
    print(f"{renderer}: {report.summary()}")
    if truth is not None:
        error = error_stats(buffers["visibility"], truth,
                            covered_pixels(buffers["position"], buffers["normal"]))
        source = f"{TRUTH_RAYS} rays a pixel" if frame is None else \
            f"the file's AO pass (radius {frame.truth_radius:g})"
        print(f"truth: {source}; {samples} against it: "
              f"RMSE {error.rmse:.4f}, bias {error.bias:+.4f}")
    if verdicts is not None:
        match = best_turn(buffers["position"], buffers["normal"], projection, inspect,
                          pattern["rays"], settings.radius, verdicts)
        print(f"pixel {inspect}: {len(verdicts)} rays, each alone through "
              f"{spec.user.path.name}, in {verdict_seconds * 1e3:.0f} ms")
        print("ray  yours  reference  texel (reference)")
        for i, value in enumerate(verdicts):
            mark = "  <- differs" if i in set(match.disagree) else ""
            c, r = match.texel[i]
            print(f"{i:3d}  {value:5.3f}  {'open' if match.reference_open[i] else 'blocked':9s}"
                  f"  ({c}, {r}){mark}")
        print(match.text())
    if reference is not None:
        found = diagnose(buffers["visibility"], reference, foreground, spec.user.path.name,
                         floor=floor, truth=truth)
        for line in [] if found is None else found.lines():
            print(line)
    note = radius_note(settings.radius, off_screen_share(buffers["position"], projection,
                                                         settings.radius), scene.size)
    if note:
        print(f"note: {note}", file=sys.stderr)
    unusable = int((foreground & ~covered_pixels(buffers["position"], buffers["normal"])).sum())
    if unusable:
        print(f"{unusable} pixels have a zero or non-finite normal (degenerate triangles): "
              "their visibility is 1")
    for path in written:
        print(f"wrote {path}")
    return 0
