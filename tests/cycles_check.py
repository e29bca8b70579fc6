"""Check the project's ray-traced AO truth against Blender Cycles' ambient-occlusion pass.

A standalone script (not a pytest module), run from the checkout in a venv of its own:
bpy (Blender 4.5 as a Python module, about 400 MB) pins numpy 1.x, which the project's
venv must not get::

    python3.11 -m venv .venv-blender
    .venv-blender/bin/pip install -e ".[embree]" "bpy<5" OpenEXR
    .venv-blender/bin/python tests/cycles_check.py SCENE [SCENE ...] [--size 320x240]
        [--radius 0.1] [--spp 1024] [--rays 1024] [--out DIR]

SCENE is anything ``gl.scene.loading.load_scene`` reads (a .toml scene, or a mesh file:
.obj, .ply, .stl, .glb, ...). For each scene:

- The project's side: the g-buffer is rendered headless (EGL) at ``--size`` with the
  scene's camera, and ``gl.references.raytraced_visibility`` casts ``--rays`` Fibonacci
  rays per covered pixel, cosine-weighted, as segments of length ``--radius``.
- Blender's side (bpy, Blender 4.5 as a Python module): one mesh made of every world-space
  triangle of the scene, three corners each, with the project's corner normals as its
  custom normals (so both sides shade with the same normals); a perspective camera
  at the scene camera's eye, looking at its target with its up, vertical sensor fit with
  the scene's vertical fov, its near and far as clip start and end; the same resolution,
  pixel aspect 1. Cycles renders the AO pass with:

  * ``world.light_settings.distance = radius``: the AO distance, which Cycles uses for the
    AO pass whether or not fast GI is on (fast GI is off here);
  * ``samples = spp``, adaptive sampling off (it would stop on the combined pass's noise),
    denoising off, ``max_bounces = 0``, a black world and no lights (nothing else to
    trace), ``filter_width = 0.01`` (the minimum: every sample at its pixel's centre, as
    the g-buffer's rasterisation samples it);
  * ``shadow_terminator_geometry_offset = 0``: AO rays start on the flat triangle, as the
    truth's do, not on Cycles' smoothed surface above it.

  Cycles casts cosine-distributed rays about the shading normal from the camera ray's
  first hit, the rays below the geometric surface counting as blocked: the quantity the
  truth estimates with cosine weighting. The pass is written as 32-bit float multilayer
  OpenEXR (channel ``<view layer>.AO.R``, first row at the top) and read back with the
  ``OpenEXR`` package.

Compared over the pixels the g-buffer covers (gl/estimate.py ``covered_pixels``):
``rmse = sqrt(mean((cycles - truth)^2))`` and ``bias = mean(cycles - truth)`` (negative:
Cycles sees more occlusion).

Cycles shades every face as double-sided (a back face's normal is turned toward the viewer), as
the project does with a mesh file's faces and a double-sided glTF material
(docs/pages/scene-files.md, "Back faces"). Cycles' AO rays start on the surface and skip only
their own triangle: a model made of coincident twin layers (a double-sided sheet as two opposite
triangles at one place) would have about half of them blocked by the twin; the loader draws such
twins once (a note says so), so both sides trace the same single layer.

Written into ``--out`` (default /tmp/cycles_check) per scene ``<name>``: ``<name>_truth.png``
and ``<name>_cycles.png`` (the AO, background tinted blue), ``<name>_diff_x10.png`` (the
absolute difference times 10, clipped), ``<name>_cycles.exr`` and ``<name>_cycles.log``
(Blender's own output). Exit status 2, with one line, when bpy or OpenEXR is not
installed.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import math
import os
import sys
from pathlib import Path

import numpy as np
from PIL import Image

from gl.context import create_headless_context
from gl.estimate import covered_pixels
from gl.pipeline import Pipeline
from gl.references import TRUTH_RAYS, raytraced_visibility
from gl.scene.loading import load_scene
from gl.scene.model import Scene
from gl.settings import SSAOSettings

BACKGROUND_RGB = (70, 90, 130)  # uncovered pixels in the PNGs
DIFF_SCALE = 10.0


# --- the project's side ------------------------------------------------------------------
def project_truth(scene: Scene, size: tuple[int, int], radius: float,
                  rays: int) -> tuple[np.ndarray, ...]:
    """(truth (H, W) float32, covered (H, W) bool, the eye-space position and normal
    (H, W, 3)), top row first."""
    ctx = create_headless_context()
    try:
        with ctx:
            pipeline = Pipeline(ctx, scene, SSAOSettings(radius=radius), size)
            try:
                pipeline.render(("position", "normal"), force=True)
                position = pipeline.read("position")
                normal = pipeline.read("normal")
            finally:
                pipeline.release()
    finally:
        ctx.release()
    truth = raytraced_visibility(scene, scene.camera, position, normal, radius, rays=rays,
                                 cosine=True)
    return truth, covered_pixels(position, normal), position[..., :3], normal[..., :3]


# --- Blender's side ----------------------------------------------------------------------
@contextlib.contextmanager
def stdout_to(path: Path):
    """Append what goes to file descriptors 1 and 2 (Blender's C code writes there) to
    ``path``."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(path, "a") as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            yield
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def blender_mesh(bpy, scene: Scene):
    """One mesh of all the scene's world-space triangles, three corners each (one vertex
    and one loop per corner, in order), with the project's corner normals as Blender 4.5's
    "free" custom normals: a float corner attribute ``custom_normal``, used as it is (the
    older ``normals_split_custom_set`` encodes them in 16 bits, off by up to 0.3 degrees).
    A zero normal (a degenerate triangle: no covered pixel) gets its face's normal."""
    positions = np.concatenate([o.positions for o in scene.objects])
    normals = np.concatenate([o.normals for o in scene.objects])
    corners = len(positions)
    faces = positions.reshape(-1, 3, 3)
    face = np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0])
    length = np.linalg.norm(face, axis=1, keepdims=True)
    face = np.where(length > 0, face / np.where(length > 0, length, 1.0), (0.0, 0.0, 1.0))
    usable = np.linalg.norm(normals, axis=1) > 0.5
    normals = np.where(usable[:, None], normals, np.repeat(face, 3, axis=0))
    mesh = bpy.data.meshes.new("scene")
    mesh.from_pydata(positions.tolist(), [], np.arange(corners).reshape(-1, 3).tolist(),
                     shade_flat=False)
    attribute = mesh.attributes.new("custom_normal", "FLOAT_VECTOR", "CORNER")
    attribute.data.foreach_set("vector", normals.astype(np.float32).ravel())
    mesh.update()
    got = np.empty(corners * 3, dtype=np.float32)
    mesh.corner_normals.foreach_get("vector", got)
    dots = np.einsum("ij,ij->i", got.reshape(-1, 3), normals)
    worst = math.degrees(math.acos(min(1.0, float(dots.min()))))
    if mesh.normals_domain != "CORNER" or worst > 0.1:
        print(f"  warning: Blender's corner normals ({mesh.normals_domain} domain) differ "
              f"from the project's by up to {worst:.3f} degrees", flush=True)
    return mesh


