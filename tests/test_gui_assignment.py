"""The assignment in the window: "As the assignment" follows its text (and the
g-buffer's precision re-runs the g-buffer), the framework's folder opens its scene with its
starting values, its orbit camera turns as the framework's does under the mouse, e / E stop
at its MAX_RAYS, and File > Compare with image shows the example, the inspector and the
difference side by side."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QWheelEvent
from PySide6.QtWidgets import QApplication

from gl.techniques import follows_assignment, technique

from .gui_fixtures import read_buffers, wait_for_frame
from .pa4_files import FRAMEWORK, needs_pa4
from .test_pa4 import framework_eye

pytestmark = pytest.mark.gui


def test_as_the_assignment_follows_the_text_and_back(qtbot, make_window):
    window = make_window()
    box = window.controls.assignment
    assert not box.isChecked()
    before = read_buffers(window, ("position",))["position"]
    box.click()
    frame = wait_for_frame(qtbot, window)
    s = window.state.settings
    assert follows_assignment(s) and box.isChecked()
    v = technique("hemisphere").values(s)
    assert v.distribution == "uniform" and not v.own_texel and s.gbuffer == "framework"
    assert "gbuffer" in [t.name for t in frame.report.ran]  # the precision is the g-buffer's
    after = read_buffers(window, ("position",))["position"]
    assert not np.array_equal(before, after)
    assert "as the assignment" in window.params_label.toolTip()
    # one departure put back: the box says it no longer follows the text
    window.controls.widget("hemisphere", "own_texel").click()
    wait_for_frame(qtbot, window)
    assert not box.isChecked()
    box.click()  # on again, then off: the inspector's own rules
    wait_for_frame(qtbot, window)
    box.click()
    wait_for_frame(qtbot, window)
    v = technique("hemisphere").values(window.state.settings)
    assert v.distribution == "fibonacci" and v.own_texel
    assert window.state.settings.gbuffer == "float32"


@needs_pa4
def test_the_frameworks_folder_opens_its_scene_and_navigates_as_the_framework(qtbot,
                                                                            make_window):
    window = make_window()
    with qtbot.waitSignal(window.loader.loaded, timeout=120000):
        window.load_scene(FRAMEWORK)
    wait_for_frame(qtbot, window)
    state = window.state
    assert state.scene.name == "pa4" and state.scene_path == FRAMEWORK
    spec = technique("hemisphere")
    assert spec.values(state.settings).ray_count == 50 and state.settings.radius == 0.1
    np.testing.assert_allclose(state.camera.eye, framework_eye(15, 50, -40), atol=1e-9)
    # a drag of 30 px right and 10 up turns longitude by -30 and latitude by +10 degrees
    viewport = window.viewport
    centre = QPoint(viewport.width() // 2, viewport.height() // 2)
    qtbot.mousePress(viewport, Qt.MouseButton.LeftButton, pos=centre)
    for step in range(1, 11):
        qtbot.mouseMove(viewport, centre + QPoint(3 * step, -step))
    qtbot.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=centre + QPoint(30, -10))
    np.testing.assert_allclose(state.camera.eye, framework_eye(15, 20, -30), atol=1e-9)
    # a wheel notch away from the user: 3 units nearer
    event = QWheelEvent(QPointF(centre), QPointF(viewport.mapToGlobal(centre)), QPoint(0, 0),
                        QPoint(0, 120), Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                        Qt.ScrollPhase.NoScrollPhase, False)
    QApplication.sendEvent(viewport, event)
    np.testing.assert_allclose(state.camera.eye, framework_eye(12, 20, -30), atol=1e-9)
    # E stops at the shader's MAX_RAYS
    for _ in range(60):
        state.step_samples(+1)
    assert spec.values(state.settings).ray_count == 100


def test_compare_with_an_image_shows_the_three_pictures(qtbot, make_window, tmp_path):
    window = make_window()
    window.state.update_settings(enabled=True)
    window.state.update_values("hemisphere", distribution="uniform", seed=4, ray_count=16)
    wait_for_frame(qtbot, window)
    # an example: the default scene's own view at 160x120, another seed, as a bare canvas
    from inspector.main import main

    assert main(["render", "--size", "160x120", "--rays", "16", "--distribution", "uniform",
                 "--seed", "9", "--radius", "0.1", "--out", str(tmp_path)]) == 0
    example = tmp_path / "default-radius0_1-rays16.png"
    Image.open(tmp_path / "visibility_radius0_1_rays16.png").save(example)
    with qtbot.waitSignal(window.comparing.model.finished, timeout=120000):
        window.comparing.compare(example)
    dialog = window.comparing.dialog
    assert dialog is not None and dialog.isVisible()
    figures = dialog.figures
    assert figures["canvas"] == [160, 120] and figures["settings"]["seed"] == 4
    assert 0.5 < figures["ratio"] < 2.0
    assert all(not label.pixmap().isNull() for label in dialog.pictures)
    assert "noise floor" in dialog.report.toPlainText()
    assert "ratio" in window.statusBar().currentMessage()
    # a bad image: one line in the window, the dialog's last result kept
    bad = tmp_path / "bad-radius0_1-rays16.png"
    bad.write_text("not a picture")
    with qtbot.waitSignal(window.comparing.model.failed, timeout=120000):
        window.comparing.compare(bad)
    assert "not an image" in window.last_error
    assert dialog.figures is figures


def test_a_folder_no_scene_reads_is_a_message_and_the_scene_stays(qtbot, make_window,
                                                                   tmp_path):
    window = make_window()
    scene = window.state.scene
    with qtbot.waitSignal(window.loader.failed, timeout=60000):
        window.load_scene(tmp_path)
    assert "a folder opens as the scene that reads its files" in window.last_error
    assert "lacks models/default-scene.obj" in window.last_error
    assert window.state.scene is scene
