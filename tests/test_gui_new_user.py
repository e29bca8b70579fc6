"""What a new user's first hour with the window found (each test fails without its fix):
settings that survive a scene on the command line, one pixel convention, keys that work
wherever the focus is, saving that asks where, the depth view's range, the status bar,
the pixel inspector's columns, orbiting and the rest."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt

from .conftest import ROOT
from .gui_fixtures import wait_for_frame

pytestmark = pytest.mark.gui


def gui_args(*argv):
    from inspector.main import build_parser

    return build_parser().parse_args(["gui", *argv])


def test_a_scene_on_the_command_line_keeps_the_saved_parameters_and_layout(
        qtbot, gui, settings_file, default_scene):
    """`gui scenes/default.toml` applies the saved radius, ray count and layout; a flag
    overrides one for this run and is not written back on quit."""
    from inspector.app.launch import open_window
    from inspector.app.persistence import open_settings

    first = open_window(gui_args())
    qtbot.addWidget(first)
    first.show()
    first.state.update_settings(radius=0.12, ray_count=66, seed=5)
    first.hemisphere.close()
    first.close()

    window = open_window(gui_args(str(ROOT / "scenes" / "default.toml"), "--rays", "32"))
    qtbot.addWidget(window)
    window.show()
    qtbot.waitExposed(window)
    s, v = window.state.settings, window.state.values
    assert (s.radius, v.ray_count, v.seed) == (0.12, 32, 5)  # saved, but --rays for this run
    assert window.hemisphere.isHidden()  # the saved layout
    window.state.update_settings(radius=0.13)  # the user's own change is saved
    window.close()
    q = open_settings()
    assert float(q.value("ssao/radius")) == 0.13
    assert int(q.value("ssao/hemisphere/ray_count")) == 66  # not the flag's 32
    assert int(q.value("ssao/hemisphere/seed")) == 5


def drag(qtbot, widget, start: QPoint, delta: QPoint, steps: int = 20) -> None:
    qtbot.mousePress(widget, Qt.MouseButton.LeftButton, pos=start)
    for i in range(1, steps + 1):
        qtbot.mouseMove(widget, start + delta * (i / steps))
    qtbot.mouseRelease(widget, Qt.MouseButton.LeftButton, pos=start + delta)


def test_a_long_vertical_drag_stops_short_of_the_pole(qtbot, make_window):
    """A 200-pixel drag down turned the camera over the top and under the ground, upside
    down; the elevation now stops at 89 degrees and the view keeps its up."""
    from gl.camera import MAX_ELEVATION

    window = make_window(render_size=None)
    viewport, state = window.viewport, window.state
    start = state.camera.elevation()
    drag(qtbot, viewport, QPoint(viewport.width() // 2, 20), QPoint(0, 200))
    camera = state.camera
    assert start < camera.elevation() <= MAX_ELEVATION + 1e-9
    assert camera.view()[1, :3] @ np.array(camera.up) > 0  # not upside down
    for _ in range(3):  # more drags the same way stay at the limit
        drag(qtbot, viewport, QPoint(viewport.width() // 2, 20), QPoint(0, 200))
    assert state.camera.elevation() == pytest.approx(MAX_ELEVATION)
    wait_for_frame(qtbot, window)


def test_the_orbit_turns_as_far_for_a_drag_across_a_small_or_a_large_view(qtbot, make_window):
    """The orbit's speed follows the view's size: a drag over a tenth of its height turns
    the camera by the same angle whatever the height."""
    window = make_window(render_size=None)
    viewport, state = window.viewport, window.state
    turns = []
    for height in (300, 600):
        window.resize(1200, height + 300)
        qtbot.waitUntil(lambda h=height: abs(viewport.height() - h) < 250)
        state.reset_camera()
        state.set_camera(state.camera.orbit(0.0, -state.camera.elevation()))  # level
        before = state.camera.elevation()
        step = viewport.height() // 10
        drag(qtbot, viewport, QPoint(viewport.width() // 2, 10), QPoint(0, step), steps=4)
        turns.append((state.camera.elevation() - before) * viewport.height() / step)
    assert turns[0] == pytest.approx(turns[1], rel=0.05)
    assert turns[0] == pytest.approx(200.0, rel=0.05)


def test_every_pixel_coordinate_counts_from_the_top_left(qtbot, make_window, tmp_path):
    """The selected pixel, the table's projected positions and texels, the exports, the
    status bar and the G-buffers dock all count (x, y) from the top-left, and say so."""
    import csv

    from .test_gui_inspector import click_pixel, partly_occluded_pixel, wait_probe

    window = make_window()
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)
    probe = wait_probe(qtbot, window, pixel)
    i = probe.inspection
    on = i.texel[:, 0] >= 0
    assert on.sum() > 10
    # a sample's texel is where it projects, in the same convention
    np.testing.assert_array_equal(np.floor(i.image_xy[on]).astype(int), i.texel[on])
    # near the selected pixel: the first samples of a small radius land close to it
    assert np.abs(i.image_xy[on] - (np.array(pixel) + 0.5)).max() < 60
    model = window.inspector.model
    titles = [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())]
    assert "projected (x, y)" in titles and "texel (x, y)" in titles
    assert f"pixel ({pixel[0]}, {pixel[1]}) from top-left" in window.inspector.summary.text()
    path = window.saving.export_samples(tmp_path / "samples.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for row, xy, texel in zip(rows, i.image_xy, i.texel, strict=True):
        if texel[0] >= 0:
            assert int(float(row["image_xy_x"])) == int(row["texel_x"]) == texel[0]
            assert int(float(row["image_xy_y"])) == int(row["texel_y"]) == texel[1]
            assert float(row["image_xy_y"]) == pytest.approx(float(xy[1]), abs=1e-4)
    window.gbuffers.refresh()
    assert window.gbuffers.describe("final", *pixel).startswith(
        f"pixel ({pixel[0]}, {pixel[1]}) from top-left")


def test_the_table_shows_what_decides_a_sample_first(qtbot, make_window):
    from gl.techniques.hemisphere.twin import HemisphereInspection

    titles = [f.title for f in HemisphereInspection.fields]
    assert titles[:6] == ["#", "blocked", "weight", "contribution", "stored z", "sample z"]
    window = make_window()
    window.resize(1366, 768)
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    window.state.select_pixel((96, 100))
    qtbot.waitUntil(lambda: window.inspector.model.rowCount() > 0, timeout=20000)
    table = window.inspector.table
    header = table.horizontalHeader()
    # those six columns are within the table's width, with no scrolling
    right = header.sectionViewportPosition(5) + header.sectionSize(5)
    assert 0 < right <= table.viewport().width()


@pytest.mark.parametrize("size", [(1366, 768), (1440, 900)])
def test_the_status_bar_fields_keep_their_room_and_say_their_frame(qtbot, make_window, size):
    """The fields (what ran, the value under the cursor, the settings, the frame rate) sit
    side by side in fixed shares whatever their texts (a long one is elided, whole in its
    tooltip); a message takes the first field's place for its time and gives it back; what
    ran names its frame and technique, so that it is never read as another frame's."""
    from inspector.app.window import STATUS_FIELDS, STATUS_INTERVAL_MS

    window = make_window(render_size=None)
    window.resize(*size)
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    qtbot.wait(STATUS_INTERVAL_MS + 100)
    fields = [getattr(window, name) for name in STATUS_FIELDS]

    def geometry():
        return [field.geometry().getRect() for field in fields]

    rooms = geometry()
    for (x, _, w, _), (next_x, _, _, _) in itertools.pairwise(rooms):
        assert w >= 40 and x + w <= next_x  # side by side, never over each other
    assert "fps" in window.fps_label.text()  # no interaction yet: idle, with its bound
    window.viewport.hovered.emit((40, 30))
    assert "showing" not in window.hover_label.text() and ": final " in \
        window.hover_label.text()
    window.state.step_radius(+1)  # the g-buffer is reused
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: "reused gbuffer" in window.passes_label.text(),
                    timeout=STATUS_INTERVAL_MS * 8)

    def names_the_latest(name):
        frame = window.viewport.frame  # (the G-buffers dock may have asked for one more)
        return window.passes_label.text().startswith(f"frame {frame.version}, {name}: ran ")

    qtbot.waitUntil(lambda: names_the_latest("hemisphere rays"), timeout=STATUS_INTERVAL_MS * 8)
    window.state.update_settings(technique="gtao")
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: names_the_latest("GTAO"), timeout=STATUS_INTERVAL_MS * 8)
    window.state.set_buffer("depth")
    wait_for_frame(qtbot, window)
    assert ": depth " in window.hover_label.text()  # not the old buffer's name
    window.statusBar().showMessage("loading /a/very/long/path/to/a/scene/file/that/goes/on/"
                                   "and/on/sponza.gltf …", 300)
    assert window.passes_label.text().startswith("loading ")
    assert window.passes_label.elided and "sponza.gltf" in window.passes_label.toolTip()
    window.viewport.hovered.emit(None)
    assert geometry() == rooms  # texts and messages changed no field's room
    qtbot.waitUntil(lambda: window.passes_label.text().startswith("frame "), timeout=3000)
    assert window.statusBar().currentMessage() == ""


