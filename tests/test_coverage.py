"""The AO passes and their fetch floors run only where a surface covers the pixel
(gl/passes/base.py: ScreenPass, ``covered_only``): the g-buffer's depth is attached to
their framebuffer, read and never written, and the rasteriser's depth test drops the
background before the shader runs. What they write is what the same program writes drawn
over every pixel; the background keeps the neutral value."""

import numpy as np
import pytest

from gl.floor import time_against_floor
from gl.passes.base import COVERAGE
from gl.settings import SSAOSettings
from gl.techniques import TECHNIQUES, make_settings, technique

from .conftest import agreement
from .test_hard_cases import gpu_and_cpu, wall_capture

SIZE = (96, 72)


def drawn_everywhere(ctx, p, size) -> np.ndarray:
    """What ``p``'s program (its inputs and uniforms as the last run left them) writes when
    drawn into a target of its output's format with no depth: every pixel runs it."""
    spec = next(iter(p.outputs.values()))
    target = ctx.texture(size, spec.components, dtype=spec.dtype)
    framebuffer = ctx.framebuffer([target])
    try:
        p.draw(framebuffer)
        data = np.frombuffer(target.read(), dtype=np.float32).reshape(size[1], size[0])
        return data[::-1].copy()
    finally:
        ctx.detect_framebuffer(0).use()  # not a deleted framebuffer for moderngl to re-bind
        framebuffer.release()
        target.release()


@pytest.mark.gl
@pytest.mark.parametrize("name", sorted(TECHNIQUES))
def test_a_pass_on_covered_pixels_writes_what_it_writes_drawn_everywhere(
        ctx, make_pipeline, default_scene, name):
    pipeline = make_pipeline(default_scene, make_settings(name, enabled=True), SIZE)
    pipeline.render(("visibility",))
    ao = pipeline.ambient_pass
    assert ao.covered_only and ao.coverage is pipeline.textures[COVERAGE]
    assert ao.framebuffer.depth_attachment is not None
    ours = pipeline.read("visibility")
    background = pipeline.read("position")[..., 2] == 0
    assert background.any() and (~background).any()
    assert np.all(ours[background] == 1.0)
    np.testing.assert_array_equal(drawn_everywhere(ctx, ao, SIZE), ours)


@pytest.mark.gl
def test_the_depth_test_is_what_limits_the_pass(ctx, make_pipeline, default_scene):
    """Texels marked as background in the depth (1, the clear value) keep 1 even where the
    shader would occlude: the pass is not drawn there."""
    pipeline = make_pipeline(default_scene, make_settings("gtao", enabled=True), SIZE)
    pipeline.render(("visibility",))
    before = pipeline.read("visibility")
    depth = pipeline.textures[COVERAGE]
    values = np.frombuffer(depth.read(), dtype=np.float32).reshape(SIZE[1], SIZE[0]).copy()
    values[:, : SIZE[0] // 2] = 1.0  # the left half (texel columns; rows bottom first)
    depth.write(values.tobytes())
    pipeline.run_pass(pipeline.ambient_pass, pipeline.last_frame, set(pipeline.textures))
    after = pipeline.read("visibility")
    left = np.zeros(before.shape, dtype=bool)
    left[:, : SIZE[0] // 2] = True
    assert (before[left] < 0.99).any()  # something there to occlude
    assert np.all(after[left] == 1.0)
    np.testing.assert_array_equal(after[~left], before[~left])


@pytest.mark.gl
def test_a_covered_texel_beyond_the_far_plane_is_still_drawn(make_pipeline, default_scene):
    """A replayed frame's point beyond its projection's far plane (100 here) has a window
    depth past 1; it is kept nearer than the background, so the pass runs there."""
    capture = wall_capture(z=-150.0, bump_height=20.0)
    for name in ("gtao", "hemisphere"):
        pipeline = make_pipeline(default_scene, SSAOSettings(radius=40.0, technique=name,
                                                            enabled=True))
        pipeline.replay(capture)
        gpu, cpu = gpu_and_cpu(pipeline)
        assert cpu.min() < 0.9, name  # the bumps occlude
        assert agreement(gpu, cpu) >= 0.999, name


@pytest.mark.gl
def test_the_fetch_floor_runs_on_covered_pixels_too(ctx, make_pipeline, default_scene):
    pipeline = make_pipeline(default_scene, make_settings("hemisphere", enabled=True), SIZE)
    time_against_floor(pipeline, 1)
    floor = pipeline.instrument(technique("hemisphere").floor_type)
    assert floor.covered_only and floor.framebuffer.depth_attachment is not None
    ours = np.frombuffer(pipeline.textures["fetch_floor"].read(),
                         dtype=np.float32).reshape(SIZE[1], SIZE[0])[::-1]
    whole = drawn_everywhere(ctx, floor, SIZE)
    background = pipeline.read("position")[..., 2] == 0
    # its shader writes 1 on the background; drawn only where covered, that keeps 0
    assert np.all(whole[background] == 1.0) and np.all(ours[background] == 0.0)
    np.testing.assert_array_equal(ours[~background], whole[~background])


@pytest.mark.gl
def test_a_program_built_ahead_is_drawn_with_the_frames_depth_state(ctx, make_pipeline,
                                                                   default_scene):
    """build_ahead draws a covered_only pass's next program into a texel with a depth like
    the g-buffer's (a surface on it), so that llvmpipe compiles the shader for its frames'
    depth state, not a second one: the texel runs the shader."""
    pipeline = make_pipeline(default_scene, make_settings("hemisphere", enabled=True), SIZE)
    time_against_floor(pipeline, 1)
    floor = pipeline.instrument(technique("hemisphere").floor_type)
    whole = drawn_everywhere(ctx, floor, SIZE)
    spec = next(iter(floor.outputs.values()))
    scratch = pipeline._scratch(spec, covered=True)
    assert scratch.depth_attachment is not None
    assert pipeline._scratch(spec) is not scratch  # without a depth: a texel of its own
    frame = pipeline.last_frame
    floor.draw_once(frame, floor.defines(frame), pipeline.textures, scratch)
    texel = np.frombuffer(scratch.color_attachments[0].read(), dtype=np.float32)[0]
    assert whole[-1, 0] != floor.background_value  # the bottom-left texel's own value
    assert texel == whole[-1, 0]
