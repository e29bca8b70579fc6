"""--shader FILE: the user's shader as a technique of its own in the pipeline (its layout
pass run only when it reads it), render's diagnosis against the assignment's reference,
and --rays-file for it and the hemisphere pass."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import numpy as np
import pytest

from gl.pipeline import Pipeline
from gl.techniques import make_settings, unregister
from gl.user.shader import read_user_shader
from gl.user.technique import reference_settings, register_user_shader, technique_name

from .conftest import ROOT

SHADERS = ROOT / "tests" / "shaders"
pytestmark = pytest.mark.gl


def _ran(report) -> set[str]:
    return set(re.findall(r"(\w+) \d+\.\d+ ms", report.summary().split("not run")[0]))


@pytest.mark.parametrize(("name", "layout"), [("assignment_correct.fp", "framework_layout"),
                                              ("engine_correct.glsl", None)])
def test_the_users_pass_runs_in_the_pipeline_with_only_the_layout_it_reads(
        ctx, default_scene, user_shaders, name, layout):
    spec = user_shaders(SHADERS / name)
    settings = make_settings(spec.name, enabled=True, ray_count=32)
    pipeline = Pipeline(ctx, default_scene, settings, (160, 120))
    try:
        ran = _ran(pipeline.render(("visibility",), force=True))
        assert f"user_{spec.name}" in ran
        # the engine shader reads no ViewDepth: its layout does not run
        assert ("framework_layout" in ran) == (layout == "framework_layout")
        assert "engine_layout" not in ran
        ours = pipeline.read("visibility")
        covered = pipeline.read("position")[..., 2] != 0
        pipeline.settings = reference_settings(settings)
        pipeline.pattern_override = {"rays": pipeline.last_frame.pattern["rays"]}
        assert not {"framework_layout", f"user_{spec.name}"} & _ran(
            pipeline.render(("visibility",), force=True))  # the hemisphere alone
        reference = pipeline.read("visibility")
    finally:
        pipeline.release()
    assert (ours[~covered] == 1.0).all()  # its own background pixels: white
    diff = (ours - reference)[covered]
    # a correct shader differs from the reference only by its frame about the normal
    assert np.sqrt(np.mean(diff ** 2)) < 0.02 and abs(diff.mean()) < 0.005


def test_a_technique_is_named_after_its_file(tmp_path):
    for stem, name in (("ssao", "ssao"), ("my-ssao v2", "my_ssao_v2"),
                       ("hemisphere", "hemisphere_yours"), ("2pass", "shader_2pass")):
        path = tmp_path / f"{stem}.fp"
        path.write_text((SHADERS / "assignment_correct.fp").read_text())
        assert technique_name(read_user_shader(path)) == name


def _render(*args):
    return subprocess.run([sys.executable, "-m", "inspector", "render", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_render_shader_writes_the_users_pictures_and_its_diagnosis(tmp_path):
    out = tmp_path / "out"
    result = _render("--shader", SHADERS / "no_cosine.fp", "--size", "160x120", "--out", out)
    assert result.returncode == 0, result.stderr
    names = sorted(p.name for p in out.iterdir())
    assert "visibility_radius0_1_no_cosine_rays64.png" in names
    assert "reference_radius0_1_no_cosine_rays64.png" in names
    assert "minus_reference_radius0_1_no_cosine_rays64.png" in names
    assert "64 fibonacci rays into no_cosine.fp" in result.stdout
    rmse = float(re.search(r"against the assignment's reference .*?RMSE (\d\.\d+)",
                           result.stdout).group(1))
    assert rmse > 0.02  # the unweighted mean is not the reference's weighted one
    assert "worst pixels" in result.stdout
    # set against the floor (the reference with its frame turned): a systematic bias
    assert "no_cosine.fp: an RMSE within the floor but a bias of" in result.stdout or \
        "no_cosine.fp: beyond the floor" in result.stdout
    correct = _render("--shader", SHADERS / "assignment_correct.fp", "--size", "160x120",
                      "--out", tmp_path / "correct")
    assert "assignment_correct.fp: within the floor" in correct.stdout, correct.stdout


def test_a_shader_of_neither_contract_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.fp"
    bad.write_text("void main() { gl_Position = vec4(0.0); }\n")
    result = _render("--shader", bad, "--out", tmp_path / "o")
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "vertex shader" in result.stderr
    assert not (tmp_path / "o").exists()


def test_rays_file_feeds_the_hemisphere_pass_and_is_checked(tmp_path):
    rng = np.random.default_rng(5)
    rays = rng.normal(size=(40, 3))
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)
    rays[:, 2] = np.abs(rays[:, 2])
    text = tmp_path / "rays.txt"
    text.write_text("# my rays\n" + "\n".join(f"{x:.9f}, {y:.9f}, {z:.9f}" for x, y, z in rays))
    out = tmp_path / "out"
    result = _render("--rays-file", text, "--size", "96x72", "--npz", "--out", out)
    assert result.returncode == 0, result.stderr
    stored = np.load(next(out.glob("*.npz")))["rays"]
    np.testing.assert_allclose(stored, rays, atol=1e-8)
    # the files and the lines name the file's rays, not the settings' 64
    assert sorted(p.name for p in out.glob("visibility_*")) == \
        ["visibility_radius0_1_rays40_rays.png"]
    assert "96x72, 40 rays from rays.txt, radius" in result.stdout
    assert "fibonacci" not in result.stdout
    # a full-sphere set still runs, and is named
    rays[:12, 2] *= -1
    np.save(tmp_path / "sphere.npy", rays)
    result = _render("--rays-file", tmp_path / "sphere.npy", "--size", "96x72",
                     "--out", tmp_path / "o2")
    assert result.returncode == 0
    assert "12 of 40 rays point below" in result.stderr
    # not for a technique without rays
    result = _render("--rays-file", text, "--technique", "gtao", "--out", tmp_path / "o3")
    assert result.returncode == 2 and "--rays-file" in result.stderr


def test_bench_measures_the_users_shader_beside_the_chosen(tmp_path):
    out = tmp_path / "bench.json"
    result = subprocess.run(
        [sys.executable, "-m", "inspector", "bench", "--shader", str(SHADERS / "no_cosine.fp"),
         "--techniques", "hemisphere", "--rays", "8,32", "--distributions", "uniform",
         "--interleave", "off", "--size", "64x48", "--repeat", "1", "--truth-rays", "32",
         "--converged-rays", "128", "--json", str(out), "--plot", str(tmp_path / "p.png")],
        capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stderr
    records = json.loads(out.read_text())["records"]
    assert [(r["technique"], r["rays"]) for r in records] == [
        ("hemisphere", 8), ("hemisphere", 32), ("no_cosine", 8), ("no_cosine", 32)]
    ours = [r for r in records if r["technique"] == "no_cosine"]
    assert all(r["ssao_ms"] > 0 and 0 < r["rmse_raytraced"] < 0.5 for r in ours)
    assert (tmp_path / "p.png").stat().st_size > 10_000


@pytest.mark.parametrize(("name", "mistakes"), [("assignment_correct.fp", False),
                                                ("eye_space_rays.fp", True)])
def test_each_rays_verdict_comes_from_the_users_shader_alone(ctx, default_scene, user_shaders,
                                                             name, mistakes):
    """Each ray's verdict: the user's shader with that ray alone at the pixel; a correct
    shader's verdicts weighted by their cosines give its own value, agree with the
    reference at its best turn, and the pixel's value is drawn back."""
    from gl.user.inspect import best_turn, ray_verdicts

    spec = user_shaders(SHADERS / name)
    settings = make_settings(spec.name, enabled=True, ray_count=48, distribution="uniform")
    pipeline = Pipeline(ctx, default_scene, settings, (320, 240))
    try:
        pipeline.render(("visibility",), force=True)
        before = pipeline.read("visibility")
        rows, cols = np.nonzero((before > 0.3) & (before < 0.7))
        pixel = (int(cols[len(cols) // 2]), int(rows[len(rows) // 2]))
        verdicts = ray_verdicts(pipeline, pixel)
        np.testing.assert_array_equal(pipeline.read("visibility"), before)
        frame = pipeline.last_frame
        rays = frame.pattern["rays"]
        match = best_turn(pipeline.read("position"), pipeline.read("normal"),
                          frame.projection, pixel, rays, settings.radius, verdicts)
    finally:
        pipeline.release()
    assert set(np.unique(verdicts)) <= {0.0, 1.0} and len(verdicts) == 48
    if not mistakes:
        weight = rays[:, 2]
        assert abs((verdicts * weight).sum() / weight.sum() - before[pixel[1], pixel[0]]) < 1e-5
        assert len(match.disagree) == 0
    else:  # its rays are not turned into the normal's frame: no turn makes them agree
        assert len(match.disagree) >= 3
    assert match.text().startswith(f"{len(match.disagree)} of 48 rays disagree")


def test_render_inspect_prints_a_row_per_ray(tmp_path):
    result = _render("--shader", SHADERS / "assignment_correct.fp", "--rays", "12",
                     "--size", "160x120", "--inspect", "80,70", "--out", tmp_path / "o")
    assert result.returncode == 0, result.stderr
    rows = re.findall(r"^\s*(\d+)  (\d\.\d{3})  (open|blocked)", result.stdout, re.MULTILINE)
    assert [int(r[0]) for r in rows] == list(range(12))
    assert "0 of 12 rays disagree" in result.stdout
    bad = _render("--rays", "12", "--inspect", "80,70", "--out", tmp_path / "o2")
    assert bad.returncode == 2 and "--inspect needs --shader" in bad.stderr


def test_bench_one_ray_runs_of_100_rays_at_the_frameworks_size(benchmark, ctx, default_scene,
                                                             user_shaders):
    """The pixel inspector's cost for a user's shader: 100 rays, each alone, at one pixel
    of a 1280x962 frame (the framework's canvas). Timed only with --benchmark-enable (the
    suite runs it once, for its result)."""
    from gl.user.inspect import ray_verdicts

    spec = user_shaders(SHADERS / "assignment_correct.fp")
    settings = make_settings(spec.name, enabled=True, ray_count=100, distribution="uniform")
    pipeline = Pipeline(ctx, default_scene, settings, (1280, 962))
    try:
        pipeline.render(("visibility",), force=True)
        verdicts = benchmark(ray_verdicts, pipeline, (640, 481))
    finally:
        pipeline.release()
    assert verdicts.shape == (100,)


def test_a_saved_shader_is_read_again_and_a_broken_save_keeps_the_last_good(
        ctx, default_scene, tmp_path):
    """Pipeline.reload_shaders reads the user's file again: a save that still compiles
    reruns it, one that does not keeps the last good program and says why on the file's
    own lines."""
    path = tmp_path / "mine.fp"
    good = (SHADERS / "assignment_correct.fp").read_text()
    path.write_text(good)
    spec = register_user_shader(read_user_shader(path))
    try:
        pipeline = Pipeline(ctx, default_scene,
                            make_settings(spec.name, enabled=True, ray_count=16), (96, 72))
        try:
            pipeline.render(("visibility",), force=True)
            first = pipeline.read("visibility")
            # a save that turns every pixel to a constant
            path.write_text(good.replace("gl_FragColor = vec4(v, v, v, 1.0);",
                                         "gl_FragColor = vec4(0.25);"))
            assert pipeline.reload_shaders() == {}
            pipeline.render(("visibility",))
            assert np.allclose(pipeline.read("visibility")[first < 1.0], 0.25)
            # a save that does not compile: its error on its own line, the last good stays
            lines = good.splitlines()
            broken = next(i for i, s in enumerate(lines) if "float open" in s) + 1
            lines[broken - 1] = "    float open = ;"
            path.write_text("\n".join(lines) + "\n")
            failures = pipeline.reload_shaders()
            assert list(failures) == [f"user_{spec.name}"]
            assert failures[f"user_{spec.name}"].startswith(f"mine.fp:{broken}:")
            pipeline.render(("visibility",), force=True)
            assert np.allclose(pipeline.read("visibility")[first < 1.0], 0.25)
        finally:
            pipeline.release()
    finally:
        unregister(spec.name)


def test_a_shader_too_slow_for_a_frame_is_refused_before_it_runs(tmp_path):
    """llvmpipe has no watchdog: a shader is drawn first in a process of its own, stopped
    there if it runs over, and refused in one line when one frame would take too long."""
    slow = tmp_path / "slow.fp"
    slow.write_text("uniform sampler2DRect PositionBuffer;\nvoid main() {\n"
                    "  float x = 0.0;\n  for (int i = 0; i < 60000; i++) {\n"
                    "    x += texture2DRect(PositionBuffer, vec2(mod(float(i), 97.0), "
                    "gl_FragCoord.y)).z;\n  }\n  gl_FragColor = vec4(x);\n}\n")
    result = _render("--shader", slow, "--frame-limit", "2", "--size", "640x480",
                     "--out", tmp_path / "o")
    assert result.returncode == 2, result.stdout + result.stderr
    assert result.stderr.count("\n") == 1
    assert "slow.fp" in result.stderr and ("did not finish within 2 s" in result.stderr
                                           or "more than the 2 s a frame may" in result.stderr)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(("name", "read", "expected"), [
    ("NDCDepth", "texture(NDCDepth, uv).r", lambda b: b["depth"]),
    ("ViewDepth", "texture(ViewDepth, uv).r",
     lambda b: np.where(b["position"][..., 2] != 0, -b["position"][..., 2], 0.0)),
    ("EyePosition", "texture(EyePosition, uv).z", lambda b: b["position"][..., 2]),
    ("ViewNormal", "texture(ViewNormal, uv).y", lambda b: b["normal"][..., 1]),
])
def test_the_engine_contracts_inputs_hold_what_they_say(ctx, default_scene, user_shaders,
                                                        tmp_path, name, read, expected):
    """Each engine input, echoed by a shader, is the pipeline's buffer it names (the depth
    texture read as values, not as comparisons)."""
    path = tmp_path / f"echo_{name}.glsl"
    path.write_text(f"#version 330 core\nuniform sampler2D {name};\nuniform vec2 ScreenSize;\n"
                    f"out vec4 ao;\nvoid main() {{ vec2 uv = gl_FragCoord.xy / ScreenSize;\n"
                    f"  ao = vec4({read}); }}\n")
    spec = user_shaders(path)
    pipeline = Pipeline(ctx, default_scene, make_settings(spec.name, enabled=True), (96, 72))
    try:
        pipeline.render(("visibility", "depth"), force=True)
        buffers = {n: pipeline.read(n) for n in ("visibility", "depth", "position", "normal")}
    finally:
        pipeline.release()
    np.testing.assert_allclose(buffers["visibility"], expected(buffers), atol=1e-6)


def test_the_bench_lists_a_users_shader_once_whatever_the_interleaving(user_shaders):
    """A user's shader does not read the interleaving: under --interleave both its rows
    would repeat, so it has the plain ones only; the hemisphere has both."""
    from inspector.bench.config import BenchConfig

    spec = user_shaders(SHADERS / "no_cosine.fp")
    config = BenchConfig(techniques=("hemisphere", spec.name), interleave=(False, True),
                         grids={"rays": (8, 32), "distributions": ("uniform",)})
    rows = [(s.technique, s.interleave) for s in config.settings()]
    assert rows.count((spec.name, False)) == 2 and (spec.name, True) not in rows
    assert rows.count(("hemisphere", True)) == 2 and rows.count(("hemisphere", False)) == 2
    only_on = BenchConfig(techniques=(spec.name,), interleave=(True,),
                          grids={"rays": (8,), "distributions": ("uniform",)})
    assert len(only_on.settings()) == 1  # asked for interleaved alone: still measured
