"""The window with real scenes: the wheel walks toward the point under the cursor (into an
interior), the camera is copied as TOML and saved with its scene, the normal-map toggle
reads the scene again, and a scene's notes show however it was opened."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gl.scene.loading import camera_from_toml, load_scene

from .gui_fixtures import wait_for_frame

pytestmark = pytest.mark.gui
ROOT = Path(__file__).resolve().parent.parent


def _wheel(widget, position, steps: int = 1) -> None:
    from PySide6.QtCore import QPoint, QPointF, Qt
    from PySide6.QtGui import QWheelEvent
    from PySide6.QtWidgets import QApplication

    event = QWheelEvent(QPointF(position), QPointF(widget.mapToGlobal(position)), QPoint(0, 0),
                        QPoint(0, 120 * steps), Qt.MouseButton.NoButton,
                        Qt.KeyboardModifier.NoModifier, Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(widget, event)


def test_the_wheel_walks_toward_the_point_under_the_cursor(qtbot, make_window):
    window = make_window(render_size=(160, 120))
    viewport = window.viewport
    window.state.update_settings(enabled=True)  # the frames hold a g-buffer
    frame = wait_for_frame(qtbot, window)
    position = frame.buffer("position")
    rows, cols = np.nonzero(position[..., 2] != 0)
    pick = len(rows) // 3
    pixel = (int(cols[pick]), int(rows[pick]))
    where = viewport.texel_center(*pixel)
    point = viewport.world_point_at(where)
    assert point is not None
    before = window.state.camera
    for _ in range(6):
        _wheel(viewport, where.toPoint())
    after = window.state.camera
    # nearer the point, by 0.88^6 of the distance, and the point where it was on screen
    d0 = np.linalg.norm(np.subtract(before.eye, point))
    d1 = np.linalg.norm(np.subtract(after.eye, point))
    assert d1 == pytest.approx(d0 * 0.88 ** 6, rel=1e-6)
    aspect = frame.size[0] / frame.size[1]
    for camera in (before, after):
        clip = camera.projection(aspect) @ camera.view() @ np.array([*point, 1.0])
        ndc = clip[:2] / clip[3]
        np.testing.assert_allclose(ndc, _ndc_of(before, aspect, point), atol=1e-9)
    # over the background the wheel zooms toward the target, as before
    assert viewport.world_point_at(viewport.texel_center(0, 0)) is None


def _ndc_of(camera, aspect, point):
    clip = camera.projection(aspect) @ camera.view() @ np.array([*point, 1.0])
    return clip[:2] / clip[3]


def test_the_camera_is_copied_as_toml_and_comes_back_with_its_scene(qtbot, make_window,
                                                                   settings_file):
    from PySide6.QtWidgets import QApplication

    window = make_window(persist=True, restore=True)
    moved = window.state.camera.orbit(35.0, -10.0).dolly(0.8)
    window.state.set_camera(moved)
    window.copy_camera_action.trigger()
    text = QApplication.clipboard().text()
    copied = camera_from_toml(text)
    np.testing.assert_allclose(copied.eye, moved.eye, rtol=1e-5)
    np.testing.assert_allclose(copied.target, moved.target, rtol=1e-5, atol=1e-6)
    assert copied.fov == pytest.approx(moved.fov)
    assert "--eye=" in text and "--target=" in text
    window.close()
    again = make_window(persist=True, restore=True, render_size=None)
    np.testing.assert_allclose(again.state.camera.eye, moved.eye, rtol=1e-5)


def test_notes_show_however_the_scene_came_and_normal_maps_toggle_reloads(
        qtbot, make_window, tmp_path):
    from tests.gltf_builder import tilted_normal_map_square

    g, _ = tilted_normal_map_square(30.0)
    g.json["extensionsUsed"] = ["KHR_materials_sheen"]
    path = g.save(tmp_path / "bumpy.gltf")
    scene = load_scene(path)
    assert scene.notes
    window = make_window(scene=scene)
    assert "KHR_materials_sheen" in window.statusBar().currentMessage()  # named at launch
    assert window.notes_action.isEnabled()
    box = window.show_scene_notes()
    assert "KHR_materials_sheen" in box.informativeText()
    box.close()
    square = next(o.material.id for o in scene.objects if o.kind == "mesh")
    buffers = window.viewport.read_now(("normal", "material"))
    on = buffers["material"] == square
    assert on.sum() > 100
    bent = buffers["normal"][on][:, :3]
    window.normal_maps_action.trigger()  # off: the scene is read again without them
    qtbot.waitUntil(lambda: window.state.scene is not scene and not window.loader.busy,
                    timeout=20000)
    assert window.state.scene.normal_maps is False
    wait_for_frame(qtbot, window)
    flat = window.viewport.read_now(("normal",))["normal"][on][:, :3]
    turned = np.degrees(np.arccos(np.clip(np.sum(bent * flat, axis=1), -1, 1)))
    assert np.abs(turned - 30.0).max() < 0.5  # the map's 30 degrees, and only with it


def test_a_replayed_frame_in_the_window(qtbot, make_window, tmp_path):
    """A frame saved by render --npz --truth, opened in the window: it is drawn at its own
    size whatever the window's, its visibility is the one render computed, the camera does
    not move, and the accuracy dock's truth is the frame's own."""
    from gl.replay import frame_scene, load_frame
    from inspector.main import main

    from .test_gui_accuracy import compute

    out = tmp_path / "out"
    assert main(["render", "--size", "120x90", "--npz", "--truth", "--out", str(out)]) == 0
    npz = next(out.glob("*.npz"))
    arrays = np.load(npz)
    scene = frame_scene(load_frame(npz))
    window = make_window(scene=scene, render_size=None)
    window.state.update_settings(enabled=True)
    frame = wait_for_frame(qtbot, window)
    assert frame.size == (120, 90)
    # shown at its own aspect ratio, not stretched over the widget (4:3 in a wider one)
    _, _, w, h = window.viewport.display_rect
    assert window.viewport.framebuffer_size != (w, h)
    assert abs(w / h - 120 / 90) < 0.02, (w, h)
    np.testing.assert_allclose(frame.buffer("visibility"), arrays["visibility"], atol=1e-6)
    camera = window.state.camera
    _wheel(window.viewport, window.viewport.rect().center(), 3)
    assert window.state.camera == camera
    refs = compute(qtbot, window)
    np.testing.assert_array_equal(refs.raytraced, arrays["truth"])
    assert refs.backend == "the file's AO pass"
    # wherever a truth is named, it is the frame's AO pass, never "ray-traced"
    dock = window.accuracy
    texts = [dock.reference.itemText(i) for i in range(dock.reference.count())]
    assert "RMSE vs the frame's AO pass (total error)" in texts
    assert not any("ray-traced" in t for t in texts)
    dock.reference.setCurrentIndex(dock.reference.findData("raytraced"))
    assert dock.plot.axes["left"].labelText == "RMSE vs the frame's AO pass"
    assert not dock.truth_rays.isEnabled()
    combo = window.controls.buffer
    error_item = combo.itemText(combo.findData("error_raytraced"))
    assert error_item == "SSAO − the frame's AO pass (error map)"
    window.state.set_buffer("error_raytraced")
    qtbot.waitUntil(lambda: "showing SSAO − the frame's AO pass (error map)"
                    in window.params_label.text())
    from .test_gui_accuracy import wait_probe

    rows, cols = np.nonzero(arrays["position"][..., 2] != 0)
    pixel = (int(cols[len(cols) // 2]), int(rows[len(rows) // 2]))
    window.state.select_pixel(pixel)
    wait_probe(qtbot, window, pixel)
    qtbot.waitUntil(lambda: window.probe.probe.references is not None)
    truth = float(arrays["truth"][pixel[1], pixel[0]])
    verdict = window.inspector.verdict.text()
    assert f"the frame's AO pass {truth:.6f}" in verdict and "ray-traced" not in verdict


def test_reset_layout_and_a_saved_layout_too_big_for_the_screen(qtbot, make_window):
    """Docks > Reset layout brings the docks back; a layout saved on a larger screen is not
    restored (Qt would shrink the window and keep the docks' sizes: slivers)."""
    window = make_window(persist=True, restore=True)
    window.gbuffers.hide()
    window.inspector.hide()
    window.reset_layout_action.trigger()
    assert window.gbuffers.isVisible() and window.inspector.isVisible()
    screen = window.screen().availableGeometry()
    window.resize(screen.width() * 3, screen.height() * 3)  # a larger screen's window
    qtbot.wait(50)
    assert window.frameGeometry().width() > screen.width()
    window.close()
    from inspector.app.window import MainWindow

    resets = []
    original = MainWindow.reset_layout
    MainWindow.reset_layout = lambda self: (resets.append(1), original(self))
    try:
        again = MainWindow(window.state.scene, persist=True, restore=True)  # as restored
    finally:
        MainWindow.reset_layout = original
    assert resets == [1]  # the saved layout was not restored: the first one instead
    qtbot.addWidget(again)
    size = again.frameGeometry().size()
    assert size.width() <= screen.width() and size.height() <= screen.height()
    assert not again.gbuffers.isHidden()
    again.close()
