"""Shader hot reload in the window: an edit in shaders/ is picked up by the watcher; a
shader that breaks keeps its last good program while the window shows the compiler's log
and where the error is; the next edit that builds clears it and shows in the picture."""

import os
import re
import shutil

import numpy as np
import pytest
from PySide6.QtCore import Qt

import gl.programs

from .conftest import ROOT
from .gui_fixtures import gl_error, read_buffers, wait_for_frame

pytestmark = pytest.mark.gui

RELOAD_TIMEOUT_MS = 10000  # the watcher's 200 ms debounce, and a rebuild of every program


@pytest.fixture
def shaders(tmp_path, monkeypatch):
    """A copy of shaders/ that the pipeline (and the window's watcher) read instead."""
    folder = tmp_path / "shaders"
    shutil.copytree(ROOT / "shaders", folder)
    monkeypatch.setattr(gl.programs, "shader_dir", lambda: folder)
    return folder


def save_atomically(path, text):
    """As many editors save: a new file renamed over the old one (a new inode, which the
    watcher must watch again to see the next edit)."""
    tmp = path.with_name(f".{path.name}.swp")
    tmp.write_text(text)
    os.replace(tmp, path)


def break_before_the_stages(source: str) -> tuple[str, int]:
    """The source with a syntax error on the line before ``#if defined VERTEX_SHADER``
    (both stages see it), and that line's number (1-based). Before any #include: see
    tests/test_shader_lines.py for an error after one."""
    lines = source.splitlines()
    index = next(i for i, line in enumerate(lines) if "defined VERTEX_SHADER" in line)
    lines.insert(index, "float broken = ;")
    return "\n".join(lines) + "\n", index + 1


def test_a_broken_shader_keeps_the_last_good_program_until_an_edit_builds(
        qtbot, make_window, shaders):
    window = make_window()
    viewport = window.viewport
    assert str(shaders) in window.shader_watcher.watched
    window.state.toggle_ssao()
    wait_for_frame(qtbot, window)
    before = read_buffers(window, ("visibility", "final"))
    covered = read_buffers(window, ("position",))["position"][..., 2] != 0
    assert before["visibility"][covered].min() < 0.5  # a real SSAO picture to keep
    frame = viewport.frame

    ssao = shaders / "hemisphere" / "hemisphere.glsl"
    source = ssao.read_text()
    broken, line = break_before_the_stages(source)
    with qtbot.waitSignal(window.shader_status.changed, timeout=RELOAD_TIMEOUT_MS):
        save_atomically(ssao, broken)
    assert list(window.shader_status.failures) == ["hemisphere"]
    # the window says where, and shows the log
    assert window.shader_failures.keys() == {"hemisphere"}
    assert window.shader_label.isVisible()
    assert window.shader_label.text() == \
        f"shader error in hemisphere.glsl:{line} — keeping the last good program"
    assert window.shader_log.isVisible()
    assert f"hemisphere.glsl:{line}" in window.shader_log.text()
    assert "error" in window.shader_log.text().lower()
    # the picture goes on: every pass ran again (the reload drops what it had) with the
    # SSAO pass's last good program, so the buffers are the same, bit for bit
    qtbot.waitUntil(lambda: viewport.frame is not frame and viewport.frame.is_current)
    assert "hemisphere" in [t.name for t in viewport.frame.report.ran]
    after = read_buffers(window, ("visibility", "final"))
    np.testing.assert_array_equal(after["visibility"], before["visibility"])
    np.testing.assert_array_equal(after["final"], before["final"])
    assert viewport.gl_errors == []
    assert gl_error(window) == "GL_NO_ERROR"

    # fixed in place (the file that replaced the old one is watched), and a visible edit
    # of the final pass: every pixel red
    final = shaders / "final.glsl"
    red, count = re.subn(r"(\n\s*color = [^;]*;)", r"\1\n    color = vec4(1.0, 0.0, 0.0, 1.0);",
                         final.read_text())
    assert count >= 1, "final.glsl writes no `color = ...;`: update this test's edit"
    ssao.write_text(source)
    final.write_text(red)

    def built_and_red():
        assert window.shader_failures == {}
        assert np.all(read_buffers(window, ("final",))["final"] == [1.0, 0.0, 0.0])

    qtbot.waitUntil(built_and_red, timeout=RELOAD_TIMEOUT_MS)
    assert not window.shader_label.isVisible()
    assert window.shader_label.text() == ""
    assert not window.shader_log.isVisible()
    assert window.shader_log.text() == ""
    np.testing.assert_array_equal(read_buffers(window, ("visibility",))["visibility"],
                                  before["visibility"])
    wait_for_frame(qtbot, window)
    assert viewport.gl_errors == []
    assert gl_error(window) == "GL_NO_ERROR"


def test_f5_reloads_the_shaders_and_the_help_says_so(qtbot, make_window, shaders):
    from inspector.app.keys import help_html

    window = make_window()
    assert window.reload_shaders_action.shortcut().toString() == "F5"
    assert "Reload shaders" in window.reload_shaders_action.text().replace("&", "")
    assert "<b>F5</b>" in help_html()
    reloads = window.shader_status.reloads
    with qtbot.waitSignal(window.shader_status.changed, timeout=RELOAD_TIMEOUT_MS):
        qtbot.keyClick(window.viewport, Qt.Key.Key_F5)
    assert window.shader_status.failures == {}
    assert window.shader_status.reloads == reloads + 1
    assert not window.shader_label.isVisible()
    wait_for_frame(qtbot, window)


def test_a_save_that_changes_nothing_reloads_nothing(qtbot, make_window, shaders):
    window = make_window()
    reloads = window.shader_status.reloads
    blur = shaders / "blur.glsl"
    save_atomically(blur, blur.read_text())  # the same bytes: an editor's "save all"
    (shaders / "notes.txt").write_text("not a shader")  # the folder changes, no shader
    qtbot.wait(800)  # well past the debounce
    assert window.shader_status.reloads == reloads
    blur.write_text(blur.read_text() + "\n// an edit\n")
    qtbot.waitUntil(lambda: window.shader_status.reloads == reloads + 1,
                    timeout=RELOAD_TIMEOUT_MS)
    assert window.shader_failures == {}


def test_a_shader_broken_at_start_comes_back_when_fixed(qtbot, default_scene, gui, shaders):
    from inspector.app.window import MainWindow

    ssao = shaders / "hemisphere" / "hemisphere.glsl"
    source = ssao.read_text()
    broken, _ = break_before_the_stages(source)
    ssao.write_text(broken)
    window = MainWindow(default_scene, persist=False, restore=False)
    qtbot.addWidget(window)
    window.resize(1000, 700)
    window.set_render_size((160, 120))
    window.show()
    qtbot.waitExposed(window)
    viewport = window.viewport
    qtbot.waitUntil(lambda: viewport.failure is not None, timeout=RELOAD_TIMEOUT_MS)
    assert viewport.pipeline is None and "hemisphere.glsl" in viewport.failure
    assert viewport.ctx is not None  # the context stays, for the next try
    with qtbot.waitSignal(window.shader_status.changed, timeout=RELOAD_TIMEOUT_MS):
        save_atomically(ssao, source)
    assert window.shader_status.failures == {}
    assert viewport.pipeline is not None and viewport.failure is None
    window.state.toggle_ssao()
    wait_for_frame(qtbot, window)
    visibility = read_buffers(window, ("visibility",))["visibility"]
    assert visibility.min() < 0.5 and gl_error(window) == "GL_NO_ERROR"
    window.close()
    assert viewport.gl_errors == []
