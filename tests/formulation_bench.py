"""Time an AO pass against another formulation of its algorithm, on the same frame.

A standalone script (not a pytest module; timings stay out of the tests), run from the
checkout with the project's venv::

    .venv/bin/python tests/formulation_bench.py [--size 640x480] [--repeat 9]

Each formulation is the project's own shader with its sample loop (or its reads) written
another way: a copy of ``shaders/`` with the text replaced, built into a second pipeline on
the same context. Both pipelines render the default scene's frame; their AO passes are
timed alternating (``Pipeline.run_pass``, between two ``ctx.finish()``), ``--repeat`` times
after a warm-up each, at three sample counts; the medians, their ratio (formulation over
the project's pass) and the largest difference of the two visibilities are printed.

- kernel, "LearnOpenGL as written": the chapter's loop (TBN times the kernel offset, the
  full projection matrix, the position buffer read at the projected uv with ``texture``,
  ``smoothstep``'s range check), none of the project's handling of the background and the
  screen's edge (hence a small difference).
- hemisphere, tuned forms of the assignment's algorithm: the pixel's point rebuilt from the
  4-byte eye z; the weights as the rays' z (n.t = n.b = 0); a select for every
  ``continue``.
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

HEMISPHERE_LOOP = '''        float clip_w = -sz;
        if (!(clip_w > 0.0)) continue;  // behind the camera: unblocked
        vec2 clip_xy = cp + (ct * r.x + cb * r.y + cn * r.z);
        vec2 pixel = clip_xy * (half_size / clip_w) + half_size;
        if (!(pixel.x >= 0.0 && pixel.y >= 0.0 && pixel.x < screen_size.x
              && pixel.y < screen_size.y)) continue;  // off screen: unblocked'''
HEMISPHERE_SELECTS = '''        float clip_w = -sz;
        vec2 clip_xy = cp + (ct * r.x + cb * r.y + cn * r.z);
        vec2 pixel = clip_xy * (half_size / clip_w) + half_size;
        bool on = clip_w > 0.0 && pixel.x >= 0.0 && pixel.y >= 0.0 && pixel.x < screen_size.x
              && pixel.y < screen_size.y;'''
HEMISPHERE_OWN = '''        if (front_facing && ivec2(floor(pixel)) == texel) continue;
        float z = stored_z(pixel);
        if (z < 0.0 && sz < z) blocked_sum += w;'''
HEMISPHERE_OWN_SELECTS = '''        on = on && !(front_facing && ivec2(floor(pixel)) == texel);
        float z = stored_z(on ? pixel : vec2(texel) + 0.5);
        blocked_sum += (on && z < 0.0 && sz < z) ? w : 0.0;'''
P_READ = "    vec3 p = textureLod(position_buffer, uv, 0.0).xyz;"
P_FROM_Z = """    float pz = textureLod(view_z_buffer, uv, 0.0).r;
    vec2 ndc = uv * 2.0 - 1.0;
    vec3 p = vec3(-pz * (ndc.x + projection_xy.y) / projection_xy.x,
                  -pz * (ndc.y + projection_xy.w) / projection_xy.z, pz);"""


def kernel_as_written(text: str) -> str:
    start = text.index("    vec4 P = projection_xy;\n    vec2 cp = ")
    end = text.index(KERNEL_LOOP_END) + len(KERNEL_LOOP_END)
    return text[:start] + LEARNOPENGL + text[end:]


FORMULATIONS = {
    "kernel": {"LearnOpenGL as written": {"kernel.glsl": kernel_as_written}},
    "hemisphere": {
        "point from the eye z": {"hemisphere.glsl": lambda t: t.replace(P_READ, P_FROM_Z)},
        "weights as the rays' z": {"hemisphere.glsl": lambda t: t.replace(
            "float w = cosine_weighted ? nw.x * r.x + nw.y * r.y + nw.z * r.z : 1.0;",
            "float w = cosine_weighted ? r.z : 1.0;")},
        "selects for continue": {"hemisphere.glsl": lambda t: t.replace(
            HEMISPHERE_LOOP, HEMISPHERE_SELECTS).replace(HEMISPHERE_OWN,
                                                         HEMISPHERE_OWN_SELECTS)},
    },
}
COUNTS = (16, 32, 64)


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
    args = parser.parse_args()
    ctx = create_headless_context()
    scene = load_scene()
    original = programs.shader_dir
    print(f"default scene, {args.size[0]}x{args.size[1]}, {ctx.info['GL_RENDERER']}, "
          f"medians of {args.repeat}, alternating; ratio: the formulation over the pass")
    with ctx:
        for name, formulations in FORMULATIONS.items():
            spec = technique(name)
            base = Pipeline(ctx, scene, SSAOSettings(enabled=True, technique=name), args.size)
            for title, edits in formulations.items():
                folder = shader_copy(edits)
                programs.shader_dir = lambda folder=folder: folder
                other = Pipeline(ctx, scene, SSAOSettings(enabled=True, technique=name),
                                 args.size)
                cells = []
                for count in COUNTS:
                    settings = SSAOSettings(enabled=True, technique=name).with_values(
                        spec.parameters, **{spec.stepped: count})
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
                    diff = float(np.abs(base.read("visibility")
                                        - other.read("visibility")).max())
                    cells.append(f"{count}: {b:.1f} / {a:.1f} ms = {b / a:.2f} "
                                 f"(max diff {diff:.1e})")
                print(f"{name}, {title}: " + "; ".join(cells))
                other.release()
            base.release()
    ctx.release()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
