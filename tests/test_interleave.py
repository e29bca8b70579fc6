"""Interleaved SSAO: a 4x4 per-pixel rotation of the rays, then a depth-aware blur."""

from dataclasses import replace

import numpy as np
import pytest

from gl.rays import hemisphere_rays, interleave_rotations
from gl.techniques import make_settings
from gl.techniques.hemisphere.twin import hemisphere_visibility
from gl.twin.blur import depth_aware_blur

from .conftest import agreement

pytestmark = pytest.mark.gl


def test_rotations_cover_the_circle_once():
    cs = interleave_rotations().astype(np.float64)
    np.testing.assert_allclose(np.hypot(cs[:, 0], cs[:, 1]), 1, atol=1e-6)
    angles = np.sort(np.mod(np.arctan2(cs[:, 1], cs[:, 0]), 2 * np.pi))
    np.testing.assert_allclose(np.diff(angles), 2 * np.pi / 16, atol=1e-6)
    # neighbours in the tile get angles far apart (Bayer order), not 22.5 degrees
    tile = np.arctan2(cs[:, 1], cs[:, 0]).reshape(4, 4)
    step = np.abs(np.angle(np.exp(1j * (tile[:, 1:] - tile[:, :-1]))))
    assert step.min() > np.pi / 4


def test_gpu_equals_cpu_before_and_after_the_blur(make_pipeline, default_scene):
    settings = make_settings(ray_count=8, distribution="hammersley", interleave=True)
    pipeline = make_pipeline(default_scene, settings, (200, 150))
    report = pipeline.render(("final",))
    assert [t.name for t in report.ran] == ["gbuffer", "hemisphere", "blur", "final"]
    assert pipeline.ambient_buffer() == "blurred_visibility"
    raw, blurred = pipeline.read("visibility"), pipeline.read("blurred_visibility")
    pos, nor, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    cpu = hemisphere_visibility(pos, nor, frame.projection, frame.pattern["rays"], 0.1,
                                interleave=True)
    assert agreement(raw, cpu) >= 0.999
    assert agreement(blurred, depth_aware_blur(raw, pos, nor, 0.1)) >= 0.999
    # the rotation really changes the samples: not the plain pass's result
    plain = hemisphere_visibility(pos, nor, frame.projection, frame.pattern["rays"], 0.1)
    assert agreement(raw, plain) < 0.9


def test_interleaving_cuts_sampling_error_at_the_same_ray_count(make_pipeline, default_scene):
    # measured on the default scene, 8 Hammersley rays: RMSE against the converged result
    # 0.036 -> 0.028 at 320x240, 0.036 -> 0.016 at 640x480 (the blur's 4x4 window covers
    # less of the scene as the image grows)
    pipeline = make_pipeline(default_scene, make_settings(ray_count=8, distribution="hammersley"),
                             (320, 240))
    pipeline.render(("final",))
    pos, nor, frame = pipeline.read("position"), pipeline.read("normal"), pipeline.last_frame
    converged = hemisphere_visibility(pos, nor, frame.projection,
                                      hemisphere_rays(2048, "fibonacci"), 0.1)
    covered = pos[..., 2] != 0

    def rmse(v):
        return float(np.sqrt(np.mean((v - converged)[covered] ** 2)))

    plain = rmse(pipeline.read("visibility"))
    pipeline.settings = replace(pipeline.settings, interleave=True)
    report = pipeline.render(("final",))
    assert "gbuffer" in report.reused
    blurred = rmse(pipeline.read("blurred_visibility"))
    assert blurred < 0.85 * plain
    # the final image uses the blurred buffer: switching interleave off changes it
    final_interleaved = pipeline.read("final")
    pipeline.settings = replace(pipeline.settings, interleave=False)
    pipeline.render(("final",))
    assert "blurred_visibility" not in pipeline.textures
    assert np.abs(pipeline.read("final") - final_interleaved).max() > 0.05
