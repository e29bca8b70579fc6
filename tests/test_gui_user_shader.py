"""The window with the user's own shader (--shader FILE): a technique of its own in the
Controls dock, its pass run in the viewport (the same visibility as render's pipeline), the
status bar naming the file, and the pixel inspector setting it beside the assignment's
reference, not calling their difference a bug of the project's twin."""

import numpy as np
import pytest

from .conftest import ROOT
from .gui_fixtures import wait_for_frame
from .test_gui_inspector import wait_probe
from .test_gui_techniques import choose

pytestmark = pytest.mark.gui
SHADER = ROOT / "tests" / "shaders" / "no_cosine.fp"


@pytest.fixture
def user(user_shaders):
    return user_shaders(SHADER)


def test_the_users_shader_in_the_window(user, qtbot, make_window, tmp_path):
    from inspector.main import main

    # render's picture of the same frame first (its own GL context, released after)
    out = tmp_path / "out"
    assert main(["render", "--shader", str(SHADER), "--size", "192x144", "--npz",
                 "--out", str(out)]) == 0
    rendered = np.load(next(out.glob("*.npz")))["visibility"]
    window = make_window()
    box = window.controls.technique
    titles = [box.itemText(i) for i in range(box.count())]
    assert f"your shader: {SHADER.name} (assignment contract)" in titles
    choose(qtbot, window, user.name)
    window.state.update_settings(enabled=True)
    frame = wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: f"rays into {SHADER.name}" in window.params_label.text())
    shown = frame.buffer("visibility")
    assert frame.size == (192, 144)
    np.testing.assert_allclose(shown, rendered, atol=1e-6)  # the same pass, the same frame
    # a pixel: the user's value beside the reference's, no "agree"/"DIFFER" verdict
    rows, cols = np.nonzero((shown < 0.9) & (shown > 0.1))
    pixel = (int(cols[len(cols) // 2]), int(rows[len(rows) // 2]))
    window.state.select_pixel(pixel)
    wait_probe(qtbot, window, pixel)
    verdict = window.inspector.verdict.text()
    assert f"your {SHADER.name} {shown[pixel[1], pixel[0]]:.6f}" in verdict
    assert "the assignment's reference" in verdict
    assert "DIFFER" not in verdict and " · agree (" not in verdict  # no twin's verdict


def test_saving_the_users_shader_reruns_it_and_an_error_keeps_the_last_good(
        user_shaders, qtbot, make_window, tmp_path):
    path = tmp_path / "mine.fp"
    good = SHADER.read_text()
    path.write_text(good)
    spec = user_shaders(path)
    window = make_window()
    choose(qtbot, window, spec.name)
    window.state.update_settings(enabled=True)
    first = wait_for_frame(qtbot, window).buffer("visibility")
    covered = first < 1.0
    path.write_text(good.replace("gl_FragColor = vec4(v, v, v, 1.0);",
                                 "gl_FragColor = vec4(0.25);"))
    qtbot.waitUntil(lambda: np.allclose(
        wait_for_frame(qtbot, window).buffer("visibility")[covered], 0.25), timeout=20000)
    path.write_text(good.replace("float open = 0.0;", "float open = ;"))
    qtbot.waitUntil(lambda: f"user_{spec.name}" in window.viewport.shaders.failures,
                    timeout=20000)
    log = window.viewport.shaders.failures[f"user_{spec.name}"]
    line = next(i for i, s in enumerate(good.splitlines(), 1) if "float open = 0.0;" in s)
    assert log.startswith(f"mine.fp:{line}:")
    window.viewport.update()
    assert np.allclose(wait_for_frame(qtbot, window).buffer("visibility")[covered], 0.25)


def test_the_pixel_inspector_runs_each_ray_alone_through_the_users_shader(user_shaders, qtbot,
                                                                          make_window):
    """A pixel of a shader whose rays are not turned into the normal's frame: each ray's
    verdict from the shader alone beside the reference's at its best turn, the rays that
    differ marked in the table and on the hemisphere dock."""
    path = ROOT / "tests" / "shaders" / "eye_space_rays.fp"
    spec = user_shaders(path)
    window = make_window()
    choose(qtbot, window, spec.name)
    window.state.update_settings(enabled=True)
    shown = wait_for_frame(qtbot, window).buffer("visibility")
    rows, cols = np.nonzero((shown < 0.7) & (shown > 0.3))
    pixel = (int(cols[len(cols) // 2]), int(rows[len(rows) // 2]))
    window.state.select_pixel(pixel)
    probe = wait_probe(qtbot, window, pixel)
    qtbot.waitUntil(lambda: window.probe.probe.user_match is not None, timeout=10000)
    match = window.probe.probe.user_match
    assert len(match.yours_open) == 64 and len(match.disagree) > 0
    model = window.inspector.table.model().sourceModel() \
        if hasattr(window.inspector.table.model(), "sourceModel") \
        else window.inspector.table.model()
    titles = [f.title for f in model.fields]
    assert titles[1:4] == ["yours", "reference (turned)", "differs"]
    assert "rays disagree with the assignment's reference" in window.inspector.verdict.text()
    qtbot.waitUntil(lambda: "differ in eye_space_rays.fp (magenta)" in
                    window.hemisphere.pixel_figures.text(), timeout=10000)
    del probe


def test_your_shader_dock_sets_it_against_the_reference_and_lists_the_worst_pixels(
        user_shaders, qtbot, make_window, tmp_path, capsys):
    """The "Your shader" dock comes to the front when the technique becomes the user's:
    RMSE and bias against the assignment's reference (render's figures for the same
    frame), the floor's verdict (a shader without cosine weighting is beyond it, a correct
    one within), and the worst pixels as a list; a click on a row selects that pixel."""
    from PySide6.QtCore import Qt

    from inspector.main import main

    correct = ROOT / "tests" / "shaders" / "assignment_correct.fp"
    assert main(["render", "--shader", str(SHADER), "--size", "192x144",
                 "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    mistaken, right = user_shaders(SHADER), user_shaders(correct)
    window = make_window()
    model = window.user_diagnosis
    window.state.update_settings(enabled=True)
    choose(qtbot, window, mistaken.name)
    qtbot.waitUntil(lambda: model.diagnosis is not None and model.diagnosis.name == SHADER.name,
                    timeout=30000)
    assert window.user_shader.isVisible()
    d = model.diagnosis
    assert f"RMSE {d.rmse:.4f}, bias {d.bias:+.4f}" in printed  # render's, the same frame
    assert "beyond the floor" in window.user_shader.floor.text()
    rows = window.user_shader.rows()
    assert 1 <= len(rows) == window.user_shader.table.rowCount() <= 10
    assert np.isclose(abs(d.worst[0].difference), np.nanmax(np.abs(d.difference)))
    made = model.computed
    qtbot.wait(500)
    assert model.computed == made  # its own render does not set off another
    table = window.user_shader.table
    rect = table.visualItemRect(table.item(min(2, len(rows) - 1), 0))
    qtbot.mouseClick(table.viewport(), Qt.MouseButton.LeftButton, pos=rect.center())
    assert window.state.selected_pixel == rows[min(2, len(rows) - 1)]
    qtbot.wait(300)
    assert model.computed == made  # a selection is not a new frame
    floors = model.floors
    choose(qtbot, window, right.name)  # the same g-buffer, rays and radius: the same floor
    qtbot.waitUntil(lambda: model.diagnosis is not None and model.diagnosis.name == correct.name,
                    timeout=30000)
    assert model.floors == floors
    assert "within the floor" in window.user_shader.floor.text()
    assert model.diagnosis.rmse < d.rmse
    choose(qtbot, window, "gtao")
    qtbot.waitUntil(lambda: model.diagnosis is None)
    assert "the project's own" in window.user_shader.summary.text()


def test_open_your_shader_makes_the_window_again_with_it(qtbot, make_window, monkeypatch):
    """File > Open your shader…: a file of neither contract is a message and nothing
    changes; a shader is checked, registered and the window made again with it as the
    technique (every dock lists it), the scene, camera, radius, selection and rays kept."""
    from dataclasses import replace

    from PySide6.QtWidgets import QFileDialog

    from gl.techniques import BUILT_IN, TECHNIQUES, unregister
    from gl.user.shader import read_user_shader
    from gl.user.technique import technique_name

    window = make_window()
    window.state.update_settings(enabled=True, radius=0.13)
    camera = window.state.camera
    window.state.set_camera(replace(camera, eye=tuple(e * 1.1 for e in camera.eye)))
    window.state.select_pixel((90, 70))
    wait_for_frame(qtbot, window)
    broken = ROOT / "tests" / "shaders" / "syntax_error.fp"
    monkeypatch.setattr(QFileDialog, "getOpenFileName",
                        staticmethod(lambda *a, **k: (str(broken), "")))
    window.menus.open_shader_action.trigger()
    assert f"{broken.name}:" in window.last_error and "stays" in window.last_error
    assert window.isVisible() and window.successor is None
    assert set(TECHNIQUES) == BUILT_IN
    monkeypatch.setattr(QFileDialog, "getOpenFileName",
                        staticmethod(lambda *a, **k: (str(SHADER), "")))
    name = technique_name(read_user_shader(SHADER))
    try:
        window.menus.open_shader_action.trigger()
        new = window.successor
        assert new is not None and new.isVisible() and not window.isVisible()
        s = new.state.settings
        assert (s.technique, s.radius, s.enabled) == (name, 0.13, True)
        assert new.state.camera == window.state.camera != camera
        assert new.state.selected_pixel == (90, 70)
        assert new.state.render_size == (192, 144)
        box = new.controls.technique
        assert f"your shader: {SHADER.name} (assignment contract)" in \
            [box.itemText(i) for i in range(box.count())]
        frame = wait_for_frame(qtbot, new)
        assert frame.settings.technique == name
        qtbot.waitUntil(lambda: new.user_diagnosis.diagnosis is not None, timeout=30000)
        assert new.user_shader.isVisible()
    finally:
        if window.successor is not None:
            window.successor.close()
        unregister(name)
