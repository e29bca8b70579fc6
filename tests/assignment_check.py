"""The assignment's departures, measured: each place where the inspector (or a way of
building the framework's scene) departs from the assignment's text, set against the
course's example images and the ray-traced truth.

A standalone script (not a pytest module), run from the checkout's venv::

    .venv/bin/python tests/assignment_check.py FRAMEWORK EXAMPLE [EXAMPLE ...]
        [--sets 8] [--truth-rays 1024] [--json FILE] [--markdown FILE]

FRAMEWORK is the framework's source folder (models/, textures/); each EXAMPLE a capture
of its window (``initialpos-radius0_1-rays50.png``, ``initialpos-ssao-on.png``, ...; its
name gives the radius and ray count, inspector/results/compare.py). For each example, at
the canvas's full size, every variant below is rendered with ``--sets`` random ray sets
(seeds 0..sets-1) and set against the example (the median RMSE over the sets, and its
ratio to the noise floor: the median RMSE between the pairs of the assignment's own sets,
the same floor for every row) and, for a visibility picture, against the ray-traced truth
of the scene as the framework builds it (``--truth-rays`` cosine rays a covered pixel,
from the float32 g-buffer: the scene itself, whatever a variant's g-buffer keeps).

Variants: "as the assignment" (every rule of the text, gl/techniques DEPARTURES), each departure
of the inspector's put back alone, all of them (the inspector's own rules); ways of building the
scene other than the framework's (crease-angle normals instead of the file's, the fighter not
turned); the distribution of the example's rays (cosine-weighted, the common swap of the
spherical angles, a cube's random points normalised) and the g-buffer's rounding (to nearest,
not toward zero), these last on the CPU twin (gl/techniques/hemisphere/twin.py, which is the GPU
pass to the bit). For a lit picture: its textures decoded from sRGB, with mipmaps, the float32
g-buffer, an ambient term.

Printed as a Markdown table per example, stamped with the machine, the commit and the
date; ``--json`` keeps every number, ``--markdown`` writes the tables to a file (the
documentation's docs/pages/assignment-results.md).
"""

from __future__ import annotations

import argparse
import copy
import datetime
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import tomllib

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from gl.context import create_headless_context  # noqa: E402
from gl.pipeline import Pipeline  # noqa: E402
from gl.references import raytraced_visibility  # noqa: E402
from gl.resources import scene_dir  # noqa: E402
from gl.scene.loading import parse_scene  # noqa: E402
from gl.settings import SSAOSettings  # noqa: E402
from gl.techniques import DEPARTURES, as_assignment, inspector_rules, technique  # noqa: E402
from gl.techniques.hemisphere.twin import hemisphere_visibility  # noqa: E402
from gl.twin.gbuffer import framework_normal, framework_position  # noqa: E402
from inspector.results.compare import (  # noqa: E402
    Errors,
    drawn_pixels,
    eight_bit,
    noise_floor,
    read_example,
)

SPEC = technique("hemisphere")


def pa4_data() -> dict:
    data = tomllib.loads((scene_dir() / "pa4.toml").read_text(encoding="utf-8"))
    data.pop("input")
    return data


def pa4_scene(folder: Path, change=None):
    """The framework's scene (scenes/pa4.toml), its TOML changed by ``change(data)``."""
    data = copy.deepcopy(pa4_data())
    if change is not None:
        change(data)
    return parse_scene(data, folder, prefix="pa4.toml: ", path=folder)


def _mesh(data) -> dict:
    return next(o for o in data["objects"] if o["type"] == "mesh")


def crease_normals(data) -> None:
    _mesh(data)["normals"] = "crease"


def fighter_not_turned(data) -> None:
    _mesh(data)["parts"].pop("fighter1")


def srgb_textures(data) -> None:
    _mesh(data)["texture_encoding"] = "srgb"


def mipmapped(data) -> None:
    _mesh(data)["mipmaps"] = True


def with_ambient(data) -> None:
    data["ambient"] = 0.35


# --- the rays an example may have been made with (each a (N, 3) unit set, z >= 0) --------
def uniform(n, rng):
    u, phi = rng.uniform(-1, 1, n), rng.uniform(0, 2 * np.pi, n)
    r = np.sqrt(1 - u * u)
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.abs(u)], axis=1)


