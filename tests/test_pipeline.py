"""The pipeline runs only the passes the requested outputs, the scene's effects and the
toggles need, allocates nothing for the others, and re-runs only what changed."""

from dataclasses import replace

import numpy as np
import pytest

from gl.programs import ShaderError, build_program
from gl.scene.loading import load_scene
from gl.settings import SSAOSettings

from .conftest import ROOT

pytestmark = pytest.mark.gl


def ran(report):
    return [t.name for t in report.ran]


def test_final_runs_gbuffer_ssao_final(make_pipeline, default_scene):
    report = make_pipeline(default_scene).render(("final",))
    assert ran(report) == ["gbuffer", "hemisphere", "final"]
    assert all(t.ms > 0 for t in report.ran)
    assert "silhouette" in report.skipped


def test_normal_alone_runs_only_the_gbuffer(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene)
    report = pipeline.render(("normal",))
    assert ran(report) == ["gbuffer"]
    assert "visibility" not in pipeline.textures and "final" not in pipeline.textures
    normal = pipeline.read("normal")
    covered = pipeline.read("position")[..., 2] != 0
    np.testing.assert_allclose(np.linalg.norm(normal[covered], axis=-1), 1, atol=1e-5)


def test_ssao_off_never_runs_the_ssao_pass(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, SSAOSettings(enabled=False))
    report = pipeline.render(("final", "visibility"), force=True)
    assert "hemisphere" not in ran(report)
    assert report.skipped["hemisphere"] == "SSAO is off"
    assert "visibility" not in pipeline.textures
    assert np.all(pipeline.read("visibility") == 1)


def test_scene_without_ssao_effect_never_runs_it(make_pipeline, default_scene):
    scene = replace(default_scene, effects=())
    pipeline = make_pipeline(scene)
    report = pipeline.render(("final",), force=True)
    assert ran(report) == ["forward"]  # nothing but the final image: no g-buffer
    assert "does not call for ssao" in report.skipped["hemisphere"]
    assert "forward pass drew final" in report.skipped["gbuffer"]
    assert "visibility" not in pipeline.textures


def test_turning_ssao_off_frees_its_texture_and_brightens_the_image(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene)
    pipeline.render(("final",))
    with_ao = pipeline.read("final")
    assert "visibility" in pipeline.textures
    pipeline.settings = replace(pipeline.settings, enabled=False)
    report = pipeline.render(("final",))
    assert ran(report) == ["final"]  # g-buffer reused
    assert "visibility" not in pipeline.textures
    without_ao = pipeline.read("final")
    assert np.all(without_ao >= with_ao - 1 / 255)
    assert (without_ao.sum(-1) > with_ao.sum(-1) + 0.05).mean() > 0.01


def test_radius_change_reruns_only_ssao_and_final(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene)
    pipeline.render(("final",))
    before = pipeline.read("visibility")
    pipeline.settings = replace(pipeline.settings, radius=0.3)
    report = pipeline.render(("final",))
    assert ran(report) == ["hemisphere", "final"]
    assert report.reused == ["gbuffer"]
    assert np.abs(pipeline.read("visibility") - before).max() > 0.1
    assert ran(pipeline.render(("final",))) == []  # nothing changed: nothing runs


def test_camera_change_reruns_everything(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene)
    pipeline.render(("final",))
    pipeline.camera = pipeline.camera.orbit(15, 0)
    assert ran(pipeline.render(("final",))) == ["gbuffer", "hemisphere", "final"]


def test_silhouette_effect_runs_when_the_scene_calls_for_it(make_pipeline):
    scene = load_scene(load_scene().path.parent / "outlined.toml")
    pipeline = make_pipeline(scene)
    assert ran(pipeline.render(("final",))) == ["gbuffer", "hemisphere", "silhouette", "final"]
    edges = pipeline.read("silhouette")
    material = pipeline.read("material")
    boundary = np.zeros_like(material, dtype=bool)
    boundary[:, 1:] |= material[:, 1:] != material[:, :-1]
    assert edges[boundary].mean() > 0.9  # every material boundary is an edge
    pipeline.settings = replace(pipeline.settings, silhouette=False)
    assert ran(pipeline.render(("final",))) == ["final"]
    assert "silhouette" not in pipeline.textures


