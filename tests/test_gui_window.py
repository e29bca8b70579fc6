"""The window as a whole: no GL error, nothing leaked after closing, files by dialog and
drag and drop (bad ones keep the scene), settings that persist, images under the
`render` command's names, and the `gui` command line."""

import os
import re
import subprocess
import sys

import moderngl
import numpy as np
import pytest
from PIL import Image
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent
from PySide6.QtWidgets import QApplication

from inspector.results.pictures import to_rgb8

from .conftest import MESHES, ROOT
from .gui_fixtures import gl_error, read_buffers, wait_for_frame

pytestmark = pytest.mark.gui


def test_no_gl_error_through_keys_resizes_buffers_and_a_floating_dock(qtbot, make_window):
    window = make_window(render_size=None)
    state = window.state
    state.toggle_ssao()
    for buffer in ("diffuse", "position", "normal", "depth", "material", "visibility",
                   "silhouette", "final"):
        state.set_buffer(buffer)
        wait_for_frame(qtbot, window)
    window.resize(900, 700)
    wait_for_frame(qtbot, window)
    window.set_render_size((320, 240))
    state.set_camera(state.camera.orbit(20, 5).dolly(0.8))
    wait_for_frame(qtbot, window)
    window.hemisphere.setFloating(True)
    qtbot.wait(200)
    window.hemisphere.setFloating(False)
    state.update_settings(ray_count=17)
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: window.hemisphere.point_count == 17)
    assert window.viewport.gl_errors == []
    assert gl_error(window) == "GL_NO_ERROR"


def test_closing_releases_every_gl_object_and_leaves_no_widget(qtbot, gui, default_scene,
                                                               created):
    from PySide6.QtCore import SIGNAL

    from inspector.app.window import MainWindow

    from .conftest import live

    before = set(QApplication.topLevelWidgets())
    window = MainWindow(default_scene, persist=False, restore=False)
    window.show()
    qtbot.waitExposed(window)
    window.state.toggle_ssao()
    window.show_help()
    window.show_error("a message box that is still open at close")
    wait_for_frame(qtbot, window)
    pipeline = window.viewport.pipeline
    objects = live(created)
    assert len(objects) > 15
    frames = SIGNAL("frame_changed(PyObject)")
    listening = window.feed.receivers(frames)
    assert listening >= 2  # the G-buffers and hemisphere docks, the probe, the window...

    window.close()
    assert window.viewport.pipeline is None
    assert pipeline.textures == {}
    assert pipeline.passes == {}
    assert all(isinstance(o.mglo, moderngl.InvalidObject) for o in objects)
    assert live(created) == []
    # the views (the two docks that show frames) no longer listen to the models
    assert window.feed.receivers(frames) == listening - 2
    # the probe and the window itself (its pixel keys), not the views
    assert window.state.receivers(SIGNAL("selection_changed()")) == 2
    window.deleteLater()
    qtbot.waitUntil(lambda: set(QApplication.topLevelWidgets()) <= before)


def test_settings_persist_layout_parameters_and_scene(qtbot, make_window, settings_file):
    scene = str(ROOT / "scenes" / "outlined.toml")
    window = make_window(persist=True, restore=True)
    window.state.update_settings(enabled=True, radius=0.07, ray_count=33, seed=4,
                                 distribution="hammersley", cosine=False, interpolate=True)
    window.state.set_buffer("depth")
    window.load_scene(scene)
    qtbot.waitUntil(lambda: window.state.scene.name == "outlined", timeout=20000)
    window.hemisphere.close()
    window.close()
    assert settings_file.exists()

    again = make_window(persist=True, restore=True, render_size=None)
    s, v = again.state.settings, again.state.values
    assert (s.radius, v.ray_count, v.seed, v.distribution, s.cosine, s.interpolate) == \
        (0.07, 33, 4, "hammersley", False, True)
    assert s.enabled is False  # SSAO always starts off
    assert again.state.buffer == "depth"
    assert again.hemisphere.isHidden()
    assert not again.gbuffers.isHidden()
    qtbot.waitUntil(lambda: again.state.scene.name == "outlined", timeout=20000)


@pytest.mark.parametrize(("name", "content", "message"), [
    ("broken.toml", "name = [unclosed", "not valid TOML"),
    ("broken.obj", "v 0 0 0\nf 1 2 3 4 5\nthis is not a mesh\n", "broken.obj"),
    ("missing.ply", None, "missing.ply"),
])
def test_a_bad_file_gets_a_message_and_the_scene_stays(qtbot, make_window, tmp_path, name,
                                                       content, message):
    window = make_window()
    scene = window.state.scene
    path = tmp_path / name
    if content is not None:
        path.write_text(content)
    window.load_scene(path)
    qtbot.waitUntil(lambda: window.last_error is not None, timeout=20000)
    assert message in window.last_error
    assert "the current scene stays" in window.last_error
    assert "\n" not in window.last_error
    assert "Traceback" not in window.last_error
    assert window._error_box.isVisible()
    assert window.state.scene is scene
    window._error_box.close()
    assert window.viewport.frame.scene is scene