def cosine(n, rng):
    u, phi = rng.random(n), rng.uniform(0, 2 * np.pi, n)
    r = np.sqrt(u)
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - u)], axis=1)


def angles_swapped(n, rng):
    """MathWorld's spherical angles with their roles swapped (theta = 2 pi u as the polar
    angle, z = |cos theta|): a student's createNewSSAORays of the framework's checkout."""
    theta, phi = 2 * np.pi * rng.random(n), np.arccos(2 * rng.random(n) - 1)
    return np.stack([np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi),
                     np.abs(np.cos(theta))], axis=1)


def cube_points(n, rng):
    """Random points of the half cube [-1, 1]^2 x [0, 1], normalised."""
    r = np.stack([rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(0, 1, n)], 1)
    return r / np.linalg.norm(r, axis=1, keepdims=True)


def stamp() -> str:
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "?"
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain"],
                           capture_output=True, text=True).stdout.strip()
    return (f"{platform.node()} ({platform.processor() or platform.machine()}, "
            f"{__import__('os').cpu_count()} cores), commit {commit}"
            f"{' with changes' if dirty else ''}, {datetime.date.today().isoformat()}")


class Renderer:
    """Pictures of scene variants with one headless context."""

    def __init__(self, size):
        self.ctx = create_headless_context()
        self.size = size

    def pictures(self, scene, settings_list, picture, extra=("position", "normal",
                                                            "material")):
        with self.ctx:
            pipeline = Pipeline(self.ctx, scene, settings_list[0], self.size)
            try:
                out, buffers = [], {}
                for i, s in enumerate(settings_list):
                    pipeline.settings = s
                    pipeline.render((picture, *extra), force=(i == 0))
                    out.append(pipeline.read(picture)[..., :3] if picture == "final"
                               else pipeline.read(picture))
                    if i == 0:
                        buffers = {b: pipeline.read(b) for b in extra}
                        buffers["projection"] = pipeline.last_frame.projection
            finally:
                pipeline.release()
        return out, buffers


def check(folder: Path, image: Path, sets: int, truth_rays: int, renderer_cache: dict):
    example = read_example(image)
    size = example.size
    renderer = renderer_cache.setdefault(size, Renderer(size))
    base = pa4_scene(folder)
    radius = example.radius or base.radius
    rays = example.ray_count or pa4_data()["ssao"]["hemisphere"]["ray_count"]
    start = as_assignment(SSAOSettings(enabled=example.ssao, radius=radius))
    start = start.with_values(SPEC.parameters, ray_count=rays)
    picture = example.picture
    reference = example.canvas.mean(axis=2) if picture == "visibility" else example.canvas

    def seeds(settings):
        return [settings.with_values(SPEC.parameters, seed=i) for i in range(sets)]

    t0 = time.perf_counter()
    assignment, buffers = renderer.pictures(base, seeds(start), picture)
    covered = buffers["position"][..., 2] != 0
    mask = covered | drawn_pixels(example, base.background)
    floor = noise_floor([eight_bit(p) for p in assignment], mask) if example.ssao else \
        noise_floor([eight_bit(assignment[0])] * 2, mask)
    truth = None
    if picture == "visibility":
        _, exact_buffers = renderer.pictures(base, [inspector_rules(start)], picture)
        truth = raytraced_visibility(base, base.camera, exact_buffers["position"][..., :3],
                                     exact_buffers["normal"][..., :3], radius, truth_rays)
    rows = []

    def row(name, pictures):
        errors = [Errors.of(eight_bit(p), reference, mask) for p in pictures]
        median = float(np.median([e.rmse for e in errors]))
        entry = {"variant": name, "rmse": median, "ratio": median / floor,
                 "bias": float(np.median([e.bias for e in errors]))}
        if truth is not None:
            t = [Errors.of(p, truth, covered) for p in pictures]
            entry["rmse_truth"] = float(np.median([e.rmse for e in t]))
            entry["bias_truth"] = float(np.median([e.bias for e in t]))
        rows.append(entry)
        print(f"  {name:48s} {median:.4f} ({median / floor:.2f}x)"
              + (f"  truth {entry['rmse_truth']:.4f}" if truth is not None else ""),
              flush=True)

    print(f"{image.name}: {example.where()}, radius {radius:g}, {rays} rays, floor "
          f"{floor:.4f}", flush=True)
    row("as the assignment", assignment)
    if example.ssao:
        for d in DEPARTURES:  # the inspector's way of this one alone
            s = d.inspector_way(start)
            random = SPEC.values(s).distribution == "uniform"
            pictures, _ = renderer.pictures(base, seeds(s) if random else [s], picture)
            row(f"but {d.short} (the inspector's)", pictures)
        own = inspector_rules(start)
        pictures, _ = renderer.pictures(base, [own], picture)
        row("the inspector's rules (all three)", pictures)
    for name, change in (("crease-angle normals, not the file's", crease_normals),
                         ("the fighter not turned", fighter_not_turned),
                         *((("textures decoded from sRGB", srgb_textures),
                            ("textures minified through mipmaps", mipmapped),
                            ("an ambient term (0.35)", with_ambient))
                           if picture == "final" else ())):
        pictures, _ = renderer.pictures(pa4_scene(folder, change), seeds(start)
                                        if example.ssao else [start], picture)
        row(name, pictures)
    if picture == "visibility":
        position, normal = buffers["position"][..., :3], buffers["normal"][..., :3]
        projection = buffers["projection"]
        for name, draw in (("rays cosine-distributed", cosine),
                           ("rays with the spherical angles swapped", angles_swapped),
                           ("rays a cube's random points normalised", cube_points),
                           ("rays uniform, other seeds (the twin: its check)", uniform)):
            pictures = [hemisphere_visibility(position, normal, projection,
                                              draw(rays, np.random.default_rng(100 + i)),
                                              radius, own_texel=False) for i in range(sets)]
            row(name, pictures)
        exact_position = exact_buffers["position"][..., :3]
        exact_normal = exact_buffers["normal"][..., :3]
        near_p = framework_position(exact_position, "nearest")
        near_n = np.where(covered[..., None], framework_normal(exact_normal, "nearest"), 0)
        pictures = [hemisphere_visibility(near_p, near_n, projection,
                                          uniform(rays, np.random.default_rng(200 + i)),
                                          radius, own_texel=False) for i in range(sets)]
        row("the g-buffer rounded to nearest, not toward zero", pictures)
    return {"image": image.name, "picture": picture, "ssao": example.ssao,
            "radius": radius, "rays": rays, "size": list(size), "noise_floor": floor,
            "rows": rows, "seconds": time.perf_counter() - t0}