def test_resize_reallocates_and_release_frees_everything(ctx, default_scene):
    from gl.pipeline import Pipeline

    pipeline = Pipeline(ctx, default_scene, size=(64, 48))
    pipeline.render(("final",))
    pipeline.resize((80, 40))
    assert pipeline.textures == {}
    pipeline.render(("final",))
    assert pipeline.read("final").shape == (40, 80, 3)
    pipeline.release()
    assert pipeline.textures == {} and pipeline.passes == {}


def test_material_ids_are_exact_and_background_is_zero(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, size=(200, 150))
    pipeline.render(("final",))
    material = pipeline.read("material")
    ids = {o.material.id for o in default_scene.objects}
    assert set(np.unique(material)) == ids | {0}
    background = pipeline.read("position")[..., 2] == 0
    assert np.all(material[background] == 0) and np.all(material[~background] > 0)
    # moving the camera so the sky grows must clear old ids (integer clear)
    pipeline.camera = replace(pipeline.camera, target=(0.0, 3.0, 0.0))
    pipeline.render(("final",))
    background = pipeline.read("position")[..., 2] == 0
    assert np.all(pipeline.read("material")[background] == 0)


def test_shader_error_names_the_file_and_line(ctx, tmp_path, monkeypatch):
    import gl.programs

    (tmp_path / "broken.glsl").write_text(
        "#version 330 core\n#if defined FRAGMENT_SHADER\nout vec4 c;\n"
        "void main() { c = vec4(undefined_thing); }\n#elif defined VERTEX_SHADER\n"
        "void main() { gl_Position = vec4(0); }\n#endif\n"
    )
    monkeypatch.setattr(gl.programs, "shader_dir", lambda: tmp_path)
    with pytest.raises(ShaderError, match=r"broken\.glsl:4"):
        build_program(ctx, "broken.glsl")


def test_reload_keeps_the_last_good_program_and_reports_the_log(make_pipeline, default_scene,
                                                                  tmp_path, monkeypatch):
    import shutil

    import gl.programs

    shaders = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", shaders)
    monkeypatch.setattr(gl.programs, "shader_dir", lambda: shaders)
    pipeline = make_pipeline(default_scene)
    pipeline.render(("final",))
    before = pipeline.read("final")
    assert pipeline.reload_shaders() == {}  # an unchanged tree rebuilds cleanly
    # an edit that breaks the SSAO shader: its old program stays, the others reload
    ssao = shaders / "hemisphere" / "hemisphere.glsl"
    source = ssao.read_text()
    ssao.write_text(source.replace("float blocked_sum = 0.0;", "float blocked_sum = 0.0 +;"))
    failed = pipeline.reload_shaders()
    assert list(failed) == ["hemisphere"]
    assert "hemisphere.glsl:" in failed["hemisphere"]  # the log names the file and line
    report = pipeline.render(("final",))
    assert [t.name for t in report.ran] == ["gbuffer", "hemisphere", "final"]
    np.testing.assert_array_equal(pipeline.read("final"), before)
    # an edit that builds and changes the picture takes effect
    ssao.write_text(source)
    (shaders / "final.glsl").write_text((shaders / "final.glsl").read_text().replace(
        "color = vec4(clamp(lit, 0.0, 1.0), 1.0);", "color = vec4(1.0, 0.0, 0.0, 1.0);"))
    assert pipeline.reload_shaders() == {}
    pipeline.render(("final",))
    assert np.all(pipeline.read("final") == [1.0, 0.0, 0.0])


def test_a_shader_that_fails_at_creation_frees_what_was_made(ctx, default_scene, tmp_path,
                                                             monkeypatch, created):
    import shutil

    import gl.programs
    from gl.pipeline import Pipeline

    from .conftest import live

    shaders = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", shaders)
    (shaders / "final.glsl").write_text("#version 330 core\nnot glsl at all\n")
    monkeypatch.setattr(gl.programs, "shader_dir", lambda: shaders)
    with pytest.raises(ShaderError, match=r"final\.glsl"):
        Pipeline(ctx, default_scene)
    assert len(created) > 3 and live(created) == []  # the passes before final were freed


