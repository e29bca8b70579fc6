"""The program machinery every pass shares: one cache of variants with one policy, uniforms
declared by the pass and checked against the shader file, the scene's buffers uploaded
once and shared, and releasing that is safe to repeat."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

import gl.programs
from gl.passes.base import SHADER_DEFINES
from gl.programs import ProgramCache, ShaderError, UniformDeclaration, UniformError
from gl.settings import SSAOSettings
from gl.techniques import make_settings
from gl.techniques.points.passes import offset_fetches

from .conftest import ROOT, live


def floor_defines(count: int) -> dict:
    """A variant of the offset floor (a shader that builds quickly): its count's defines."""
    return {"OFFSET_COUNT": count, "OFFSET_FETCHES": offset_fetches(count)}


pytestmark = pytest.mark.gl

SCREEN_SHADER = """#version 330 core
#if defined VERTEX_SHADER
#include "fullscreen.glsl"
#elif defined FRAGMENT_SHADER
uniform float used;
uniform float only_when_x;
out vec4 color;
void main() {
#if defined X
    color = vec4(used + only_when_x);
#else
    color = vec4(used);
#endif
}
#endif
"""


@pytest.fixture
def shaders(tmp_path, monkeypatch):
    folder = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", folder)
    (folder / "probe.glsl").write_text(SCREEN_SHADER)
    monkeypatch.setattr(gl.programs, "shader_dir", lambda: folder)
    return folder


def test_a_uniform_compiled_away_is_skipped_and_an_undeclared_one_is_an_error(ctx, shaders):
    cache = ProgramCache(ctx, {})
    declaration = UniformDeclaration("probe", frozenset({"used", "only_when_x"}))
    plain = cache.get("probe.glsl", {}, declaration)
    with_x = cache.get("probe.glsl", {"X": 1}, declaration)
    assert "only_when_x" not in plain and "only_when_x" in with_x  # the compiler's doing
    declaration.write(plain, {"used": 0.5, "only_when_x": 2.0})  # skipped there, by name
    declaration.write(with_x, {"used": 0.5, "only_when_x": 2.0})
    assert with_x["only_when_x"].value == pytest.approx(2.0)
    with pytest.raises(UniformError, match="'usde', which it does not declare"):
        declaration.write(plain, {"usde": 1.0})
    cache.release()


def test_a_uniform_the_file_lacks_or_the_pass_forgets_fails_the_build(ctx, shaders, created):
    cache = ProgramCache(ctx, {})
    typo = UniformDeclaration("probe", frozenset({"used", "only_when_x", "radius"}))
    with pytest.raises(ShaderError, match=r"sets uniform 'radius', which probe\.glsl does not"):
        cache.get("probe.glsl", {}, typo)
    forgotten = UniformDeclaration("probe", frozenset({"only_when_x"}))
    with pytest.raises(ShaderError, match="uses uniform 'used', which the probe pass does not"):
        cache.get("probe.glsl", {}, forgotten)
    assert live(created) == []  # a program that failed its check is released
    cache.release()


def test_the_cache_keeps_the_most_recent_variants_of_each_file(ctx, shaders, created):
    cache = ProgramCache(ctx, SHADER_DEFINES)
    released = []
    cache.on_release.append(released.append)
    first = cache.get("points/offset_floor.glsl", floor_defines(1))
    programs = [cache.get("points/offset_floor.glsl", floor_defines(n))
                for n in range(2, cache.capacity + 1)]
    assert cache.get("points/offset_floor.glsl", floor_defines(1)) is first  # used again: kept
    other = cache.get("blur.glsl")  # another file has its own room
    cache.screen_vertex_array(programs[0])
    cache.get("points/offset_floor.glsl", floor_defines(99))  # one too many: the oldest goes
    assert released == [programs[0]]
    assert cache.get("blur.glsl") is other
    cache.release()
    assert live(created) == []  # programs and their screen vertex arrays


