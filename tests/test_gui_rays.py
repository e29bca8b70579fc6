"""Controls: Load rays…: the user's own rays into the hemisphere pass in the window,
checked first (the findings on the Ray hemisphere dock and in the status bar); a file that
is not N x 3 numbers is a message and changes nothing; "Settings' rays" goes back."""

import numpy as np
import pytest
from PySide6.QtWidgets import QFileDialog

from .gui_fixtures import wait_for_frame

pytestmark = pytest.mark.gui


def _answer(monkeypatch, path):
    monkeypatch.setattr(QFileDialog, "getOpenFileName",
                        staticmethod(lambda *a, **k: (str(path), "")))


def test_load_rays_in_the_window(qtbot, make_window, monkeypatch, tmp_path):
    from inspector.main import main

    rng = np.random.default_rng(3)
    rays = rng.normal(size=(50, 3))
    rays /= np.linalg.norm(rays, axis=1, keepdims=True)  # a full-sphere set
    good = tmp_path / "sphere.txt"
    np.savetxt(good, rays, fmt="%.9f", delimiter=", ")
    out = tmp_path / "out"
    assert main(["render", "--rays-file", str(good), "--size", "192x144", "--npz",
                 "--out", str(out)]) == 0
    rendered = np.load(next(out.glob("*.npz")))["visibility"]
    window = make_window()
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    bad = tmp_path / "bad.txt"
    bad.write_text("0 0 1\n0.5 0.5 nope\n")
    _answer(monkeypatch, bad)
    window.controls.load_rays.click()
    assert "line 2" in window.last_error and window.state.ray_set is None
    _answer(monkeypatch, good)
    window.controls.load_rays.click()
    assert window.state.ray_set is not None
    below = int((rays[:, 2] < 0).sum())
    frame = wait_for_frame(qtbot, window)
    np.testing.assert_allclose(frame.pattern["rays"], rays, atol=1e-6)
    np.testing.assert_allclose(frame.buffer("visibility"), rendered, atol=1e-6)
    qtbot.waitUntil(lambda: f"{below} of 50 rays point below" in
                    window.hemisphere.figures.text(), timeout=10000)
    assert "50 rays from sphere.txt" in window.params_label.text()
    assert window.controls.load_rays.text() == "Rays: sphere.txt (50)"
    window.controls.clear_rays.click()
    frame = wait_for_frame(qtbot, window)
    assert window.state.ray_set is None and len(frame.pattern["rays"]) == 64


def test_gui_rays_file_starts_with_the_users_rays(qtbot, gui, settings_file, tmp_path, capsys):
    """`gui --rays-file FILE`: the window starts with those rays, as Load rays… gives them
    (its findings on stderr); a file with text in it, or rays for a technique that takes
    none, is one line and exit 2 before any window."""
    from inspector.app.launch import open_window
    from inspector.main import main

    from .test_gui_new_user import gui_args

    rays = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [0.0, 0.6, 0.9]])  # the last: 1.08
    good = tmp_path / "three.txt"
    np.savetxt(good, rays, fmt="%.6f")
    window = open_window(gui_args("--rays-file", str(good), "--ssao", "--size", "96x64"))
    qtbot.addWidget(window)
    window.show()
    assert "ray 2 has length 1.08167: 1 of 3 rays" in capsys.readouterr().err
    assert window.state.ray_set is not None and window.state.ray_set.source == "three.txt"
    frame = wait_for_frame(qtbot, window)
    np.testing.assert_allclose(frame.pattern["rays"], rays, atol=1e-6)
    assert window.controls.load_rays.text() == "Rays: three.txt (3)"
    window.close()
    bad = tmp_path / "bad.txt"
    bad.write_text("0 0 1\nzero zero one\n")
    assert main(["gui", "--rays-file", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "line 2" in err
    assert main(["gui", "--technique", "gtao", "--rays-file", str(good)]) == 2
    assert "not gtao" in capsys.readouterr().err
