"""Every kind of bad file, dropped on the window: one message, on one line, that names the
file (and the key, for a scene file), in the status bar and a message box; the scene and
the picture stay as they were."""

import logging
import os

import pytest
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDropEvent

from .conftest import MESHES
from .gui_fixtures import wait_for_frame

pytestmark = pytest.mark.gui

MINIMAL_SCENE = """[camera]
eye = [0.0, 2.0, 4.0]
target = [0.0, 0.0, 0.0]

[[objects]]
type = "plane"
size = 4.0
[objects.material]
id = 1
"""
TRUNCATED = "truncated"  # the first third of bunny.ply, cut in the middle of a line

BAD_FILES = [  # (file name, content, what the message must say)
    ("not_toml.toml", "name = [unclosed\n", "not valid TOML"),
    ("binary.toml", b"\xff\xfe\x00garbage", "not a text file"),
    ("unknown_key.toml", "colour = [1, 1, 1]\n" + MINIMAL_SCENE, "unknown key 'colour'"),
    ("wrong_type.toml", 'ambient = "bright"\n' + MINIMAL_SCENE,
     "ambient: expected a number, got str 'bright'"),
    ("missing_mesh.toml", MINIMAL_SCENE.replace('type = "plane"\nsize = 4.0',
                                                'type = "mesh"\nfile = "nothing.obj"'),
     "no such mesh file"),
    ("empty.ply", b"", "cannot read mesh"),
    ("header_only.ply", b"ply\nformat ascii 1.0\nelement vertex 3\n", "cannot read mesh"),
    ("truncated.ply", TRUNCATED, "holds no triangles"),
    ("corrupt.obj", "v 0 0 0\nf 1 2 3 4 5\nthis is not a mesh\n", "cannot read mesh"),
    ("corrupt.stl", bytes(range(256)) * 2, "cannot read mesh"),
    ("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n",
     "1 vertices have NaN or infinite coordinates"),
    ("missing.obj", None, "no such mesh file"),
]


def drop(window, path):
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(path))])
    event = QDropEvent(QPointF(50, 50), Qt.DropAction.CopyAction, mime,
                       Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier)
    window.dropEvent(event)


@pytest.mark.parametrize(("name", "content", "message"), BAD_FILES,
                         ids=[name for name, _, _ in BAD_FILES])
def test_a_dropped_bad_file_gets_one_message_and_the_scene_stays(
        qtbot, make_window, tmp_path, caplog, name, content, message):
    path = tmp_path / name
    if content == TRUNCATED:
        data = (MESHES / "bunny.ply").read_bytes()
        path.write_bytes(data[: len(data) // 3])
    elif isinstance(content, bytes):
        path.write_bytes(content)
    elif content is not None:
        path.write_text(content)
    window = make_window()
    scene, frame = window.state.scene, window.viewport.frame
    caplog.set_level(logging.WARNING, logger="inspector")
    caplog.clear()

    drop(window, path)
    qtbot.waitUntil(lambda: not window.loader.busy, timeout=20000)
    error = window.last_error
    assert error is not None
    assert message in error
    assert name in error  # the file is named (a missing mesh: the scene that names it)
    assert error.endswith("(the current scene stays)")
    assert "\n" not in error and "Traceback" not in error
    # one message: logged once, in the status bar and in the (open) message box
    shown = [r.getMessage() for r in caplog.records if r.name.startswith("inspector")]
    assert shown == [error]
    assert window.statusBar().currentMessage() == error
    assert window._error_box.isVisible() and window._error_box.text() == error
    window._error_box.close()
    # the scene and its picture stay
    assert window.state.scene is scene
    assert wait_for_frame(qtbot, window).scene is scene
    assert window.viewport.frame.camera == frame.camera
    assert "SSAO Inspector — " + scene.name == window.windowTitle()
    assert os.path.exists(path) == (content is not None)