def blender_scene(scene: Scene, size: tuple[int, int], radius: float, spp: int, log: Path):
    """A Blender scene of the project's triangles, corner normals and camera, set up for
    Cycles' AO pass (see the module's docstring); returns its view layer."""
    import bpy
    from mathutils import Matrix

    log.unlink(missing_ok=True)
    with stdout_to(log):
        bpy.ops.wm.read_factory_settings(use_empty=True)
    bscene = bpy.context.scene

    obj = bpy.data.objects.new("scene", blender_mesh(bpy, scene))
    obj.shadow_terminator_geometry_offset = 0.0
    bscene.collection.objects.link(obj)

    cam = scene.camera
    data = bpy.data.cameras.new("camera")
    data.type = "PERSP"
    data.sensor_fit = "VERTICAL"
    data.sensor_height = 24.0
    data.lens = data.sensor_height / 2.0 / math.tan(math.radians(cam.fov) / 2.0)
    data.shift_x = data.shift_y = 0.0
    data.clip_start, data.clip_end = cam.near, cam.far
    camera = bpy.data.objects.new("camera", data)
    # eye to world: columns right, up, back (-forward), eye; Blender looks down local -z
    camera.matrix_world = Matrix(np.linalg.inv(cam.view()).tolist())
    bscene.collection.objects.link(camera)
    bscene.camera = camera

    world = bscene.world or bpy.data.worlds.new("world")
    bscene.world = world
    world.use_nodes = False
    world.color = (0.0, 0.0, 0.0)  # no background light to sample
    world.light_settings.distance = radius

    render = bscene.render
    render.engine = "CYCLES"
    render.resolution_x, render.resolution_y = size
    render.resolution_percentage = 100
    render.pixel_aspect_x = render.pixel_aspect_y = 1.0
    render.use_border = False
    render.film_transparent = False
    cycles = bscene.cycles
    cycles.device = "CPU"
    cycles.samples = spp
    cycles.use_adaptive_sampling = False
    cycles.use_denoising = False
    cycles.time_limit = 0.0
    cycles.filter_width = 0.01
    cycles.max_bounces = 0
    cycles.use_fast_gi = False
    cycles.seed = 0
    layer = bscene.view_layers[0]
    layer.use_pass_ambient_occlusion = True
    layer.use_pass_normal = True  # to check that both sides see the same surfaces
    layer.use_pass_z = True
    return layer


