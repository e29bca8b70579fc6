"""Render the active camera's frame in Blender and write it where SSAO Inspector replays it:
``NAME.exr`` (multilayer, 32-bit float: Depth, Normal, AO and Combined passes) and
``NAME.toml`` (the frame TOML: the channels, the AO distance, the camera).

Run inside Blender (it is not part of the inspector's imports)::

    blender -b scene.blend --python inspector/blender_frame.py -- --out shot [--samples 256]

then ``ssao-inspector render shot.toml`` (or bench, or gui): every technique runs on
Blender's depth and normals, and Cycles' AO pass is the truth they are measured against.

What it sets: the AO pass (its distance is the world's ``light_settings.distance``, which
becomes ``ao_radius``), the Z and Normal passes, OpenEXR multilayer at 32 bits, a pixel
filter of 0.01 px (each pixel's depth and normal at its centre, as a rasteriser's g-buffer
holds them). What it writes of the camera: its world position, the point one unit ahead
along its view axis, its up axis, the vertical field of view over the image's height (from
the lens, the sensor and its fit), and the clip range as near and far. Blender writes no
camera into the EXR, hence the TOML.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path


def vertical_fov(camera, width: int, height: int) -> float:
    """Degrees of the camera's vertical field of view for a width x height image."""
    data = camera.data
    fit = data.sensor_fit
    if fit == "AUTO":
        fit = "HORIZONTAL" if width >= height else "VERTICAL"
    if fit == "VERTICAL":
        return math.degrees(2.0 * math.atan(data.sensor_height / 2.0 / data.lens))
    sensor = data.sensor_width
    horizontal = 2.0 * math.atan(sensor / 2.0 / data.lens)
    return math.degrees(2.0 * math.atan(math.tan(horizontal / 2.0) * height / width))


def camera_toml(scene) -> str:
    """The frame TOML's [camera] table for the scene's active camera."""
    camera = scene.camera
    m = camera.matrix_world
    eye = m.translation
    forward = -m.col[2].xyz.normalized()
    up = m.col[1].xyz.normalized()
    target = eye + forward
    render = scene.render
    scale = render.resolution_percentage / 100.0
    width, height = int(render.resolution_x * scale), int(render.resolution_y * scale)

    def vector(v) -> str:
        return "[" + ", ".join(f"{float(x):.9g}" for x in v) + "]"

    return (f"[camera]\neye = {vector(eye)}\ntarget = {vector(target)}\n"
            f"up = {vector(up)}\nfov = {vertical_fov(camera, width, height):.9g}\n"
            f"near = {camera.data.clip_start:.9g}\nfar = {camera.data.clip_end:.9g}\n")


def frame_toml(exr_name: str, layer: str, radius: float, scene) -> str:
    return (f'# written by inspector/blender_frame.py: ssao-inspector render this file\n'
            f'[frame]\nfile = "{exr_name}"\ndepth = "{layer}.Depth.Z"\n'
            f'depth_kind = "view_z"\nnormal = "{layer}.Normal"\nnormal_space = "world"\n'
            f'normal_encoding = "signed"\nao = "{layer}.AO"\nao_radius = {radius:.9g}\n'
            f'color = "{layer}.Combined"\n\n' + camera_toml(scene))


def write_frame(out: Path, samples: int | None = None) -> tuple[Path, Path]:
    """Render the active scene's camera with the passes the replay reads; write
    ``out``.exr and ``out``.toml. Returns their paths."""
    import bpy

    scene = bpy.context.scene
    if scene.camera is None:
        raise RuntimeError("the scene has no active camera")
    layer = bpy.context.view_layer
    layer.use_pass_z = True
    layer.use_pass_normal = True
    layer.use_pass_ambient_occlusion = True
    scene.render.engine = "CYCLES"
    scene.cycles.filter_width = 0.01  # each pixel at its centre, as a g-buffer is
    if samples is not None:
        scene.cycles.samples = samples
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR_MULTILAYER"
    settings.color_depth = "32"
    exr = out.with_suffix(".exr")
    scene.render.use_file_extension = False
    scene.render.filepath = str(exr)
    bpy.ops.render.render(write_still=True)
    world = scene.world
    radius = world.light_settings.distance if world is not None else 1.0
    toml = out.with_suffix(".toml")
    toml.write_text(frame_toml(exr.name, layer.name, radius, scene), encoding="utf-8")
    return exr, toml


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="blender_frame.py",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True,
                        help="the files' path without suffix (NAME.exr, NAME.toml)")
    parser.add_argument("--samples", type=int, default=None,
                        help="Cycles samples (default: the scene's)")
    args = parser.parse_args(argv)
    exr, toml = write_frame(args.out.resolve(), args.samples)
    print(f"wrote {exr} and {toml}")
    return 0


if __name__ == "__main__":
    # Blender passes its own arguments; the script's come after "--"
    arguments = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    sys.exit(main(arguments))
