"""Check the replay of another renderer's frame against the project's own: Blender renders a
scene (its depth, normals and Cycles' AO pass, through inspector/blender_frame.py, as a
user would), the inspector replays that frame, and each technique's visibility on Blender's
g-buffer is set against the same technique on the project's own g-buffer, and its error
against Cycles' AO (on the replayed frame) against its error against the project's
ray-traced truth (on the native frame).

A standalone script (not a pytest module), run like tests/cycles_check.py, from a venv with
bpy::

    .venv-blender/bin/python tests/replay_check.py [SCENE] [--size 320x240] [--radius 0.1]
        [--spp 1024] [--out DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from gl.context import create_headless_context
from gl.estimate import covered_pixels
from gl.pipeline import Pipeline
from gl.references import TRUTH_RAYS, raytraced_visibility
from gl.replay import load_frame
from gl.scene.loading import load_scene
from gl.settings import SSAOSettings
from gl.techniques import technique
from inspector import blender_frame
from tests.cycles_check import blender_scene, parse_size, stdout_to

SETTINGS = (("hemisphere", {"ray_count": 64}), ("kernel", {"samples": 64}),
            ("gtao", {"slices": 4, "steps": 8}), ("bitmask", {"slices": 4, "steps": 8}))


def visibilities(ctx, scene, size, radius, capture=None):
    """{technique label: visibility (H, W)} for each of SETTINGS, and the position and
    normal the pipeline read (the native g-buffer, or the replayed one)."""
    out = {}
    pipeline = Pipeline(ctx, scene, SSAOSettings(radius=radius), size)
    try:
        if capture is not None:
            pipeline.replay(capture)
        for name, values in SETTINGS:
            spec = technique(name)
            pipeline.settings = spec.configure(SSAOSettings(radius=radius, technique=name),
                                               **values)
            pipeline.render(("final",), force=True)
            out[spec.status_text(pipeline.settings)] = pipeline.read(pipeline.ambient_buffer())
        position, normal = pipeline.read("position"), pipeline.read("normal")
    finally:
        pipeline.release()
    return out, position, normal


def rmse(a, b, mask) -> float:
    d = (np.asarray(a, np.float64) - np.asarray(b, np.float64))[mask]
    return math.sqrt(float(np.mean(d * d)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", nargs="?", type=Path,
                        default=Path(__file__).resolve().parent.parent / "scenes" / "default.toml")
    parser.add_argument("--size", type=parse_size, default=(320, 240))
    parser.add_argument("--radius", type=float, default=0.1)
    parser.add_argument("--spp", type=int, default=1024)
    parser.add_argument("--out", type=Path, default=Path("/tmp/replay_check"))
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    scene = load_scene(args.scene)
    blender_scene(scene, args.size, args.radius, args.spp, args.out / "blender.log")
    with stdout_to(args.out / "blender.log"):
        _, toml = blender_frame.write_frame(args.out / scene.name, args.spp)
    frame = load_frame(toml)
    ctx = create_headless_context()
    try:
        with ctx:
            native, position, normal = visibilities(ctx, scene, args.size, args.radius)
            replayed, r_position, r_normal = visibilities(
                ctx, scene, frame.size, frame.truth_radius, frame.capture)
    finally:
        ctx.release()
    truth = raytraced_visibility(scene, scene.camera, position, normal, args.radius,
                                 TRUTH_RAYS)
    mask = covered_pixels(position, normal) & covered_pixels(r_position, r_normal)
    both = covered_pixels(position, normal) ^ covered_pixels(r_position, r_normal)
    depth = np.abs(r_position[..., 2] - position[..., 2])[mask] / -position[..., 2][mask]
    angle = np.degrees(np.arccos(np.clip(np.sum(r_normal * normal, axis=-1)[mask], -1, 1)))
    print(f"{scene.name} {args.size[0]}x{args.size[1]} radius {args.radius:g}, Cycles "
          f"{args.spp} spp: g-buffers: {int(mask.sum())} pixels covered in both, {int(both.sum())} "
          f"in one only; depth within 1e-4 (relative) at {np.mean(depth < 1e-4):.2%}, normals "
          f"within 1 degree at {np.mean(angle < 1):.2%}; ao_radius read back "
          f"{frame.truth_radius:g}")
    print(f"Cycles' AO against the project's truth: RMSE {rmse(frame.truth, truth, mask):.4f}")
    print("technique | replayed vs native visibility: RMSE, within 0.02 | RMSE vs Cycles' AO "
          "(replayed) | RMSE vs the project's truth (native)")
    for label in native:
        a, b = replayed[label], native[label]
        print(f"{label} | {rmse(a, b, mask):.4f}, {np.mean(np.abs(a - b)[mask] <= 0.02):.2%} | "
              f"{rmse(a, frame.truth, mask):.4f} | {rmse(b, truth, mask):.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