def test_a_reload_that_fails_keeps_every_old_variant_of_that_file(ctx, shaders, created):
    cache = ProgramCache(ctx, SHADER_DEFINES)
    old = [cache.get("points/offset_floor.glsl", floor_defines(n)) for n in (4, 8)]
    blur = cache.get("blur.glsl")
    source = (shaders / "points/offset_floor.glsl").read_text()
    (shaders / "points/offset_floor.glsl").write_text(source.replace("floor_value = acc;",
                                                                 "floor_value = acc +;", 1))
    (shaders / "blur.glsl").write_text((shaders / "blur.glsl").read_text() + "\n// edited\n")
    failed = cache.reload()
    assert list(failed) == ["points/offset_floor.glsl"] and "offset_floor.glsl:" in \
        failed["points/offset_floor.glsl"]
    assert [cache.get("points/offset_floor.glsl", floor_defines(n)) for n in (4, 8)] == old
    assert cache.get("blur.glsl") is not blur  # the other file was rebuilt
    cache.release()
    assert live(created) == []


def test_the_scene_is_uploaded_once_for_both_object_passes(make_pipeline, default_scene,
                                                           created):
    pipeline = make_pipeline(default_scene, SSAOSettings(enabled=False))
    vertex_bytes = default_scene.vertex_data().nbytes
    pipeline.render(("final",))  # the forward pass draws the objects
    pipeline.render(("final", "normal"))  # the g-buffer pass draws them too
    pipeline.camera = pipeline.camera.orbit(10.0, 0.0)
    pipeline.render(("final", "normal"))
    uploads = [o for o in created if type(o).__name__ == "Buffer" and o.size == vertex_bytes]
    assert len(uploads) == 1
    assert {p.geometry for p in pipeline.passes.values()} == {pipeline.geometry}


def test_passes_release_safely_twice(make_pipeline, default_scene, ctx):
    pipeline = make_pipeline(default_scene)
    pipeline.render(("final",))
    for p in pipeline.passes.values():
        p.release()
        p.release()
    assert all(p.framebuffer is None for p in pipeline.passes.values())


def test_every_pass_of_the_pipeline_builds_with_its_declared_uniforms(make_pipeline,
                                                                      default_scene):
    """The declarations and the shader files agree for every variant a frame can take."""
    pipeline = make_pipeline(default_scene, size=(32, 24))
    for settings in (SSAOSettings(), SSAOSettings(interleave=True, interpolate=True),
                     SSAOSettings(enabled=False), make_settings(ray_count=1, cosine=False)):
        pipeline.settings = settings
        for outputs in (("final",), ("final", "normal"), ("visibility",)):
            pipeline.render(outputs, force=True)
    assert np.isfinite(pipeline.read("visibility")).all()


def test_a_new_ray_count_draws_with_the_uniform_loop_until_its_own_program_is_ready(
        make_pipeline, default_scene):
    """A ray count whose program has not drawn yet (llvmpipe compiles a program's machine
    code at its first draw) is drawn by the one program with the count as a uniform: the
    same visibility, bit for bit; built ahead while idle, the neighbouring counts are
    drawn by their own programs."""
    from gl.techniques.hemisphere.twin import hemisphere_visibility

    pipeline = make_pipeline(default_scene, make_settings(ray_count=20), size=(96, 72))
    pipeline.render(("visibility",))
    built = 0
    while pipeline.build_ahead():
        built += 1
    assert built == 3  # the uniform-loop program and the counts 21 and 19
    assert not pipeline.build_ahead()
    for count, note in ((21, None), (19, None), (23, "uniform loop")):
        pipeline.settings = make_settings(ray_count=count)
        report = pipeline.render(("visibility",))
        assert (report.notes.get("hemisphere") or "").startswith(note or "")
        assert ("hemisphere" in report.notes) is (note is not None)
        looped = pipeline.read("visibility")
        frame = pipeline.last_frame
        cpu = hemisphere_visibility(pipeline.read("position"), pipeline.read("normal"),
                                    frame.projection, frame.pattern["rays"], 0.1)
        assert np.mean(np.abs(looped - cpu) <= 1e-3) >= 0.999
    # 23 rays again, now with the program of its own once it has been built ahead
    while pipeline.build_ahead():
        pass
    report = pipeline.render(("visibility",), force=True)
    assert "hemisphere" not in report.notes
    np.testing.assert_array_equal(pipeline.read("visibility"), looped)