def cycles_ao(scene: Scene, size: tuple[int, int], radius: float, spp: int,
              exr: Path, log: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cycles' AO pass (H, W) float32, its normal pass (H, W, 3, world space) and its depth
    pass (H, W, distance along the view axis), top row first."""
    import bpy
    import OpenEXR

    layer = blender_scene(scene, size, radius, spp, log)
    render = bpy.context.scene.render
    settings = render.image_settings
    settings.file_format = "OPEN_EXR_MULTILAYER"
    settings.color_depth = "32"
    settings.exr_codec = "ZIP"
    render.use_file_extension = False
    render.filepath = str(exr)
    with stdout_to(log):
        bpy.ops.render.render(write_still=True)

    channel = f"{layer.name}.AO.R"
    part = OpenEXR.File(str(exr), separate_channels=True).parts[0]
    channels = part.channels
    samples = part.header.get(f"cycles.{layer.name}.samples")
    if samples is not None and int(samples) != spp:
        print(f"  warning: Cycles took {samples} samples per pixel, not {spp}", flush=True)
    if channel not in channels:
        raise RuntimeError(f"{exr}: no channel {channel!r} (has {', '.join(sorted(channels))})")
    ao = np.asarray(channels[channel].pixels, dtype=np.float32)
    if ao.shape != (size[1], size[0]):
        raise RuntimeError(f"{exr}: {ao.shape[1]}x{ao.shape[0]}, expected {size[0]}x{size[1]}")
    normal = np.stack([np.asarray(channels[f"{layer.name}.Normal.{c}"].pixels, np.float64)
                       for c in "XYZ"], axis=-1)
    depth = np.asarray(channels[f"{layer.name}.Depth.Z"].pixels, dtype=np.float64)
    return ao, normal, depth


# --- comparing ---------------------------------------------------------------------------
def picture(values: np.ndarray, covered: np.ndarray) -> Image.Image:
    grey = (np.clip(values, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    rgb = np.repeat(grey[..., None], 3, axis=2)
    rgb[~covered] = BACKGROUND_RGB
    return Image.fromarray(rgb, "RGB")


def check(path: Path, size: tuple[int, int], radius: float, spp: int, rays: int,
          out: Path) -> None:
    scene = load_scene(path)
    name = path.name
    truth, covered, position, normal = project_truth(scene, size, radius, rays)
    ao, cycles_normal, cycles_depth = cycles_ao(scene, size, radius, spp,
                                                out / f"{name}_cycles.exr",
                                                out / f"{name}_cycles.log")
    to_world = np.linalg.inv(scene.camera.view())[:3, :3]
    ours = normal.astype(np.float64) @ to_world.T
    agree = np.einsum("ijk,ijk->ij", ours, cycles_normal)[covered] > math.cos(math.radians(1))
    depth_agree = np.abs(cycles_depth + position[..., 2])[covered] <= 1e-4 * cycles_depth[
        covered]
    diff = (ao.astype(np.float64) - truth)[covered]
    n = int(covered.sum())
    rmse = math.sqrt(float(np.mean(diff**2))) if n else math.nan
    bias = round(float(np.mean(diff)), 4) + 0.0 if n else math.nan  # no "-0.0000"
    picture(truth, covered).save(out / f"{name}_truth.png")
    picture(ao, covered).save(out / f"{name}_cycles.png")
    picture(np.abs(ao - truth) * DIFF_SCALE, covered).save(out / f"{name}_diff_x10.png")
    w, h = size
    print(f"scene {name} {w}x{h} radius {radius:g} spp {spp}: rmse {rmse:.4f} "
          f"bias {bias:.4f} over {n} pixels (the same surface: normals within 1 degree "
          f"at {np.mean(agree):.2%}, depth within 1e-4 at {np.mean(depth_agree):.2%})",
          flush=True)


def parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WxH, got {text!r}") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("scenes", nargs="+", type=Path, metavar="SCENE")
    parser.add_argument("--size", type=parse_size, default=(320, 240), metavar="WxH")
    parser.add_argument("--radius", type=float, default=0.1)
    parser.add_argument("--spp", type=int, default=1024, help="Cycles samples per pixel")
    parser.add_argument("--rays", type=int, default=TRUTH_RAYS,
                        help="the truth's rays per pixel")
    parser.add_argument("--out", type=Path, default=Path("/tmp/cycles_check"), metavar="DIR")
    args = parser.parse_args(argv)
    if not args.radius > 0 or args.spp < 1 or args.rays < 1:
        parser.error("--radius must be positive, --spp and --rays at least 1")
    for module, hint in (("bpy", "pip install 'bpy<5'"), ("OpenEXR", "pip install OpenEXR")):
        if importlib.util.find_spec(module) is None:
            print(f"cycles_check: {module} is not installed ({hint} into the venv)",
                  file=sys.stderr)
            return 2
    args.out.mkdir(parents=True, exist_ok=True)
    for path in args.scenes:
        check(path, args.size, args.radius, args.spp, args.rays, args.out)
    print(f"pictures in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
