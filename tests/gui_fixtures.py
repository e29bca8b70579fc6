"""Fixtures of the window tests (marked ``gui``): a main window on the X server that
pytest-xvfb starts (Qt's xcb platform: the offscreen one has no OpenGL here), with its
QSettings in a temporary file, so no test reads or writes the user's settings.

Loaded from tests/conftest.py through ``pytest_plugins``.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

# Before any QApplication exists: the xcb platform (GLX through Mesa), and shared GL
# contexts, which a QOpenGLWidget in a floating dock needs.
os.environ["QT_QPA_PLATFORM"] = "xcb"


def pytest_configure(config):
    from PySide6.QtCore import QCoreApplication, Qt

    QCoreApplication.setAttribute(Qt.ApplicationAttribute.AA_ShareOpenGLContexts)


@pytest.fixture
def settings_file(tmp_path, monkeypatch):
    from inspector.app.persistence import SETTINGS_ENV

    path = tmp_path / "settings" / "inspector.ini"
    monkeypatch.setenv(SETTINGS_ENV, str(path))
    return path


@pytest.fixture
def gui(qapp, settings_file):
    """The QApplication on an X server; skips (with the reason) where there is none."""
    if not os.environ.get("DISPLAY"):
        pytest.skip("no X server: install Debian's xvfb so that pytest-xvfb can start one")
    return qapp


@pytest.fixture
def make_window(gui, qtbot, default_scene):
    """Open main windows; each is closed (releasing its GL objects) after the test."""
    from inspector.app.window import MainWindow

    made = []

    def make(scene=None, render_size=(192, 144), persist=False, restore=False, **kwargs):
        window = MainWindow(scene or default_scene, persist=persist, restore=restore,
                            **kwargs)
        qtbot.addWidget(window)
        window.resize(1200, 800)
        if render_size is not None:
            window.set_render_size(render_size)
        window.show()
        qtbot.waitExposed(window)
        # shortcuts go to the active window (there is no window manager on Xvfb to do it)
        window.activateWindow()
        qtbot.waitActive(window)
        window.viewport.setFocus()
        made.append(window)
        wait_for_frame(qtbot, window)
        return window

    yield make
    for window in made:
        errors = list(window.viewport.gl_errors)
        window.close()
        assert errors == [], f"GL errors during the test: {errors}"
        assert window.viewport.render_error is None


def wait_for_frame(qtbot, window, timeout=30000):
    """Wait until the viewport has painted the current state (and the docks followed)."""
    viewport = window.viewport

    def painted():
        frame = viewport.frame
        assert viewport.failure is None, viewport.failure
        assert viewport.render_error is None, viewport.render_error
        assert frame is not None
        assert frame.is_current
        assert frame.settings == window.state.settings
        assert frame.camera == window.state.camera
        assert frame.scene is window.state.scene
        assert window.state.buffer in frame.available or window.state.buffer in (
            "silhouette", "error_converged", "error_raytraced")

    viewport.update()
    qtbot.waitUntil(painted, timeout=timeout)
    qtbot.wait(10)  # the frame's announcement is queued after the paint
    # the ray hemisphere draws the rays of quick frames once they stop
    qtbot.waitUntil(lambda: window.hemisphere.shows(viewport.frame), timeout=timeout)
    return viewport.frame


def read_buffers(window, names=("position", "normal", "visibility", "final")):
    """Buffers of the viewport's current frame, read back through the pipeline."""
    return window.viewport.read_now(names)


def grab_rgb(viewport) -> np.ndarray:
    """The viewport's framebuffer as an (H, W, 3) uint8 array, top row first."""
    from PySide6.QtGui import QImage

    image = viewport.grabFramebuffer().convertToFormat(QImage.Format.Format_RGB888)
    h, w = image.height(), image.width()
    data = np.frombuffer(image.constBits(), dtype=np.uint8, count=image.sizeInBytes())
    return data.reshape(h, image.bytesPerLine())[:, : 3 * w].reshape(h, w, 3).copy()


def gl_error(window) -> str:
    """glGetError of the viewport's context (made current for the query)."""
    viewport = window.viewport
    viewport.makeCurrent()
    try:
        return viewport.ctx.error
    finally:
        viewport.doneCurrent()