def markdown(results: list[dict], stamp_text: str) -> str:
    out = [f"Measured by `tests/assignment_check.py` on {stamp_text}; llvmpipe. Each row: "
           "the median over its random ray sets of the RMSE against the example (and its "
           "ratio to the noise floor, the median RMSE between the pairs of the "
           "assignment's own sets) and, for a visibility picture, against the ray-traced "
           "truth.", ""]
    for r in results:
        what = "visibility" if r["picture"] == "visibility" else \
            f"lit, SSAO {'on' if r['ssao'] else 'off'}"
        out += [f"### {r['image']} ({what}, radius {r['radius']:g}, {r['rays']} rays, "
                f"{r['size'][0]}×{r['size'][1]}; noise floor {r['noise_floor']:.4f})", ""]
        truth = r["picture"] == "visibility"
        out.append("| variant | RMSE vs example | × floor | bias vs example |"
                   + (" RMSE vs truth | bias vs truth |" if truth else ""))
        out.append("|---|---|---|---|" + ("---|---|" if truth else ""))
        for row in r["rows"]:
            out.append(f"| {row['variant']} | {row['rmse']:.4f} | {row['ratio']:.2f} | "
                       f"{row['bias']:+.4f} |" + (f" {row['rmse_truth']:.4f} | "
                                                  f"{row['bias_truth']:+.4f} |" if truth
                                                  else ""))
        out.append("")
    return "\n".join(out)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("framework", type=Path)
    parser.add_argument("examples", type=Path, nargs="+")
    parser.add_argument("--sets", type=int, default=8)
    parser.add_argument("--truth-rays", type=int, default=1024)
    parser.add_argument("--json", type=Path)
    parser.add_argument("--markdown", type=Path)
    args = parser.parse_args()
    text = stamp()
    cache: dict = {}
    results = [check(args.framework, image, args.sets, args.truth_rays, cache)
               for image in args.examples]
    table = markdown(results, text)
    print(table)
    if args.json:
        args.json.write_text(json.dumps({"stamp": text, "results": results}, indent=2))
    if args.markdown:
        args.markdown.write_text(table + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