def test_the_shader_refuses_more_rays_than_max_rays(ctx):
    from gl.passes.base import SHADER_DEFINES, written_out
    from gl.rays import MAX_RAYS, sample_rays
    from gl.techniques.hemisphere.passes import HemispherePass

    defines = {**SHADER_DEFINES, **HemispherePass.constants}  # MAX_RAYS: the pass's constant
    # the most rays, written out (one program per ray set), and the uniform loop's array
    program = build_program(ctx, "hemisphere/hemisphere.glsl", {
        **defines, "RAY_COUNT": MAX_RAYS, "RAY_SAMPLES": written_out("RAY", sample_rays(MAX_RAYS))})
    program.release()
    program = build_program(ctx, "hemisphere/hemisphere.glsl", {**defines, "DYNAMIC_RAYS": 1})
    assert program["rays"].array_length == MAX_RAYS
    program.release()
    with pytest.raises(ShaderError, match="RAY_COUNT must be between 1 and MAX_RAYS"):
        build_program(ctx, "hemisphere/hemisphere.glsl", {**defines, "RAY_COUNT": MAX_RAYS + 1})


def test_culling_closed_objects_changes_no_pixel(make_pipeline, default_scene, monkeypatch):
    from gl.passes.gbuffer import GBufferPass

    assert [o.closed for o in default_scene.objects] == [False, True, True, True, False]
    assert default_scene.cullable(default_scene.camera, 4 / 3) == [False, True, True, True,
                                                                     False]
    names = ("position", "normal", "material")
    culled = make_pipeline(default_scene, size=(320, 240))
    culled.render(("normal",))
    with_culling = {n: culled.read(n) for n in names}
    monkeypatch.setattr(GBufferPass, "cull_closed", False)
    both = make_pipeline(default_scene, size=(320, 240))
    both.render(("normal",))
    for n in names:  # a closed surface's front faces hide all of its back faces
        same = np.all(both.read(n) == with_culling[n], axis=-1) if n != "material" else \
            both.read(n) == with_culling[n]
        assert same.mean() >= 0.9999, n


def test_no_culling_inside_or_within_the_near_planes_reach(default_scene):
    from dataclasses import replace as dc_replace

    crate = next(i for i, o in enumerate(default_scene.objects) if o.name == "crate")
    lo, hi = default_scene.objects[crate].bounds
    inside = dc_replace(default_scene.camera, eye=tuple((lo + hi) / 2), near=0.01)
    assert not default_scene.cullable(inside, 4 / 3)[crate]
    # just outside the box, but closer than the near plane's corners reach
    grazing = dc_replace(default_scene.camera, eye=(hi[0] + 0.01, hi[1], hi[2]), near=0.05)
    assert not default_scene.cullable(grazing, 4 / 3)[crate]
    far = dc_replace(default_scene.camera, eye=(hi[0] + 1.0, hi[1], hi[2]), near=0.05)
    assert default_scene.cullable(far, 4 / 3)[crate]


# --- the forward shortcut --------------------------------------------------------------

def _two_light_scene(tmp_path):
    from gl.scene.loading import parse_scene

    return parse_scene({
        "camera": {"eye": [0.4, 0.5, 1.6], "target": [0.0, 0.1, 0.0]},
        "lights": [{"type": "point", "position": [0.5, 1.0, 0.8], "intensity": 0.8},
                   {"type": "directional", "direction": [0.3, -1.0, -0.2]}],
        "objects": [
            {"type": "plane", "size": 4.0, "material": {"id": 1, "shading": "lambert"}},
            {"type": "sphere", "radius": 0.25, "translate": [-0.3, 0.25, 0.0],
             "material": {"id": 2, "diffuse": [0.2, 0.5, 0.9], "shininess": 50.0}},
            # the same id with other parameters: both paths look them up by id
            {"type": "box", "extents": [0.3, 0.3, 0.3], "translate": [0.35, 0.15, 0.1],
             "material": {"id": 2, "diffuse": [0.9, 0.4, 0.1], "specular": 0.6}},
        ]}, tmp_path)


