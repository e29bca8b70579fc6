"""Each control re-renders and changes the visibility buffer where, and only where, it
should; every result equals the CPU reference of the same buffers."""

import numpy as np
import pytest
from scipy import ndimage

from gl.rays import sample_rays
from gl.techniques.hemisphere.twin import hemisphere_visibility

from .conftest import agreement
from .gui_fixtures import read_buffers, wait_for_frame

pytestmark = pytest.mark.gui


def ran(window):
    return [t.name for t in window.viewport.frame.report.ran]


def toggle(qtbot, window, widget):
    widget.click()
    return wait_for_frame(qtbot, window)


def reference(window, buffers):
    s, v = window.state.settings, window.state.values
    w, h = window.viewport.frame.size
    return hemisphere_visibility(buffers["position"], buffers["normal"],
                          window.state.camera.projection(w / h),
                          sample_rays(v.ray_count, v.distribution, v.seed), s.radius,
                          cosine=s.cosine, interpolate=s.interpolate)


@pytest.fixture
def window(qtbot, make_window):
    window = make_window()
    # SSAO off: a frame draws the final image alone (forward pass); at rest, the
    # G-buffers dock has the g-buffers drawn to picture them ...
    qtbot.waitUntil(lambda: window.gbuffers.pictured_version == window.viewport.frame.version)
    assert window.viewport.frame.available >= {"position", "normal", "diffuse"}
    # ... so turning SSAO on runs only the SSAO and final passes
    toggle(qtbot, window, window.controls.ssao)
    assert window.state.settings.enabled
    assert ran(window) == ["hemisphere", "final"]
    return window


def test_the_ssao_box_turns_the_pass_off_and_visibility_to_one(qtbot, window):
    on = read_buffers(window)
    assert agreement(on["visibility"], reference(window, on)) > 0.999
    toggle(qtbot, window, window.controls.ssao)
    assert not window.state.settings.enabled
    assert ran(window) == ["final"]
    off = read_buffers(window)
    np.testing.assert_array_equal(off["visibility"], 1.0)
    assert (off["final"] >= on["final"]).all()
    assert (off["final"] > on["final"]).any()


def test_cosine_weighting_changes_only_partly_occluded_pixels(qtbot, window):
    weighted = read_buffers(window)
    toggle(qtbot, window, window.controls.cosine)
    assert window.state.settings.cosine is False
    assert ran(window) == ["hemisphere", "final"]
    plain = read_buffers(window)
    assert agreement(plain["visibility"], reference(window, plain)) > 0.999
    changed = np.abs(plain["visibility"] - weighted["visibility"]) > 1e-6
    partly = (plain["visibility"] > 0) & (plain["visibility"] < 1)
    assert np.count_nonzero(changed) > 1000
    assert not (changed & ~partly).any()  # none blocked or all blocked: the same either way


def test_interpolation_changes_visibility_a_lot_only_near_silhouettes(qtbot, window):
    nearest = read_buffers(window)
    toggle(qtbot, window, window.controls.interpolate)
    assert window.state.settings.interpolate is True
    assert ran(window) == ["hemisphere", "final"]
    linear = read_buffers(window)
    assert agreement(linear["visibility"], reference(window, linear)) > 0.999

    z = linear["position"][..., 2]
    covered = z != 0
    edge = np.zeros_like(covered)
    for shift in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        zq, cq = np.roll(z, shift, (0, 1)), np.roll(covered, shift, (0, 1))
        edge |= (covered != cq) | (covered & cq & (np.abs(z - zq) > 0.05 * np.abs(z)))
    distance = ndimage.distance_transform_edt(~edge)
    # how far, in pixels, a pixel's hemisphere reaches on screen, plus the 2x2 footprint
    w, h = window.viewport.frame.size
    f = window.state.camera.projection(w / h)[1, 1]
    reach = window.state.settings.radius * f * h / 2 / np.where(covered, np.abs(z), np.inf) + 2
    near = covered & (distance <= reach)
    far = covered & ~near

    change = np.abs(linear["visibility"] - nearest["visibility"])
    # at a silhouette the bilinear z blends a surface with the background or a far one
    assert np.count_nonzero(near & (change > 0.25)) > 50
    # elsewhere it only moves grazing samples near the tangent plane, a few of 64
    assert change[far].max() < 0.1
    assert change[far].mean() < 0.01


@pytest.mark.parametrize("control", ["distribution", "seed"])
def test_a_new_ray_set_changes_visibility_and_the_hemisphere(qtbot, window, control):
    if control == "seed":  # the seed draws the uniform set; the others ignore it
        window.controls.widget("hemisphere", "distribution").setCurrentText("uniform")
        wait_for_frame(qtbot, window)
    before = read_buffers(window)
    points = window.hemisphere.points.pos.copy()
    if control == "distribution":
        window.controls.widget("hemisphere", "distribution").setCurrentText("hammersley")
    else:
        window.controls.widget("hemisphere", "seed").setValue(11)
    wait_for_frame(qtbot, window)
    assert ran(window) == ["hemisphere", "final"]
    after = read_buffers(window)
    assert agreement(after["visibility"], reference(window, after)) > 0.999
    assert np.abs(after["visibility"] - before["visibility"]).max() > 0.05
    assert not np.array_equal(window.hemisphere.points.pos, points)


def test_the_radius_box_and_the_buffer_box_follow_the_keys(qtbot, window):
    window.controls.radius.setValue(0.05)
    wait_for_frame(qtbot, window)
    assert window.state.settings.radius == 0.05
    window.state.step_radius(+1)
    assert window.controls.radius.value() == pytest.approx(0.06)
    window.state.set_buffer("depth")
    assert window.controls.buffer.currentData() == "depth"
    window.controls.buffer.setCurrentIndex(window.controls.buffer.findData("normal"))
    assert window.state.buffer == "normal"
    rays = window.controls.widget("hemisphere", "ray_count")
    rays.setValue(0)  # below the minimum: the spin box clamps it
    assert window.state.values.ray_count == 1


def test_interleaving_adds_the_blur_and_the_inspector_still_agrees(qtbot, window):
    from .test_gui_inspector import click_pixel, partly_occluded_pixel, wait_probe

    plain = read_buffers(window)
    toggle(qtbot, window, window.controls.interleave)
    assert window.state.settings.interleave is True
    assert ran(window) == ["hemisphere", "blur", "final"]
    rotated = read_buffers(window)
    s, v = window.state.settings, window.state.values
    w, h = window.viewport.frame.size
    expected = hemisphere_visibility(rotated["position"], rotated["normal"],
                              window.state.camera.projection(w / h),
                              sample_rays(v.ray_count, v.distribution, v.seed), s.radius,
                              cosine=s.cosine, interleave=True)
    assert agreement(rotated["visibility"], expected) > 0.999
    assert np.abs(rotated["visibility"] - plain["visibility"]).max() > 0.05
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)
    probe = wait_probe(qtbot, window, pixel)
    assert probe.agree is True  # the pixel's own rotated rays, before the blur
    assert probe.gpu_visibility == rotated["visibility"][pixel[1], pixel[0]]


def test_the_seed_box_is_live_only_for_the_random_set(qtbot, window):
    window.controls.widget("hemisphere", "distribution").setCurrentText("fibonacci")
    assert not window.controls.widget("hemisphere", "seed").isEnabled()
    window.controls.widget("hemisphere", "distribution").setCurrentText("uniform")
    assert window.controls.widget("hemisphere", "seed").isEnabled()
