"""Time an AO pass against another formulation of its algorithm, on the same frame.

A standalone script (not a pytest module; timings stay out of the tests), run from the
checkout with the project's venv::

    .venv/bin/python tests/formulation_bench.py [--size 640x480] [--repeat 9]
        [--techniques kernel,bitmask,hemisphere]

Each formulation is the project's own shader with its sample loop (or its reads) written
another way: a copy of ``shaders/`` with the text replaced, built into a second pipeline on
the same context. Both pipelines render the default scene's frame; their AO passes are
timed alternating (``Pipeline.run_pass``, between two ``ctx.finish()``), ``--repeat`` times
after a warm-up each, at three sample counts; the medians, their ratio (formulation over
the project's pass) and the largest difference of the two visibilities are printed.

- kernel, "LearnOpenGL as written": the chapter's loop (TBN times the kernel offset, the
  full projection matrix, the position buffer read at the projected uv with ``texture``,
  ``smoothstep``'s range check, a loop over the uniform offsets), none of the project's
  handling of the background and the screen's edge (hence a small difference).
- bitmask, "Therrien et al. as written": the published listing's per-step arithmetic on the
  same slices, steps and reads (GLSL's acos for the front and back horizons, the sectors
  set by start bit and span, 1 - bitCount / 32 per slice: every sector weighs the same,
  where the project's pass integrates the cosine-weighted sectors; hence a difference).
- hemisphere, the tuned pass of the assignment's algorithm (issue 21): the same rays, basis
  and selects, as a loop over the uniform rays, each read a ``texelFetch``; and the same
  loop with the project's reads.

Each project pass writes its samples out (a constant per ray, no loop) where these loop
over a uniform array: the formulations show what that is worth.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import tempfile
from pathlib import Path

import numpy as np

from gl import programs
from gl.context import create_headless_context
from gl.pipeline import Pipeline
from gl.scene.loading import load_scene
from gl.settings import SSAOSettings
from gl.techniques import technique
from inspector.commands.args import parse_size

SHADERS = Path(__file__).resolve().parent.parent / "shaders"

KERNEL_LOOP_END = "    visibility = clamp(1.0 - occlusion / count, 0.0, 1.0);"
LEARNOPENGL = """    // LearnOpenGL's SSAO chapter, as it is written
    vec4 P = projection_xy;
    mat4 projection = mat4(vec4(P.x, 0.0, 0.0, 0.0), vec4(0.0, P.z, 0.0, 0.0),
                           vec4(P.y, P.w, -1.0, -1.0), vec4(0.0, 0.0, -0.2, 0.0));
    mat3 TBN = mat3(t, bt, n);
    float occlusion = 0.0;
    for (int i = 0; i < SAMPLE_SLOTS; ++i) {
        vec3 samplePos = TBN * offsets[i];
        samplePos = p + samplePos * radius;
        vec4 offset = vec4(samplePos, 1.0);
        offset = projection * offset;
        offset.xyz /= offset.w;
        offset.xyz = offset.xyz * 0.5 + 0.5;
        float sampleDepth = texture(position_buffer, offset.xy).z;
        float rangeCheck = smoothstep(0.0, 1.0, radius / abs(p.z - sampleDepth));
        occlusion += (sampleDepth >= samplePos.z + bias ? 1.0 : 0.0) * rangeCheck;
    }
    float count = float(SAMPLE_COUNT);
    // (the project's inputs stay declared and read: the pass sets them)
    visibility = 1.0 - occlusion / count + 0.0 * texture(view_z_buffer, vec2(0.5)).r
                 + 0.0 * screen_size.x;
"""

RAYS_WRITTEN_OUT = """#if defined DYNAMIC_RAYS
    for (int i = 0; i < RAY_SLOTS; ++i) {
        if (i >= ray_count) break;
        ray_sample(rays[i], f, weight_sum, blocked_sum);
    }
#else"""
RAYS_LOOP = """    // a loop over the uniform array of rays, as a pass of the algorithm is written
    for (int i = 0; i < RAY_SLOTS; ++i) {
        ray_sample(rays[i], f, weight_sum, blocked_sum);
    }
#if 0"""
RAY_READ = "    float z = stored_z(on ? pixel : vec2(f.texel) + 0.5);"
RAY_TEXEL_FETCH = ("    float z = texelFetch(view_z_buffer, on ? ivec2(floor(pixel)) : f.texel,"
                   " 0).r;")


def kernel_as_written(text: str) -> str:
    start = text.index("    KernelFrame f;\n")
    end = text.index(KERNEL_LOOP_END) + len(KERNEL_LOOP_END)
    return text[:start] + LEARNOPENGL + text[end:]