def test_saving_asks_where_and_remembers_the_folder(qtbot, make_window, tmp_path, monkeypatch,
                                                    settings_file):
    """The save buttons open a dialog in the last folder with render's name suggested,
    write where the user says, remember that folder, and write nothing on Cancel."""
    from PySide6.QtWidgets import QFileDialog

    from inspector.app.persistence import open_settings

    asked = []
    answers = [str(tmp_path / "first" / "mine.png"), "", str(tmp_path / "second" / "again")]

    def dialog(parent, title, suggestion, kinds):
        asked.append(suggestion)
        return answers.pop(0), kinds

    monkeypatch.setattr(QFileDialog, "getSaveFileName", dialog)
    (tmp_path / "first").mkdir()
    (tmp_path / "second").mkdir()
    window = make_window(render_size=(96, 64), persist=True)
    window.state.update_settings(enabled=True, radius=0.05, ray_count=50)
    wait_for_frame(qtbot, window)
    window.controls.save_viewport.click()
    assert (tmp_path / "first" / "mine.png").is_file()
    assert asked[0].endswith("final_radius0_05_rays50.png")
    window.controls.save_visibility.click()  # cancelled
    assert asked[1] == str(tmp_path / "first" / "visibility_radius0_05_rays50.png")
    assert sorted(p.name for p in (tmp_path / "first").iterdir()) == ["mine.png"]
    window.controls.save_visibility.click()
    assert (tmp_path / "second" / "again.png").is_file()  # the extension added
    assert window.last_error is None
    window.close()
    assert open_settings().value("output/folder") == str(tmp_path / "second")


