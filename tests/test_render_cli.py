"""The `render` command: every file under the right name, the npz's contents, and bad
input as one line with exit status 2."""

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from gl.techniques.hemisphere.twin import hemisphere_visibility
from inspector.main import main
from inspector.results.pictures import BUFFERS

from .conftest import MESHES, agreement

pytestmark = pytest.mark.gl


def test_render_writes_every_buffer_and_the_npz(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["render", "--size", "96x64", "--rays", "50", "--radius", "0.05",
                 "--out", str(out), "--npz"])
    assert code == 0
    names = sorted(p.name for p in out.iterdir())
    expected = sorted([f"{b}_radius0_05_rays50.png" for b in BUFFERS]
                      + ["buffers_radius0_05_rays50.npz"])
    assert names == expected
    for b in BUFFERS:
        image = Image.open(out / f"{b}_radius0_05_rays50.png")
        assert image.size == (96, 64) and image.mode == "RGB"
        assert np.asarray(image).std() > 1  # not a flat (all black) picture
    printed = capsys.readouterr().out
    assert "gbuffer" in printed and "hemisphere" in printed and " ms" in printed

    data = np.load(out / "buffers_radius0_05_rays50.npz")
    for key, shape in [("diffuse", (64, 96, 3)), ("position", (64, 96, 3)),
                       ("normal", (64, 96, 3)), ("visibility", (64, 96))]:
        assert data[key].shape == shape and data[key].dtype == np.float32, key
    assert data["material"].dtype == np.int32 and data["material"].shape == (64, 96)
    assert data["projection"].shape == (4, 4) and data["rays"].shape == (50, 3)
    assert float(data["radius"]) == pytest.approx(0.05)
    assert bool(data["cosine"]) and not bool(data["interpolate"])
    # top row first, as the PNG: the sky is at the top of the default scene
    assert np.all(data["position"][0, :, 2] == 0) and np.all(data["position"][-1, :, 2] < 0)
    png = np.asarray(Image.open(out / "visibility_radius0_05_rays50.png")).astype(float)[..., 0]
    assert np.abs(png / 255 - data["visibility"]).max() <= 0.5 / 255 + 1e-6
    # the stored projection maps a stored position to its own pixel centre
    h, w = data["material"].shape
    row, col = 50, 40
    clip = data["projection"] @ np.r_[data["position"][row, col], 1.0]
    x, y = (clip[:2] / clip[3] * 0.5 + 0.5) * [w, h]
    assert (x, y) == pytest.approx((col + 0.5, h - row - 0.5), abs=1e-3)
    # and the npz is enough to recompute the GPU's visibility on the CPU
    cpu = hemisphere_visibility(data["position"], data["normal"], data["projection"], data["rays"],
                         float(data["radius"]), bool(data["cosine"]), bool(data["interpolate"]))
    assert agreement(cpu, data["visibility"]) >= 0.999


