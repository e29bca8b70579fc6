"""The ray hemisphere dock: exactly the current rays, and with a pixel selected, that
pixel's samples turned into its normal's basis and coloured by what they found."""

import numpy as np
import pytest

from gl.rays import MAX_RAYS, sample_rays
from gl.techniques import technique
from gl.uniformity import uniformity
from inspector.docks.hemisphere import EYE_TO_VIEW

from .gui_fixtures import wait_for_frame
from .test_gui_inspector import click_pixel, partly_occluded_pixel, wait_probe

pytestmark = pytest.mark.gui


@pytest.mark.parametrize("distribution", ["uniform", "hammersley", "fibonacci"])
def test_the_dock_holds_exactly_the_current_rays(qtbot, make_window, distribution):
    window = make_window()
    dock = window.hemisphere
    for count in (1, 7, 32, MAX_RAYS):
        window.state.update_settings(ray_count=count, distribution=distribution, seed=5)
        wait_for_frame(qtbot, window)
        assert dock.point_count == count
        rays = sample_rays(count, distribution, 5)
        np.testing.assert_array_equal(dock.points.pos, rays)
        u = uniformity(rays)
        text = dock.figures.text()
        assert f"mean z = {u.mean_z:.4f}" in text
        if u.chi_square is not None:
            assert f"χ² = {u.chi_square:.1f}" in text
            assert ("a random set" in text) == (distribution == "uniform")


def test_a_selected_pixel_shows_its_samples_in_its_normals_basis(qtbot, make_window):
    window = make_window()
    window.state.update_settings(enabled=True, ray_count=40)
    wait_for_frame(qtbot, window)
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)
    probe = wait_probe(qtbot, window, pixel)
    dock = window.hemisphere
    qtbot.waitUntil(lambda: dock.mode == "pixel")
    i = probe.inspection
    assert dock.point_count == 40
    np.testing.assert_allclose(dock.points.pos, (EYE_TO_VIEW @ i.direction.T).T, atol=1e-6)
    # each direction lies on the normal's side: d . n = r.z >= 0
    np.testing.assert_allclose(i.direction @ i.normal, i.rays[:, 2], atol=1e-5)
    blocked = technique("hemisphere").kind("blocked").rgba()
    red = np.all(dock.points.color == np.array(blocked, np.float32), axis=1)
    assert np.count_nonzero(red) == np.count_nonzero(i.blocked) > 0
    assert f"{np.count_nonzero(i.blocked)} of 40 samples blocked" in dock.pixel_figures.text()

    dock.at_pixel.setChecked(False)
    assert dock.mode == "local"
    np.testing.assert_array_equal(dock.points.pos, i.rays)
    window.state.select_pixel(None)
    qtbot.waitUntil(lambda: not dock.at_pixel.isEnabled())