def test_the_keys_work_wherever_the_focus_is_but_in_a_text_field(qtbot, make_window):
    """After a click on a checkbox, the arrow keys, Esc and `s` still reach the window; a
    text field being edited keeps them."""
    window = make_window()
    state = window.state
    state.select_pixel((50, 40))
    box = window.controls.cosine
    qtbot.mouseClick(box, Qt.MouseButton.LeftButton)  # focus on the checkbox (and a toggle)
    assert window.focusWidget() is box
    cosine = state.settings.cosine
    qtbot.keyClick(box, Qt.Key.Key_Right)
    qtbot.keyClick(box, Qt.Key.Key_Down)
    assert state.selected_pixel == (51, 41)
    enabled = state.settings.enabled
    qtbot.keyClick(box, Qt.Key.Key_S)
    assert state.settings.enabled is not enabled
    qtbot.keyClick(box, Qt.Key.Key_Escape)
    assert state.selected_pixel is None
    assert state.settings.cosine is cosine  # the keys did not toggle the box

    state.select_pixel((50, 40))
    field = window.accuracy.axes["rays"]
    window.accuracy.show()
    window.accuracy.raise_()
    field.setFocus()
    qtbot.waitUntil(lambda: field.hasFocus())
    text = field.text()
    enabled = state.settings.enabled
    qtbot.keyClick(field, Qt.Key.Key_Left)
    qtbot.keyClick(field, Qt.Key.Key_S)
    assert field.text() != text and "s" in field.text()  # typed into the field
    assert state.settings.enabled is enabled and state.selected_pixel == (50, 40)