def test_render_a_mesh_file(tmp_path):
    assert main(["render", str(MESHES / "teapot.stl"), "--size", "64x48", "--rays", "8",
                 "--out", str(tmp_path), "--no-cosine", "--interpolate"]) == 0
    assert (tmp_path / "final_radius0_1_rays8.png").is_file()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--rays", "0"], "--rays must be an integer from 1 to 128, got '0'"),
        (["--rays", "129"], "--rays must be an integer from 1 to 128, got '129'"),
        (["--radius", "-1"], "--radius: must be a number above 0, got '-1'"),
        (["--radius", "nan"], "--radius: must be a number above 0, got 'nan'"),
        (["--radius", "inf"], "--radius: must be a number above 0, got 'inf'"),
        (["--size", "0x10"], "between 1x1"),
        (["--size", "100000x10"], "between 1x1"),
        (["--size", "big"], "look like 640x480"),
        (["--size", "-1x5"], "size must look like 640x480, got '-1x5'"),
        (["--distribution", "sobol"],
         "--distribution must be one of uniform, hammersley, fibonacci, got 'sobol'"),
        (["--slices", "4"], "--slices is gtao's, not hemisphere's (hemisphere takes --rays, "
                            "--distribution, --seed, --own-texel)"),
        (["--technique", "hbao"], "unknown AO technique 'hbao'"),
        (["nothing-here.obj"], "no such mesh file"),
        (["nothing-here.toml"], "no such scene file"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    keep = out / "final_radius0_1_rays64.png"
    keep.write_bytes(b"the user's file")
    assert main(["render", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert keep.read_bytes() == b"the user's file"
    assert sorted(p.name for p in out.iterdir()) == [keep.name]


def test_console_entry_points_agree(tmp_path):
    """`python -m inspector` is the same program as the console script."""
    result = subprocess.run([sys.executable, "-m", "inspector", "render", "--rays", "0"],
                            capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "from 1 to 128" in result.stderr


def test_no_opengl_context_is_one_line_naming_what_to_install(monkeypatch, tmp_path, capsys):
    import moderngl

    def no_context(**kwargs):
        raise Exception("eglGetDisplay failed")  # what glcontext raises without Mesa's EGL

    monkeypatch.setattr(moderngl, "create_standalone_context", no_context)
    assert main(["render", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "no OpenGL 3.3 context" in err and "apt-get install" in err and "libegl" in err
    assert list(tmp_path.iterdir()) == []


BUNNY = (MESHES / "bunny.ply").read_bytes()
BAD_FILES = {
    "empty.ply": (b"", "no triangles|cannot read"),
    "truncated.ply": (BUNNY[: len(BUNNY) // 3], "cannot read|no triangles"),
    "corrupt.obj": (b"\x00\xff garbage \x13" * 50, "cannot read|no triangles"),
    "corrupt.stl": (b"solid x\nfacet normal nan\nendsolid\x00\xff" * 20,
                    "cannot read|no triangles"),
    "nan.obj": (b"v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n", "NaN or infinite"),
    "inf.obj": (b"v 0 0 0\nv 1 0 0\nv inf 1 0\nf 1 2 3\n", "NaN or infinite"),
    "not_toml.toml": (b"camera = [1, 2\n", "not valid TOML"),
    "unknown_key.toml": (b"colour = 1\n[camera]\neye = [0, 1, 2]\n[[objects]]\ntype = 'box'\n"
                         b"[objects.material]\nid = 1\n", "unknown key 'colour'"),
    "wrong_type.toml": (b"ambient = 'bright'\n[camera]\neye = [0, 1, 2]\n[[objects]]\n"
                        b"type = 'box'\n[objects.material]\nid = 1\n",
                        "ambient: expected a number"),
}


@pytest.mark.parametrize("command", ["render", "bench"])
@pytest.mark.parametrize("name", sorted(BAD_FILES))
def test_a_bad_scene_or_mesh_file_is_one_line_and_exit_2(command, name, tmp_path, capsys):
    import re

    content, message = BAD_FILES[name]
    path = tmp_path / name
    path.write_bytes(content)
    out = tmp_path / "out"
    out.mkdir()
    keep = out / "final_radius0_1_rays64.png"
    keep.write_bytes(b"the user's file")
    extra = ["--out", str(out)] if command == "render" else ["--json", str(out / "b.json")]
    assert main([command, str(path), *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert re.search(message, err) and name in err
    assert sorted(p.name for p in out.iterdir()) == [keep.name]
    assert keep.read_bytes() == b"the user's file"


def test_a_render_npz_replays_to_the_same_visibility(tmp_path, ctx, default_scene):
    """A captured frame: `render --npz`, then Capture.from_npz through the
    pipeline's SSAO pass gives back the visibility the GPU wrote into the file."""
    from gl.capture import Capture
    from gl.pipeline import Pipeline
    from gl.techniques import make_settings

    # in its own process: render makes its own context (one per process, FACTS.md)
    result = subprocess.run([sys.executable, "-m", "inspector", "render", "--size", "96x64",
                             "--rays", "16", "--out", str(tmp_path), "--npz"],
                            capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    path = tmp_path / "buffers_radius0_1_rays16.npz"
    capture = Capture.from_npz(path)
    assert capture.size == (96, 64) and capture.pattern["rays"].shape == (16, 3)
    pipeline = Pipeline(ctx, default_scene, make_settings(ray_count=16), (8, 8))
    try:
        pipeline.replay(capture)
        pipeline.render(("visibility",))
        assert pipeline.size == (96, 64)
        stored = np.load(path)["visibility"]
        np.testing.assert_array_equal(pipeline.read("visibility"), stored)
        np.testing.assert_array_equal(pipeline.read("material"), np.load(path)["material"])
    finally:
        pipeline.release()
    (tmp_path / "broken.npz").write_bytes(b"")
    with pytest.raises(Exception):  # noqa: B017, PT011 (numpy's error for an empty file)
        Capture.from_npz(tmp_path / "broken.npz")


@pytest.mark.parametrize("command", ["render", "bench"])
def test_a_shader_that_does_not_build_names_each_error_with_its_file_and_line(
        command, tmp_path, monkeypatch, capsys):
    """Not just "GLSL Compiler failed": each error on its own line, with the file, the line
    and the compiler's message, as the window's shader log shows them; exit 2."""
    import shutil

    import gl.programs

    from .conftest import ROOT

    shaders = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", shaders)
    source = (shaders / "hemisphere" / "hemisphere.glsl").read_text()
    lines = source.splitlines()
    first = next(i for i, line in enumerate(lines) if "float blocked_sum = 0.0;" in line)
    lines[first] = lines[first].replace("0.0;", "0.0 +;")
    lines.insert(first + 3, "    undefined_function();")
    (shaders / "hemisphere" / "hemisphere.glsl").write_text("\n".join(lines) + "\n")
    monkeypatch.setattr(gl.programs, "shader_dir", lambda: shaders)
    out = tmp_path / "out"
    argv = {"render": ["render", "--size", "32x24", "--out", str(out)],
            "bench": ["bench", "--size", "32x24", "--rays", "4", "--no-reference"]}[command]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and all(line.startswith("error: hemisphere.glsl:") for line in err), err
    assert f"hemisphere.glsl:{first + 1}(" in err[0] and "syntax error" in err[0], err
    assert "GLSL Compiler failed" not in "\n".join(err)
    assert not out.exists()


@pytest.mark.parametrize("changes", [
    {"technique_name": "hemisphere", "ray_count": 12, "radius": 0.07, "interleave": True},
    {"technique_name": "gtao", "slices": 3, "steps": 5, "cosine": False},
    {"technique_name": "kernel", "samples": 24, "bias": 0.01},
    {"technique_name": "bitmask", "thickness": 0.02, "interpolate": True},
])
def test_the_flags_the_window_passes_a_command_give_it_the_same_settings(changes):
    """settings_flags (gl/techniques) is what the window passes to the commands it runs
    (compare): parsed back, the flags are the settings."""
    from gl.techniques import make_settings, settings_flags
    from inspector.commands.args import settings_from
    from inspector.main import build_parser

    settings = make_settings(**changes)
    args = build_parser().parse_args(["render", *settings_flags(settings)])
    assert settings_from(args) == settings
    flags = settings_flags(settings, leave=("radius",))  # what the caller gives itself
    assert "--radius" not in flags
    left = settings_from(build_parser().parse_args(["render", *flags]))
    assert left.radius == make_settings().radius


def test_a_frame_too_big_for_the_memory_limit_is_refused_with_the_figure(monkeypatch, capsys):
    """The memory a frame needs follows from its size (136 bytes a pixel, measured:
    8192x8192 took 9.4 GB): beyond SSAO_INSPECTOR_MEMORY_GB, one line and exit 2."""
    import argparse

    from inspector.commands.args import parse_size

    monkeypatch.delenv("SSAO_INSPECTOR_MEMORY_GB", raising=False)
    assert main(["render", "--size", "8192x8192"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "needs about 9.4 GB" in err and "the limit is 2 GB" in err
    assert parse_size("3000x3000") == (3000, 3000)  # 1.5 GB
    monkeypatch.setenv("SSAO_INSPECTOR_MEMORY_GB", "12")
    assert parse_size("8192x8192") == (8192, 8192)
    monkeypatch.setenv("SSAO_INSPECTOR_MEMORY_GB", "0.5")
    with pytest.raises(argparse.ArgumentTypeError, match=r"the limit is 0\.5 GB"):
        parse_size("2048x2048")  # 0.83 GB


def test_an_allocation_failure_anywhere_is_one_line(monkeypatch, capsys):
    import moderngl

    from inspector.commands import render

    def run_out(_args):
        raise MemoryError("Unable to allocate 9.4 GiB for an array")

    monkeypatch.setattr(render, "run", run_out)
    assert main(["render"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: out of memory (Unable to allocate")

    def refuse(_args):
        raise moderngl.Error("framebuffer is not complete")

    monkeypatch.setattr(render, "run", refuse)
    assert main(["render"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "framebuffer is not complete" in err