@pytest.mark.parametrize("which", ["default", "outlined", "two lights"])
def test_forward_pass_draws_the_deferred_final_image(make_pipeline, default_scene,
                                                              which, tmp_path):
    scene = {"default": default_scene, "two lights": _two_light_scene(tmp_path),
             "outlined": load_scene(ROOT / "scenes" / "outlined.toml")}[which]
    pipeline = make_pipeline(scene, SSAOSettings(enabled=False, silhouette=False),
                             size=(320, 240))
    report = pipeline.render(("final",))
    assert ran(report) == ["forward"]
    assert "position" not in pipeline.textures  # no g-buffer was allocated
    forward = pipeline.read("final")
    report = pipeline.render(("final", "normal"))  # a g-buffer asked for: deferred
    assert ran(report) == ["gbuffer", "final"]
    assert report.skipped["forward"].startswith("the frame needs the g-buffers (normal)")
    deferred = pipeline.read("final")
    covered = pipeline.read("position")[..., 2] != 0
    assert 0.2 < covered.mean() < 1.0  # objects and background both on screen
    # the same lighting code on the same values: equal but for a rare rounding step
    # (measured: 0 to 1 pixel in 76,800, by one 8-bit step)
    differ = np.any(forward != deferred, axis=-1)
    assert differ.mean() < 1e-4
    assert np.abs(forward - deferred).max() <= 1 / 255 + 1e-6


def test_forward_or_deferred_is_chosen_by_what_would_have_to_run(make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, SSAOSettings(enabled=False))
    assert ran(pipeline.render(("final",))) == ["forward"]
    assert ran(pipeline.render(("final",))) == []  # nothing changed: reused
    pipeline.camera = pipeline.camera.orbit(5.0, 0.0)
    assert ran(pipeline.render(("final",))) == ["forward"]
    assert ran(pipeline.render(("final", "depth"))) == ["gbuffer", "final"]
    report = pipeline.render(("final",))
    # the g-buffer and final image of this camera are there: reused, not drawn again
    assert ran(report) == [] and report.reused == ["gbuffer", "final"]
    assert report.skipped["forward"] == "gbuffer is up to date"
    # SSAO on: its pass needs the g-buffers
    pipeline.settings = replace(pipeline.settings, enabled=True)
    report = pipeline.render(("final",))
    assert ran(report) == ["hemisphere", "final"]
    assert "g-buffers" in report.skipped["forward"]
    # off again with the g-buffer up to date: the final pass alone beats the forward pass
    pipeline.settings = replace(pipeline.settings, enabled=False)
    assert ran(pipeline.render(("final",))) == ["final"]


def test_a_pass_that_overwrites_the_final_image_makes_the_other_writer_stale(
        make_pipeline, default_scene):
    """The forward pass writes the final pass's texture: after it, the final pass must not
    count its own old picture as up to date (it would show another camera's image)."""
    pipeline = make_pipeline(default_scene, SSAOSettings(enabled=False))
    camera = pipeline.camera
    assert ran(pipeline.render(("final", "normal"))) == ["gbuffer", "final"]
    here = pipeline.read("final")
    pipeline.camera = camera.orbit(10.0, 0.0)
    assert ran(pipeline.render(("final",))) == ["forward"]
    assert np.any(pipeline.read("final") != here)
    pipeline.camera = camera
    report = pipeline.render(("final", "normal"))
    # the g-buffer of this camera is still there; the final image is not
    assert ran(report) == ["final"] and report.reused == ["gbuffer"]
    np.testing.assert_array_equal(pipeline.read("final"), here)


def test_a_captured_gbuffer_never_takes_the_forward_pass(make_pipeline, default_scene):
    from gl.capture import Capture

    pipeline = make_pipeline(default_scene, SSAOSettings(enabled=False))
    pipeline.render(("position", "normal"))
    capture = Capture(pipeline.read("position"), pipeline.read("normal"),
                      pipeline.last_frame.projection)
    pipeline.replay(capture)
    report = pipeline.render(("final",))
    assert ran(report) == ["gbuffer", "final"]
    assert report.skipped["forward"] == "a captured g-buffer has no objects to draw"