def test_after_a_dialog_the_next_key_is_the_windows(qtbot, make_window, monkeypatch):
    """The first `s` after the file dialog closed was lost: the window takes the focus
    back (no window manager gives it back on Xvfb)."""
    from PySide6.QtCore import QTimer
    from PySide6.QtWidgets import QApplication, QDialog, QFileDialog

    def dialog(parent, *args):  # a real window that takes the focus, closed by the user
        box = QDialog()
        box.show()
        box.activateWindow()
        QTimer.singleShot(300, box.reject)
        box.exec()
        return "", ""

    monkeypatch.setattr(QFileDialog, "getOpenFileName", dialog)
    window = make_window()
    window.open_scene_dialog()
    qtbot.waitUntil(lambda: QApplication.activeWindow() is window)
    enabled = window.state.settings.enabled
    qtbot.keyClick(QApplication.focusWidget(), Qt.Key.Key_S)
    assert window.state.settings.enabled is not enabled


def test_the_depth_view_spreads_the_objects_over_the_colour_map(qtbot, make_window):
    """Stretching distance linearly over the foreground (the far ground included) left the
    objects nearly one yellow; the view now spans the colour map over them, and says what
    range it shows."""
    from inspector.results import colormaps
    from inspector.results.pictures import DEPTH_COLORMAP, to_rgb8

    from .gui_fixtures import read_buffers

    window = make_window(render_size=(320, 240))
    window.state.set_buffer("depth")
    frame = wait_for_frame(qtbot, window)
    data = read_buffers(window, ("depth", "position", "material"))
    foreground = data["position"][..., 2] != 0
    rgb = to_rgb8("depth", data["depth"], foreground, frame.camera.near, frame.camera.far)
    table = colormaps.to_bytes(DEPTH_COLORMAP, np.linspace(0, 1, 256)).astype(int)
    objects = foreground & (data["material"] != 1)  # not the ground (material 1)
    index = np.abs(rgb[objects][:, None, :].astype(int) - table[None]).sum(axis=2).argmin(axis=1)
    assert index.std() > 30  # of 255 (linear distance: about 12)
    assert (index > 0.8 * 255).mean() < 0.6  # not nearly all the bright end
    qtbot.waitUntil(lambda: "depth 1/d<br>" in window.gbuffers.titles["depth"].text,
                    timeout=5000)
    # a title that widened its column would shrink every linked view: they stay alike
    widths = [view.width() for view in window.gbuffers.views.values()]
    assert max(widths) < 1.05 * min(widths), widths
    qtbot.waitUntil(lambda: "showing depth (distance as 1/d, " in window.params_label.text())


