"""The command line's edges that come before any window: the window's flags, or a scene,
given without `gui`, and a missing library of Qt's xcb plugin named (Qt's own message
blames another)."""

from __future__ import annotations

import pytest

from gl.context import GLUnavailableError
from inspector.app import launch
from inspector.main import main


def test_the_windows_flags_work_without_the_gui_command(capsys):
    assert main(["--rays", "0"]) == 2  # refused before any window, as gui --rays 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--rays" in err and "invalid choice" not in err
    assert main(["--no-such-flag"]) == 2  # the gui's flags were read: only this one is not
    err = capsys.readouterr().err
    assert "unrecognized arguments: --no-such-flag" in err and "invalid choice" not in err


def test_a_scene_or_folder_without_the_gui_command_opens_the_window(capsys, tmp_path):
    # an empty folder: the window's command read it (no "invalid choice"), and refused it
    assert main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "a folder opens as the scene" in err
    assert main(["no-such-scene.toml"]) == 2  # not a path: argparse's own word for it
    assert "invalid choice" in capsys.readouterr().err


def test_a_missing_xcb_library_is_named_with_the_setup_command(monkeypatch):
    found = {"xcb-keysyms": None}
    assert launch.missing_xcb_libraries(lambda name: found.get(name, "lib")) == \
        ["libxcb-keysyms1"]
    monkeypatch.setenv("QT_QPA_PLATFORM", "xcb")
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(launch, "missing_xcb_libraries", lambda: ["libxcb-icccm4"])
    with pytest.raises(GLUnavailableError, match=r"needs libxcb-icccm4, not installed: run "
                                                 r"`bash \.ci/setup` as root"):
        launch._check_display()