def test_a_dropped_mesh_is_loaded_in_the_worker_with_a_progress_bar(qtbot, make_window):
    window = make_window()
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(MESHES / "teapot.stl"))])
    drop = QDropEvent(QPointF(50, 50), Qt.DropAction.CopyAction, mime,
                      Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
    window.dropEvent(drop)
    assert window.loader.busy
    assert window.progress.isVisible()
    qtbot.waitUntil(lambda: window.state.scene.name == "teapot", timeout=20000)
    assert not window.progress.isVisible()
    frame = wait_for_frame(qtbot, window)
    assert frame.scene.name == "teapot"
    assert "teapot" in window.windowTitle()


def test_save_buttons_write_the_render_commands_files(qtbot, make_window, tmp_path,
                                                     monkeypatch):
    from PySide6.QtWidgets import QFileDialog

    window = make_window(render_size=(96, 64))
    window.state.update_settings(enabled=True, radius=0.05, ray_count=50)
    (tmp_path / "gui").mkdir()
    window.output_folder = tmp_path / "gui"
    # the user takes the name the dialog suggests
    monkeypatch.setattr(QFileDialog, "getSaveFileName",
                        lambda parent, title, suggestion, kinds: (suggestion, kinds))
    wait_for_frame(qtbot, window)
    window.controls.save_viewport.click()
    window.controls.save_visibility.click()
    gui_files = sorted(p.name for p in (tmp_path / "gui").iterdir())
    assert gui_files == ["final_radius0_05_rays50.png", "visibility_radius0_05_rays50.png"]
    data = read_buffers(window, ("visibility", "position"))
    expected = to_rgb8("visibility", data["visibility"], data["position"][..., 2] != 0)
    saved = np.asarray(Image.open(tmp_path / "gui" / "visibility_radius0_05_rays50.png"))
    np.testing.assert_array_equal(saved, expected)

    # the same picture as `ssao-inspector render` (its own process: one GL context each)
    result = subprocess.run(
        [sys.executable, "-m", "inspector", "render", "--size", "96x64", "--rays", "50",
         "--radius", "0.05", "--out", str(tmp_path / "cli")],
        capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    for name in gui_files:
        cli = np.asarray(Image.open(tmp_path / "cli" / name)).astype(int)
        gui = np.asarray(Image.open(tmp_path / "gui" / name)).astype(int)
        np.testing.assert_array_equal(gui, cli, err_msg=name)


def run_gui(*args, env=None, timeout=180):
    return subprocess.run([sys.executable, "-m", "inspector", "gui", *args],
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})})


def test_screenshot_saves_the_whole_window_and_exits(gui, tmp_path):
    shot = tmp_path / "shot.png"
    result = run_gui("--screenshot", str(shot), "--window-size", "1000x700", "--size",
                     "160x120", "--ssao", "--select", "80,70",
                     env={"SSAO_INSPECTOR_SETTINGS": str(tmp_path / "s.ini")})
    assert result.returncode == 0, result.stderr
    assert f"wrote {shot}" in result.stdout
    image = np.asarray(Image.open(shot).convert("RGB"))
    assert image.shape == (700, 1000, 3)
    # the viewport (the middle of the window) is a lit picture, not black
    middle = image[150:450, 300:700]
    assert middle.mean() > 60
    assert middle.std() > 10
    assert not (tmp_path / "s.ini").exists()  # a screenshot neither reads nor writes settings