def test_an_error_map_is_shown_large_on_a_double_click(qtbot, make_window, tmp_path):
    """A double click on an error map shows it in the viewport, as the dock pictures it,
    and saves as it shows; with no references the viewport says why instead, and saving
    it says so."""
    from PIL import Image

    from inspector.results.pictures import error_rgb8

    from .gui_fixtures import grab_rgb
    from .test_gui_accuracy import compute

    window = make_window(render_size=None)
    window.resize(900, 640)
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    window.state.set_buffer("error_converged")  # before any reference
    wait_for_frame(qtbot, window)
    assert "no references" in window.viewport.overlay.note
    assert window.saving.save_image("error_converged", tmp_path / "none.png") is None
    assert "no references" in window.last_error and not (tmp_path / "none.png").exists()
    window.state.set_buffer("final")
    frame = wait_for_frame(qtbot, window)
    model = window.accuracy_model
    refs = compute(qtbot, window, converged_rays=128, truth_rays=16)
    view = window.gbuffers.views["error_raytraced"]
    centre = view.mapViewToScene(QPointF(frame.size[0] / 2, frame.size[1] / 2))
    where = window.gbuffers.graphics.mapFromScene(centre)
    graphics = window.gbuffers.graphics.viewport()
    window.state.select_pixel((5, 7))
    qtbot.mouseClick(graphics, Qt.MouseButton.LeftButton, pos=where)  # as a real double click
    qtbot.mouseDClick(graphics, Qt.MouseButton.LeftButton, pos=where)
    qtbot.mouseRelease(graphics, Qt.MouseButton.LeftButton, pos=where)
    qtbot.waitUntil(lambda: window.state.buffer == "error_raytraced")
    assert window.state.selected_pixel == (5, 7)  # the double click did not move it
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: window.viewport.overlay.note == "")
    expected = error_rgb8(model.error_maps["error_raytraced"], refs.mask, model.error_limit)
    window.viewport.update()
    wait_for_frame(qtbot, window)
    shown = grab_rgb(window.viewport)
    assert shown.shape == expected.shape  # one texel a pixel
    np.testing.assert_array_equal(shown, expected)
    # saving the view writes what it shows (it raised KeyError: the pipeline has no such
    # buffer)
    saved = window.saving.save_image(window.state.buffer, tmp_path / "error.png")
    with Image.open(saved) as image:
        np.testing.assert_array_equal(np.asarray(image.convert("RGB")), expected)


def test_text_changing_in_the_docks_never_makes_the_references_stale(qtbot, make_window):
    """The chain a user met: references computed with the render size following the
    window, then the docks' texts change (the accuracy dock's own, a pixel selected and
    cleared, a refused sweep); the viewport keeps its size, the references stay current,
    and a sweep runs."""
    from .test_gui_accuracy import compute

    window = make_window(render_size=None)
    window.resize(1000, 700)
    window.state.update_settings(enabled=True, ray_count=8)
    wait_for_frame(qtbot, window)
    model, dock, viewport = window.accuracy_model, window.accuracy, window.viewport
    dock.show()
    dock.raise_()
    dock.run_sweep.click()  # refused: no references yet, said in red
    assert "compute them first" in dock.source.text()
    size = (viewport.width(), viewport.height())
    compute(qtbot, window, converged_rays=64, truth_rays=8)
    assert "compute them first" not in dock.source.text()  # the refusal is gone
    window.state.select_pixel((40, 30))
    qtbot.waitUntil(lambda: window.probe.probe is not None, timeout=20000)
    wait_for_frame(qtbot, window)
    window.inspector.clear.click()
    wait_for_frame(qtbot, window)
    qtbot.wait(100)
    assert (viewport.width(), viewport.height()) == size
    assert model.current_references() is model.references, model.stale_reason
    # a size the user does make stale them, but they are kept, and said so
    window.resize(1200, 700)
    qtbot.waitUntil(lambda: model.stale_reason is not None)
    assert model.references is not None and "kept for" in dock.status.text()
    window.resize(1000, 700)
    qtbot.waitUntil(lambda: model.current_references() is model.references)
    dock.axes["rays"].setText("4")
    dock.axes["distributions"].setText("fibonacci")
    dock.interleave.setCurrentText("plain")
    dock.run_sweep.click()
    qtbot.waitUntil(lambda: not model.sweep.busy, timeout=60000)
    assert model.sweep.stopped is None and model.curves is not None


