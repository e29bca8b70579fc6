"""The user's own assets in the window: a textured glTF opens as its parts; a big file
loads in the worker with progress and Cancel while the window answers; File > Z is up
reads the file again standing; a bad asset is one message and the scene stays."""

from __future__ import annotations

import numpy as np
import pytest
from PySide6.QtCore import QTimer

from . import assets
from .conftest import MESHES
from .gui_fixtures import read_buffers, wait_for_frame
from .test_gui_bad_files import drop

pytestmark = pytest.mark.gui


def test_a_textured_gltf_opens_as_its_parts_and_draws_its_textures(qtbot, make_window,
                                                                    tmp_path):
    path, _ = assets.textured_scene(tmp_path, "glb")
    window = make_window(render_size=(240, 180))
    window.load_scene(path)
    qtbot.waitUntil(lambda: window.state.scene_path == path, timeout=20000)
    scene = window.state.scene
    assert [o.name for o in scene.objects] == ["ground", "textured/checker", "textured/crate",
                                               "textured/crate_copy", "textured/painted"]
    message = window.statusBar().currentMessage()
    assert "5 objects" in message and f"{scene.triangle_count:,} triangles" in message
    wait_for_frame(qtbot, window)
    data = read_buffers(window, ("diffuse", "material"))
    ids = {o.name: o.material.id for o in scene.objects}
    crate = data["material"] == ids["textured/crate"]
    assert crate.sum() > 20
    # the crate's two stripes, through its factor: more than one colour on it
    colours = np.unique(data["diffuse"][crate][:, :3].round(2), axis=0)
    assert len(colours) > 1
    assert not window.viewport.gl_errors


def test_a_big_file_loads_in_the_worker_with_progress_and_cancel(qtbot, make_window, tmp_path):
    """While a 1.3 M-triangle scan is being read and smoothed, the window answers (its
    timers run), the status bar counts the steps and offers Cancel; Cancel keeps the
    scene. Loading it again to the end shows it."""
    path = assets.noisy_icosphere(tmp_path, subdivisions=8)
    window = make_window()
    scene = window.state.scene
    ticks = []
    timer = QTimer(window)
    timer.timeout.connect(lambda: ticks.append(1))
    timer.start(20)
    window.load_scene(path)
    assert window.loader.busy
    # counted: the file read, the parts to make (1 here) and the scene
    qtbot.waitUntil(lambda: window.progress.maximum() > 1, timeout=20000)
    assert window.progress.isVisible() and window.cancel_load.isVisible()
    before = len(ticks)
    qtbot.wait(1000)  # the worker smooths the scan (about 2.5 s) meanwhile
    assert window.loader.busy
    assert len(ticks) - before >= 10  # of 50: the event loop ran (numpy lets go of the GIL)
    window.cancel_load.click()
    assert not window.loader.busy and not window.cancel_load.isVisible()
    assert "cancelled; the current scene stays" in window.statusBar().currentMessage()
    qtbot.wait(3000)  # a worker that was mid-step finishes it: its scene is dropped
    assert window.state.scene is scene
    window.load_scene(path)
    qtbot.waitUntil(lambda: window.state.scene_path == path, timeout=60000)
    assert window.state.scene.triangle_count == 1_310_720 + 2
    assert len(ticks) > 20
    timer.stop()
    wait_for_frame(qtbot, window, timeout=60000)


def test_z_is_up_reads_the_mesh_again_standing(qtbot, make_window):
    window = make_window()
    window.load_scene(MESHES / "teapot.stl")
    qtbot.waitUntil(lambda: window.state.scene.name == "teapot", timeout=20000)

    def height():
        lo, hi = window.state.scene.objects[1].bounds
        return hi[1] - lo[1]

    lying = height()
    assert not window.z_up_action.isChecked()
    window.z_up_action.trigger()
    qtbot.waitUntil(lambda: window.state.scene.up == "z", timeout=20000)
    assert window.z_up_action.isChecked()
    assert height() == pytest.approx(lying * 29.481 / 39.308, rel=1e-3)
    wait_for_frame(qtbot, window)
    window.z_up_action.trigger()
    qtbot.waitUntil(lambda: window.state.scene.up == "y", timeout=20000)
    assert height() == pytest.approx(lying)


@pytest.mark.parametrize(("make", "message"), [
    ("gltf_missing_bin", "its buffer 'missing_bin.bin' is missing"),
    ("gltf_undecodable_texture", "does not decode"),
    ("point_cloud", "a point cloud of 1000 points"),
    ("lines_only", "only lines"),
    ("truncated_glb", "buffers[0] (the binary chunk) holds"),
])
def test_a_dropped_bad_asset_is_one_message_and_the_scene_stays(qtbot, make_window, tmp_path,
                                                                 make, message):
    path = getattr(assets, make)(tmp_path)
    window = make_window()
    scene = window.state.scene
    drop(window, path)
    qtbot.waitUntil(lambda: not window.loader.busy, timeout=20000)
    error = window.last_error
    assert message in error and path.name in error and "\n" not in error
    assert error.endswith("(the current scene stays)")
    window._error_box.close()
    assert window.state.scene is scene


def test_a_drag_draws_a_big_mesh_by_its_proxy_and_the_mesh_when_it_stops(
        qtbot, make_window, tmp_path, monkeypatch):
    """While the camera is dragged, a big mesh is drawn by its proxy and the status bar
    says so; those frames are not the models' (the pixel inspector, the accuracy, the
    G-buffers dock wait); on release the mesh is drawn and published."""
    from PySide6.QtCore import QPoint, Qt

    from gl.scene import assets as asset_module

    monkeypatch.setattr(asset_module, "PROXY_ABOVE", 10_000)
    monkeypatch.setattr(asset_module, "PROXY_TRIANGLES", 2_000)
    path = assets.noisy_icosphere(tmp_path, subdivisions=5)
    window = make_window(render_size=(192, 144))
    window.load_scene(path)
    qtbot.waitUntil(lambda: window.state.scene_path == path, timeout=20000)
    assert window.state.scene.objects[1].geometry.proxy is not None
    wait_for_frame(qtbot, window)
    viewport, feed = window.viewport, window.feed
    published = []
    feed.frame_changed.connect(published.append)
    centre = QPoint(viewport.width() // 2, viewport.height() // 2)
    qtbot.mousePress(viewport, Qt.MouseButton.LeftButton, pos=centre)
    for i in range(1, 6):
        qtbot.mouseMove(viewport, centre + QPoint(8 * i, 0))
        qtbot.waitUntil(lambda: viewport.frame.camera == window.state.camera, timeout=10000)
    assert viewport.moving and viewport.frame.proxy
    assert published == []  # none of the drag's frames went to the models
    qtbot.waitUntil(lambda: "proxy while moving" in window.passes_label.own, timeout=5000)
    qtbot.mouseRelease(viewport, Qt.MouseButton.LeftButton, pos=centre + QPoint(40, 0))
    qtbot.waitUntil(lambda: bool(published) and not published[-1].proxy, timeout=10000)
    assert not viewport.moving and published[-1].camera == window.state.camera
    assert feed.frame is published[-1]