def test_gui_with_a_bad_scene_is_one_line_and_exit_2(gui, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[[objects]\n")
    result = run_gui(str(bad), "--screenshot", str(tmp_path / "x.png"))
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1
    assert "not valid TOML" in result.stderr
    assert not (tmp_path / "x.png").exists()


def test_gui_without_a_display_says_how_to_get_one(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["QT_QPA_PLATFORM"] = "xcb"
    result = subprocess.run([sys.executable, "-m", "inspector"], capture_output=True,
                            text=True, timeout=60, env=env)
    assert result.returncode == 2
    assert "xvfb-run" in result.stderr
    assert result.stderr.count("\n") == 1


def test_a_window_opens_after_render_ran_in_the_same_process(qtbot, make_window, tmp_path):
    """render's standalone EGL context is current only while it works: left current, it
    kept Qt's GLX context from being made current ("Failed to make context current")."""
    from inspector.main import main

    assert main(["render", "--size", "32x24", "--rays", "4", "--out", str(tmp_path)]) == 0
    window = make_window()
    assert window.viewport.pipeline is not None and window.viewport.frame is not None
    assert gl_error(window) == "GL_NO_ERROR"


def test_benchmark_fps_times_the_three_cases_and_the_passes_each_runs(gui, tmp_path):
    result = run_gui("--benchmark-fps", "2", "--window-size", "1200x800", "--rays", "32",
                     env={"SSAO_INSPECTOR_SETTINGS": str(tmp_path / "s.ini")})
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert "window 1200x800" in lines[0] and "640x480, 32 fibonacci rays" in lines[0]
    cases = {}
    steps = [line for line in lines if line.startswith("rays step")]
    for line in steps:  # a ray-count step: from the key to its frame, and its SSAO time
        match = re.fullmatch(r"rays steps? (?:after a pause|at once)\s+(\d+\.\d) ms from the key "
                             r"to the frame, SSAO (\d+\.\d) ms \(medians of 2; (\d) of 3 drawn "
                             r"by the uniform loop\)", line)
        assert match, line
        assert float(match.group(1)) >= float(match.group(2)) > 0
    assert len(steps) == 2 and steps[0].endswith("0 of 3 drawn by the uniform loop)")
    for line in lines[1:]:
        if line in steps:
            continue
        match = re.fullmatch(r"(.+?)\s+(\d+\.\d+) fps  \(median frame (\d+\.\d) ms; in paintGL "
                             r"(\d+\.\d) ms = \d+\.\d fps; passes: (.+)\)", line)
        assert match, line
        label, fps, frame_ms, paint_ms, passes = match.groups()
        assert float(frame_ms) >= float(paint_ms) > 0
        assert float(fps) == pytest.approx(1000.0 / float(frame_ms), rel=0.01)
        cases[label] = passes
    # orbiting re-runs the g-buffer (with SSAO off, the forward pass stands for it and
    # the final pass); a radius change only the SSAO and final passes
    assert cases == {"SSAO off, orbiting": "forward",
                     "SSAO on, orbiting": "gbuffer, hemisphere, final",
                     "SSAO on, radius changes": "hemisphere, final"}


def test_benchmark_latency_times_each_input_to_the_composite_that_shows_it(gui, tmp_path):
    """Each key and a click, from the input until the window showed its picture and the
    filled pixel inspector: a key that changes a setting runs the SSAO pass (its time is in
    the line), an arrow or a click none; the inspector never comes before the picture."""
    result = run_gui("--benchmark-latency", "1", "--rays", "16",
                     env={"SSAO_INSPECTOR_SETTINGS": str(tmp_path / "s.ini")})
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert "window 1440x900" in lines[0] and "640x480, 16 fibonacci rays" in lines[0]
    rows = {}
    for line in lines[3:]:
        match = re.fullmatch(r"(.+?)\s+(\d+\.\d) \(\s*(\d+)\)\s+(\d+\.\d) \(\s*(\d+)\)\s+"
                             r"(\d+\.\d)\s+(-?\d+\.\d)", line)
        assert match, line
        name, picture, _, inspector, _, passes, rest = match.groups()
        rows[name] = float(picture), float(inspector), float(passes), float(rest)
    assert list(rows) == ["s", "r", "R", "e", "E", "Right", "Left", "Down", "Up", "click",
                          "1st click"]
    for name, (picture, inspector, passes, rest) in rows.items():
        assert 0 < picture <= inspector, name
        assert inspector == pytest.approx(passes + rest, abs=0.11)
        # a setting changed: the SSAO pass ran (and took time); the selection moved: none
        assert (passes > 0) == (name in ("s", "r", "R", "e", "E")), name


def test_the_viewport_keeps_its_picture_behind_a_modal_dialog(qtbot, make_window):
    """While File > Open's dialog is open (its own event loop), the viewport still shows
    the scene, not the background."""
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QFileDialog

    window = make_window()
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    seen = {}

    def look():
        dialogs = [w for w in QApplication.topLevelWidgets()
                   if isinstance(w, QFileDialog) and w.isVisible()]
        seen["dialog"] = bool(dialogs)
        window.viewport.update()  # a repaint while the dialog's loop runs
        QTimer.singleShot(300, lambda: finish(dialogs))

    def finish(dialogs):
        picture = window.viewport.grabFramebuffer()
        rgb = np.asarray(picture.constBits(), np.uint8).reshape(
            picture.height(), picture.bytesPerLine())[:, :picture.width() * 4]
        seen["std"] = float(rgb.reshape(picture.height(), picture.width(), 4)[..., :3].std())
        for dialog in dialogs:
            dialog.reject()

    QTimer.singleShot(1000, look)
    window.open_scene_dialog()  # returns when the dialog is rejected
    assert seen["dialog"]
    assert seen["std"] > 20  # the scene's picture: a plain background is nearly uniform