def test_the_accuracy_plots_tags_never_collide_and_it_can_be_enlarged(qtbot, make_window,
                                                                     tmp_path):
    """At the default window size the point tags overlapped and the x axis's title ran into
    the legend: tags are now placed clear of each other and of the markers (or hidden when
    there is no room), and the plot opens larger in a window of its own."""
    import json

    from .test_plot import CROWDED

    window = make_window()
    window.resize(1440, 900)
    dock = window.accuracy
    dock.show()
    dock.raise_()
    records = [{"rays": int(n), "distribution": label.split()[0],
                "interleave": label.endswith("interleaved"), "ssao_ms": ms,
                "rmse_converged": e, "rmse_raytraced": t}
               for label, mss, es, ts, rays in CROWDED
               for n, ms, e, t in zip(rays, mss, es, ts, strict=True)]
    path = tmp_path / "bench.json"
    path.write_text(json.dumps({"size": [640, 480], "records": records}))
    assert dock.load_file(path)

    def check(plot) -> int:
        plot.place_tags()
        frame = plot.view.sceneBoundingRect()
        shown = [t for t in plot.tags if t.isVisible()]
        boxes = [t.mapRectToScene(t.boundingRect()) for t in shown]
        for i, box in enumerate(boxes):
            assert frame.contains(box)
            assert not any(box.intersects(other) for other in boxes[i + 1:])
            for x, y in plot.points:
                c = plot.view.mapViewToScene(QPointF(x, y))
                assert not box.contains(c)
        # the x axis's title stays above the legend
        axis = plot.axes["bottom"]
        title = axis.label.mapRectToScene(axis.label.boundingRect())
        bottom = plot.graphics.mapFromScene(title.bottomLeft()).y()
        legend_top = plot.legend.mapTo(plot, QPoint(0, 0)).y()
        assert plot.graphics.mapTo(plot, QPoint(0, bottom)).y() <= legend_top
        return len(shown)

    qtbot.waitUntil(lambda: dock.plot.tags and dock.plot.view.width() > 50)
    qtbot.wait(100)  # the view's range follows the new curves
    in_dock = check(dock.plot)
    assert len(dock.plot.tags) == 36 and in_dock >= 6
    dock.enlarge.click()
    big = dock.enlarged.plot
    qtbot.waitExposed(dock.enlarged)
    qtbot.waitUntil(lambda: big.view.width() > 600)
    qtbot.wait(100)
    enlarged = check(big)
    assert enlarged > in_dock and enlarged >= 30
    # it says which error it shows, on its axis and in its title, and labels the decades'
    # 1-2-5 steps above 0.1 too
    for plot in (dock.plot, big):
        assert plot.axes["left"].labelText == "RMSE vs converged"
    assert dock.enlarged.windowTitle() == f"Accuracy vs cost — {dock.reference.currentText()}"
    dock.reference.setCurrentIndex(1)
    assert big.axes["left"].labelText == "RMSE vs ray-traced truth"
    axis = big.axes["left"]
    big.view.setYRange(math.log10(0.015), math.log10(0.35), padding=0)
    qtbot.wait(50)
    low, high = axis.range
    values = [v for _, ticks in axis.tickValues(low, high, axis.height()) for v in ticks]
    shown = [float(t) for t in axis.tickStrings(values, 1.0, 1.0) if t]
    assert {0.02, 0.05, 0.1, 0.2} <= set(shown)
    assert 0.3 in shown, shown  # the range's top, 0.24 decades past 0.2, is labelled too