BITMASK_SLICE_START = "        uint mask = 0u;\n"
BITMASK_SLICE_END = "        total_sum += whole;\n"
THERRIEN = """
        // Therrien, Levesque, Gilet 2023 as their listing writes it: per step, the
        // front and back horizon angles by acos, mapped to [0, 1] across the normal's
        // half circle, the sectors between them set (start bit, ceil of the span); per
        // slice, 1 - the set bits' count / 32 (every sector weighs the same)
        uint occlusion = 0u;
        for (int side = 0; side < 2; ++side) {
            float sgn = side == 0 ? -1.0 : 1.0;
            for (int j = 0; j < STEP_SLOTS; ++j) {
                float reach = step_reach(j, px.pixel_radius);
                vec2 s = step_position(centre, reach * sgn * d);
                float zs = side == 0 ? z_minus[j] : z_plus[j];
                vec3 e = step_way(s, zs, p);
                float len = length(e);
                bool counts = reach <= (side == 0 ? limit_minus : limit_plus) && zs < 0.0
                    && len > 0.0 && len <= radius;
                vec2 fb = vec2(dot(e / len, v), dot(normalize(e - v * thickness), v));
                fb = acos(clamp(fb, -1.0, 1.0));
                fb = clamp((sgn * fb - gamma + HALF_PI) / PI, 0.0, 1.0);
                float lo = min(fb.x, fb.y);
                float hi = max(fb.x, fb.y);
                uint start = uint(lo * 32.0);
                uint span = uint(ceil((hi - lo) * 32.0));
                uint bits = span > 0u ? (0xFFFFFFFFu >> (32u - span)) << start : 0u;
                occlusion |= counts ? bits : 0u;
            }
        }
        // bitCount (GLSL 4.00) as the listing's GLSL 3.3 ports write it
        uint c = occlusion - ((occlusion >> 1u) & 0x55555555u);
        c = (c & 0x33333333u) + ((c >> 2u) & 0x33333333u);
        c = (((c + (c >> 4u)) & 0x0F0F0F0Fu) * 0x01010101u) >> 24u;
        visible_sum += 1.0 - float(c) / 32.0;
        total_sum += 1.0;
"""


def bitmask_as_written(text: str) -> str:
    start = text.index(BITMASK_SLICE_START)
    end = text.index(BITMASK_SLICE_END) + len(BITMASK_SLICE_END)
    return text[:start] + THERRIEN + text[end:]


def rays_looped(text: str) -> str:
    return text.replace(RAYS_WRITTEN_OUT, RAYS_LOOP)


FORMULATIONS = {
    "kernel": {"LearnOpenGL as written": {"kernel/kernel.glsl": kernel_as_written}},
    "bitmask": {"Therrien et al. as written": {"bitmask/bitmask.glsl": bitmask_as_written}},
    "hemisphere": {
        # the tuned pass of the assignment's algorithm: the same rays and basis,
        # a select per ray, a loop over the uniform rays, each read a texelFetch
        "loop over the uniform rays, texelFetch reads": {"hemisphere/hemisphere.glsl": lambda t: (
            rays_looped(t).replace(RAY_READ, RAY_TEXEL_FETCH))},
        "loop over the uniform rays": {"hemisphere/hemisphere.glsl": rays_looped},
    },
}
# the settings each technique is timed at: three sample counts
POINTS = {
    "kernel": [{"samples": n} for n in (16, 32, 64)],
    "bitmask": [{"slices": s, "steps": k} for s, k in ((1, 2), (3, 3), (4, 8))],
    "hemisphere": [{"ray_count": n} for n in (16, 32, 64)],
}


def shader_copy(edits: dict) -> Path:
    folder = Path(tempfile.mkdtemp()) / "shaders"
    shutil.copytree(SHADERS, folder)
    for name, edit in edits.items():
        path = folder / name
        text = path.read_text()
        changed = edit(text)
        if changed == text:
            raise SystemExit(f"{name}: the formulation's edit no longer applies")
        path.write_text(changed)
    return folder


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=parse_size, default=(640, 480))
    parser.add_argument("--repeat", type=int, default=9)
    parser.add_argument("--techniques", default=",".join(FORMULATIONS),
                        help="which passes, comma-separated (default: all of them)")
    args = parser.parse_args()
    chosen = [t for t in args.techniques.split(",") if t]
    unknown = sorted(set(chosen) - set(FORMULATIONS))
    if unknown:
        parser.error(f"no formulations for {', '.join(unknown)} (there are: "
                     f"{', '.join(FORMULATIONS)})")
    ctx = create_headless_context()
    scene = load_scene()
    original = programs.shader_dir
    print(f"default scene, {args.size[0]}x{args.size[1]}, {ctx.info['GL_RENDERER']}, "
          f"medians of {args.repeat}, alternating; ratio: the formulation over the pass")
    with ctx:
        for name in chosen:
            formulations = FORMULATIONS[name]
            spec = technique(name)
            base = Pipeline(ctx, scene, SSAOSettings(enabled=True, technique=name), args.size)
            for title, edits in formulations.items():
                folder = shader_copy(edits)
                programs.shader_dir = lambda folder=folder: folder
                other = Pipeline(ctx, scene, SSAOSettings(enabled=True, technique=name),
                                 args.size)
                cells = []
                for point in POINTS[name]:
                    settings = SSAOSettings(enabled=True, technique=name).with_values(
                        spec.parameters, **point)
                    label = spec.point_tag(spec.values(settings))
                    for p, folder_now in ((base, None), (other, folder)):
                        programs.shader_dir = original if folder_now is None else \
                            (lambda f=folder_now: f)
                        p.settings = settings
                        p.render(("final",), force=True)  # builds its program
                    programs.shader_dir = original
                    times = {"pass": [], "other": []}
                    for i in range(args.repeat + 1):
                        for key, p in (("pass", base), ("other", other)):
                            ms = p.run_pass(p.ambient_pass, p.last_frame, set(p.textures))
                            if i:
                                times[key].append(ms)
                    a, b = (statistics.median(times[k]) for k in ("pass", "other"))
                    ours, theirs = base.read("visibility"), other.read("visibility")
                    covered = base.read("position")[..., 2] != 0
                    diff = np.abs(ours - theirs)
                    cells.append(f"{label}: {b:.1f} / {a:.1f} ms = {b / a:.2f} "
                                 f"(max diff {float(diff.max()):.1e}, mean "
                                 f"{float(diff[covered].mean()):.1e})")
                print(f"{name}, {title}: " + "; ".join(cells))
                other.release()
            base.release()
    ctx.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
