"""The assignment's keys, pressed on the viewport: each changes the state and the picture,
and re-runs only the passes it affects."""

import numpy as np
import pytest
from PySide6.QtCore import Qt

from gl.rays import DEFAULT_RAY_COUNT, MAX_RAYS
from inspector.results.pictures import to_rgb8

from .gui_fixtures import grab_rgb, read_buffers, wait_for_frame

pytestmark = pytest.mark.gui


def press(qtbot, window, key, shift=False):
    modifier = Qt.KeyboardModifier.ShiftModifier if shift else Qt.KeyboardModifier.NoModifier
    qtbot.keyClick(window.viewport, key, modifier)
    return wait_for_frame(qtbot, window)


def ran(frame):
    return [t.name for t in frame.report.ran]


def test_s_toggles_ssao_which_starts_off(qtbot, make_window):
    window = make_window()
    assert window.state.settings.enabled is False
    assert window.state.values.ray_count == DEFAULT_RAY_COUNT == MAX_RAYS // 2
    off = read_buffers(window)
    np.testing.assert_array_equal(off["visibility"], 1.0)

    frame = press(qtbot, window, Qt.Key.Key_S)
    assert window.state.settings.enabled is True
    assert ran(frame) == ["hemisphere", "final"]  # the g-buffer is reused
    on = read_buffers(window)
    covered = on["position"][..., 2] != 0
    assert on["visibility"][covered].min() < 0.5  # the sponge's holes are occluded
    np.testing.assert_array_equal(on["visibility"][~covered], 1.0)
    darker = off["final"].sum(-1) - on["final"].sum(-1)
    assert darker.min() >= 0
    assert np.count_nonzero(darker > 0.05) > 100

    press(qtbot, window, Qt.Key.Key_S)
    assert window.state.settings.enabled is False
    np.testing.assert_array_equal(read_buffers(window)["final"], off["final"])


def test_r_and_shift_r_change_the_radius_and_rerun_only_ssao(qtbot, make_window):
    window = make_window()
    press(qtbot, window, Qt.Key.Key_S)
    before = read_buffers(window)["visibility"]
    radius = window.state.settings.radius

    frame = press(qtbot, window, Qt.Key.Key_R)
    assert window.state.settings.radius == pytest.approx(radius - 0.01)
    assert ran(frame) == ["hemisphere", "final"]
    smaller = read_buffers(window)["visibility"]
    # a smaller hemisphere reaches fewer occluders: never darker on average, and different
    assert np.abs(smaller - before).max() > 0.1
    assert smaller.mean() > before.mean()

    frame = press(qtbot, window, Qt.Key.Key_R, shift=True)
    frame = press(qtbot, window, Qt.Key.Key_R, shift=True)
    assert window.state.settings.radius == pytest.approx(radius + 0.01)
    assert ran(frame) == ["hemisphere", "final"]
    assert read_buffers(window)["visibility"].mean() < before.mean()


def test_e_and_shift_e_change_the_ray_count_and_the_rays(qtbot, make_window):
    window = make_window()
    press(qtbot, window, Qt.Key.Key_S)
    before = read_buffers(window)["visibility"]
    rays_before = window.viewport.frame.pattern["rays"].copy()

    frame = press(qtbot, window, Qt.Key.Key_E)
    assert window.state.values.ray_count == DEFAULT_RAY_COUNT - 1
    assert ran(frame) == ["hemisphere", "final"]
    assert frame.pattern["rays"].shape == (DEFAULT_RAY_COUNT - 1, 3)
    assert not np.allclose(frame.pattern["rays"], rays_before[: DEFAULT_RAY_COUNT - 1])  # a new set
    assert window.hemisphere.point_count == DEFAULT_RAY_COUNT - 1
    assert np.abs(read_buffers(window)["visibility"] - before).max() > 0.05

    press(qtbot, window, Qt.Key.Key_E, shift=True)
    frame = press(qtbot, window, Qt.Key.Key_E, shift=True)
    assert window.state.values.ray_count == DEFAULT_RAY_COUNT + 1
    assert window.hemisphere.point_count == DEFAULT_RAY_COUNT + 1


@pytest.mark.parametrize(("key", "buffer"), [
    (Qt.Key.Key_1, "diffuse"), (Qt.Key.Key_2, "position"), (Qt.Key.Key_3, "normal"),
    (Qt.Key.Key_4, "depth"), (Qt.Key.Key_5, "material"), (Qt.Key.Key_6, "visibility"),
])
def test_digit_keys_show_that_buffer_as_the_png_files_map_it(qtbot, make_window, key, buffer):
    window = make_window(render_size=None)  # one texel per framebuffer pixel
    press(qtbot, window, Qt.Key.Key_S)
    frame = press(qtbot, window, key)
    assert window.state.buffer == buffer
    data = read_buffers(window, (buffer, "position"))
    foreground = data["position"][..., 2] != 0
    expected = to_rgb8(buffer, data[buffer], foreground, frame.camera.near, frame.camera.far)
    shown = grab_rgb(window.viewport)
    assert shown.shape == expected.shape
    # depth goes through a 256-entry table on the GPU and pyqtgraph's byte table on the CPU
    tolerance = 1 if buffer == "depth" else 0
    assert np.abs(shown.astype(int) - expected).max() <= tolerance

    frame = press(qtbot, window, Qt.Key.Key_0)
    assert window.state.buffer == "final"
    final = read_buffers(window, ("final",))["final"]
    expected = to_rgb8("final", final, foreground)
    np.testing.assert_array_equal(grab_rgb(window.viewport), expected)


def test_the_help_dialog_lists_every_key(qtbot, make_window):
    from inspector.app.keys import KEY_BINDINGS

    window = make_window()
    qtbot.keyClick(window.viewport, Qt.Key.Key_F1)
    qtbot.waitUntil(lambda: window._help is not None and window._help.isVisible())
    text = window._help.text.text()
    for binding in KEY_BINDINGS:
        assert f"<b>{binding.label}</b>" in text
    labels = {binding.label for binding in KEY_BINDINGS}
    assert set("srReE0123456") <= labels
    window._help.close()