def test_a_ray_count_step_after_a_pause_needs_no_new_program(qtbot, make_window):
    """While the window is idle the programs of the neighbouring ray counts are built and
    drawn once; an e or E then draws with a ready program (no uniform-loop note, no
    first-draw compile), and the status bar says when the uniform loop draws instead."""
    from inspector.viewport import IDLE_BUILD_MS

    window = make_window()
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    pipeline = window.viewport.pipeline
    for key in (Qt.Key.Key_E, Qt.Key.Key_E):
        qtbot.wait(IDLE_BUILD_MS * 6)  # idle: the neighbours are built
        count = window.state.values.ray_count
        ahead = pipeline.ambient_pass.unrolled(pipeline.frame_state(), {"RAY_COUNT": count + 1})
        assert pipeline.programs.drawn("hemisphere/hemisphere.glsl", ahead)  # before the key
        qtbot.keyClick(window.viewport, key, Qt.KeyboardModifier.ShiftModifier)
        frame = wait_for_frame(qtbot, window)
        assert window.state.values.ray_count == count + 1
        assert "hemisphere" in [t.name for t in frame.report.ran]
        assert frame.report.notes == {}, frame.report.notes


def test_keys_and_drags_faster_than_frames_drop_frames_not_input(qtbot, make_window):
    """Input that comes faster than frames (a loaded machine, a held key) is all taken:
    the state follows every key and every drag step at once, and frames are skipped."""
    window = make_window(render_size=None)
    state, viewport = window.state, window.viewport
    state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    paints, radius = viewport.paint_count, state.settings.radius
    for _ in range(20):  # typed faster than the SSAO frames they ask for
        qtbot.keyClick(viewport, Qt.Key.Key_R, Qt.KeyboardModifier.ShiftModifier)
    assert state.settings.radius == pytest.approx(radius + 20 * 0.01)
    wait_for_frame(qtbot, window)
    assert viewport.paint_count - paints < 20
    paints, yaw = viewport.paint_count, state.camera
    start = QPoint(viewport.width() // 2, viewport.height() // 2)
    drag(qtbot, viewport, start, QPoint(120, 0), steps=40)
    assert state.camera != yaw
    wait_for_frame(qtbot, window)
    assert viewport.paint_count - paints < 40


def test_an_error_escaping_a_slot_is_said_in_the_window(qtbot, make_window, capsys):
    """The window's excepthook: a bug in a slot gets a message in the window (and the
    traceback on stderr for a report), and the window goes on rendering."""
    window = make_window()
    try:
        raise KeyError("unknown buffer(s): error_raytraced")
    except KeyError as exc:
        window.report_unexpected(type(exc), exc, exc.__traceback__)
    assert window.last_error.startswith("unexpected error, KeyError: ")
    assert "error_raytraced" in window.last_error
    assert "Traceback" in capsys.readouterr().err
    window.state.step_radius(+1)
    wait_for_frame(qtbot, window)


def test_the_radius_is_shown_against_the_scene_and_a_too_large_one_is_said(qtbot,
                                                                          make_window,
                                                                          tmp_path):
    """The settings field gives the radius as a share of the scene's size; a radius whose
    samples leave the picture for most pixels gets a line over the viewport, gone once the
    radius suits the view; a file seen through its own camera brings its view's radius."""
    from inspector.app.window import STATUS_INTERVAL_MS

    from .test_real_scenes import _with_camera

    window = make_window(render_size=(160, 120))
    size = window.state.scene.size
    window.state.update_settings(enabled=True, ray_count=8, radius=2.0)
    wait_for_frame(qtbot, window)
    assert f"radius 2 ({100 * 2.0 / size:.2g}% of the scene)" in window.params_label.text()
    overlay = window.viewport.overlay
    qtbot.waitUntil(lambda: "reach past the picture's edge" in overlay.hint,
                    timeout=STATUS_INTERVAL_MS * 8)
    assert overlay.hint.startswith("radius 2, ") and "(r)" in overlay.hint
    window.state.update_settings(radius=0.05)
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: overlay.hint == "", timeout=STATUS_INTERVAL_MS * 8)
    window.load_scene(_with_camera(tmp_path))
    qtbot.waitUntil(lambda: window.state.settings.radius == 0.067, timeout=20000)
