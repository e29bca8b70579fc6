"""The window with the GTAO technique: chosen in the Controls dock (its own rows shown, the
frame running the "gtao" pass, the status bar naming it), e / E changing its steps, a
selected pixel's steps in the pixel inspector and its slices in the hemisphere dock and
the viewport, the exports, the references following the technique, and a sweep over both
techniques."""

import csv
import json

import numpy as np
import pytest
from PySide6.QtCore import Qt

from gl.slices import MAX_STEPS
from gl.techniques import TECHNIQUES
from gl.twin.gtao import GtaoInspection, inspect_pixel
from inspector.docks.hemisphere import ARC_COLORS
from inspector.docks.pixel_inspector import TEXT_OF_KIND
from inspector.results.probe import GTAO_KINDS

from .gui_fixtures import read_buffers, wait_for_frame
from .test_gui_inspector import click_pixel, partly_occluded_pixel

pytestmark = pytest.mark.gui


def choose_gtao(qtbot, window):
    """Pick GTAO in the Controls dock's technique box, as a user does."""
    box = window.controls.technique
    box.setCurrentIndex(box.findData("gtao"))
    return wait_for_frame(qtbot, window)


def gtao_window(qtbot, make_window, **kwargs):
    window = make_window(**kwargs)
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    choose_gtao(qtbot, window)
    return window


def wait_gtao_probe(qtbot, window, pixel):
    s = window.state.settings

    def probed():
        probe = window.probe.probe
        assert probe is not None and probe.pixel == pixel
        assert probe.frame_version == window.viewport.frame.version
        assert isinstance(probe.inspection, GtaoInspection)
        assert window.inspector.model.rowCount() == 2 * s.slices * s.steps
    qtbot.waitUntil(probed, timeout=20000)
    return window.probe.probe


def press(qtbot, window, key, shift=False):
    modifier = Qt.KeyboardModifier.ShiftModifier if shift else Qt.KeyboardModifier.NoModifier
    qtbot.keyClick(window.viewport, key, modifier)
    return wait_for_frame(qtbot, window)


def test_choosing_gtao_in_the_controls_runs_its_pass_and_shows_its_rows(qtbot, make_window):
    window = make_window()
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    controls = window.controls
    assert [controls.technique.itemData(i) for i in range(controls.technique.count())] == \
        list(TECHNIQUES)
    assert controls.technique.currentText() == TECHNIQUES["hemisphere"].title
    assert controls.form.isRowVisible(controls.rays)
    assert not controls.form.isRowVisible(controls.steps)

    frame = choose_gtao(qtbot, window)
    s = window.state.settings
    assert (s.technique, s.slices, s.steps) == ("gtao", 4, 8)
    assert frame.settings.technique == "gtao"
    assert "gtao" in [t.name for t in frame.report.ran]
    assert "hemisphere" not in [t.name for t in frame.report.ran]
    for widget in (controls.slices, controls.steps, controls.falloff):
        assert controls.form.isRowVisible(widget)
    for widget in (controls.rays, controls.distribution, controls.seed):
        assert not controls.form.isRowVisible(widget)
    assert "GTAO 4x8" in window.params_label.text()
    assert "rays" not in window.params_label.text()

    # the spin boxes write the state; the state writes them back
    controls.slices.setValue(2)
    wait_for_frame(qtbot, window)
    assert window.state.settings.slices == 2
    assert "GTAO 2x8" in window.params_label.text()
    window.state.update_settings(steps=5)
    assert controls.steps.value() == 5

    # covered pixels get GTAO's visibility, the CPU twin's of the frame
    data = read_buffers(window, ("position", "normal", "visibility"))
    covered = data["position"][..., 2] != 0
    assert data["visibility"][covered].min() < 0.5

    # back to the hemisphere technique: its rows and its pass again
    controls.technique.setCurrentIndex(controls.technique.findData("hemisphere"))
    frame = wait_for_frame(qtbot, window)
    assert frame.settings.technique == "hemisphere"
    assert "gtao" not in [t.name for t in frame.report.ran]
    assert controls.form.isRowVisible(controls.rays)
    assert "rays" in window.params_label.text()


def test_e_and_shift_e_change_the_steps_under_gtao(qtbot, make_window):
    window = gtao_window(qtbot, make_window)
    rays = window.state.settings.ray_count
    frame = press(qtbot, window, Qt.Key.Key_E)
    assert window.state.settings.steps == 7
    assert window.state.settings.ray_count == rays  # the rays stay
    assert frame.settings.steps == 7
    assert "GTAO 4x7" in window.params_label.text()
    press(qtbot, window, Qt.Key.Key_E, shift=True)
    press(qtbot, window, Qt.Key.Key_E, shift=True)
    assert window.state.settings.steps == 9
    assert window.controls.steps.value() == 9
    # clamped to 1..MAX_STEPS
    window.state.update_settings(steps=1)
    wait_for_frame(qtbot, window)
    press(qtbot, window, Qt.Key.Key_E)
    assert window.state.settings.steps == 1
    window.state.update_settings(steps=MAX_STEPS)
    wait_for_frame(qtbot, window)
    press(qtbot, window, Qt.Key.Key_E, shift=True)
    assert window.state.settings.steps == MAX_STEPS
    # the hemisphere technique: rays again
    window.state.update_settings(technique="hemisphere")
    wait_for_frame(qtbot, window)
    press(qtbot, window, Qt.Key.Key_E)
    assert window.state.settings.ray_count == rays - 1
    assert window.state.settings.steps == MAX_STEPS


def test_a_selected_gtao_pixel_fills_the_inspector_the_hemisphere_and_the_markers(
        qtbot, make_window, tmp_path):
    window = gtao_window(qtbot, make_window)
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)
    probe = wait_gtao_probe(qtbot, window, pixel)
    s = window.state.settings
    i = probe.inspection
    n = 2 * s.slices * s.steps
    assert i.sample_count == n == 64

    # the table: the inspection's own columns, the same values as the twin computes here
    model = window.inspector.model
    assert model.columnCount() == len(GtaoInspection.fields)
    assert [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())] \
        == [f.title for f in GtaoInspection.fields]
    data = read_buffers(window, ("position", "normal", "visibility"))
    ref = inspect_pixel(data["position"], data["normal"], window.viewport.frame.projection, s,
                        pixel)
    assert probe.cpu_visibility == ref.visibility
    assert probe.agree is True, (probe.cpu_visibility, probe.gpu_visibility)
    for row in range(n):
        for c, field in enumerate(GtaoInspection.fields):
            index = model.index(row, c)
            assert model.data(index) == TEXT_OF_KIND[field.kind](field.value(ref, row))
    assert set(probe.kinds) <= set(GTAO_KINDS)
    assert np.count_nonzero(probe.kinds == "horizon") == np.count_nonzero(i.sets_horizon) > 0
    assert len(probe.near_ties()) <= n
    # the header: no ray count, the setting; a line per slice with its horizons in degrees
    assert "GTAO 4x8" in window.inspector.summary.text()
    lines = window.inspector.slice_lines
    assert len(lines) == s.slices and window.inspector.slices.isVisible()
    for k, line in enumerate(lines):
        angle = np.degrees(np.arctan2(i.direction[k, 1], i.direction[k, 0]))
        assert line.startswith(f"slice {k}: direction {angle:.1f}°")
        assert f"{np.degrees(i.horizon[k, 0]):+.1f}°" in line
        assert f"{np.degrees(i.horizon[k, 1]):+.1f}°" in line
        assert f"visibility {i.slice_visibility[k]:.4f}" in line

    # the hemisphere dock: one circle per slice, in the plane of v and d, its visible arc
    # between the horizons, the occluded parts of the normal's half-circle outside them
    dock = window.hemisphere
    qtbot.waitUntil(lambda: dock.mode == "pixel" and len(dock.slices) == s.slices)
    v = i.view.astype(np.float64)
    for k, plane in enumerate(dock.slices):
        a0, h1, h2, b0 = plane["angles"]
        assert (h1, h2) == tuple(float(x) for x in i.horizon[k])
        assert (a0, b0) == tuple(float(x) for x in i.arc[k])
        o = plane["along"]
        assert abs(np.dot(o, v)) < 1e-9
        d = np.array([*i.direction[k], 0.0])
        assert np.dot(o, d) > 0  # towards +d
        arcs = [plane["visible"], *plane["occluded"], *plane["behind"]]
        for arc in arcs:
            if len(arc):
                np.testing.assert_allclose(np.linalg.norm(arc, axis=1), 1.0, atol=1e-9)
                np.testing.assert_allclose(arc @ np.cross(v, o), 0.0, atol=1e-9)
        if h2 > h1:  # the visible arc runs from one horizon to the other
            np.testing.assert_allclose(plane["visible"][0], np.cos(h1) * v + np.sin(h1) * o,
                                       atol=1e-9)
            np.testing.assert_allclose(plane["visible"][-1], np.cos(h2) * v + np.sin(h2) * o,
                                       atol=1e-9)
        occluded = sum(len(a) > 0 for a in plane["occluded"])
        assert occluded == (h1 > a0 + 1e-6) + (b0 > h2 + 1e-6)
        np.testing.assert_allclose(np.linalg.norm(plane["normal"]), i.normal_length[k],
                                   rtol=1e-5)
    colors = dock.arc_lines.color
    green = np.all(colors == np.array(ARC_COLORS["visible"], np.float32), axis=1)
    red = np.all(colors == np.array(ARC_COLORS["occluded"], np.float32), axis=1)
    assert np.count_nonzero(green) > 0 and np.count_nonzero(red) > 0
    assert "GTAO 4x8" in dock.pixel_figures.text()

    # the viewport's markers: the on-screen steps, and a line per slice
    overlay = window.viewport.overlay
    assert len(overlay.markers) == int(np.count_nonzero(i.on_screen))
    assert {kind for _, _, kind in overlay.markers} <= set(GTAO_KINDS)
    assert len(overlay.slices) == s.slices

    # exports: the twin's own record keys, vectors split
    assert window.export_samples(tmp_path / "steps.csv") is not None
    with open(tmp_path / "steps.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    records = i.records()
    assert len(rows) == n
    for row, record, kind in zip(rows, records, probe.kinds, strict=True):
        assert int(row["slice"]) == record["slice"] and int(row["step"]) == record["step"]
        assert [float(row["direction_x"]), float(row["direction_y"])] == record["direction"]
        assert [float(row[f"sample_{c}"]) for c in "xyz"] == record["sample"]
        assert row["kind"] == kind
    assert window.export_samples(tmp_path / "steps.json") is not None
    saved = json.loads((tmp_path / "steps.json").read_text())
    assert saved["technique"] == "gtao" and saved["sample_setting"] == "GTAO 4x8"
    assert len(saved["samples"]) == n and len(saved["slices"]) == s.slices
    for sample, record in zip(saved["samples"], records, strict=True):
        assert json.dumps({k: sample[k] for k in record}, sort_keys=True) == \
            json.dumps(record, sort_keys=True)

    # no pixel: the slice directions on the hemisphere's base, with a caption
    window.state.select_pixel(None)
    qtbot.waitUntil(lambda: dock.mode == "local")
    assert "GTAO 4 slices x 8 steps" in dock.figures.text()
    lines = dock.ray_lines.pos.reshape(-1, 2, 3)
    assert len(lines) == s.slices
    np.testing.assert_allclose(lines[:, :, 2], 0.0)  # on the base
    assert dock.point_count == n  # the steps along them


def test_the_references_follow_the_technique_and_a_sweep_covers_both(qtbot, make_window):
    window = make_window(render_size=(128, 96))
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    model, dock = window.accuracy_model, window.accuracy
    dock.converged_rays.setValue(256)
    dock.gtao_converged.setValue(16)
    dock.truth_rays.setValue(32)
    dock.compute.click()
    qtbot.waitUntil(lambda: not model.busy and model.current is not None, timeout=60000)
    hemisphere = model.current_references()
    assert hemisphere.request.technique == "hemisphere"
    truth = hemisphere.raytraced

    # GTAO: its own converged reference comes by itself, with the same truth
    choose_gtao(qtbot, window)
    qtbot.waitUntil(lambda: model.current_references() is not None
                    and model.current_references().request.technique == "gtao"
                    and model.current is not None
                    and model.current.settings.technique == "gtao", timeout=60000)
    gtao = model.current_references()
    assert gtao.raytraced is truth
    assert gtao.request.converged_rays == 16
    assert not np.array_equal(gtao.converged, hemisphere.converged)
    # the error map against the converged reference is GTAO's
    frame = wait_for_frame(qtbot, window)
    visibility = read_buffers(window, ("visibility",))["visibility"]
    expected = np.where(gtao.mask, visibility - gtao.converged, 0.0).astype(np.float32)
    qtbot.waitUntil(lambda: model.error_frame_version == frame.version)
    np.testing.assert_array_equal(model.error_maps["error_converged"], expected)
    # back: the hemisphere's references again, without computing
    window.state.update_settings(technique="hemisphere")
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: model.current_references() is hemisphere)

    # a sweep over both techniques (the dock's defaults: both)
    dock.sweep_rays.setText("4,16")
    for name, box in dock.distributions.items():
        box.setChecked(name == "fibonacci")
    dock.interleave.setCurrentText("plain")
    dock.sweep_gtao.setText("1x2,4x8")
    dock.sweep_repeat.setValue(1)
    dock.run_sweep.click()
    assert model.sweep.busy
    qtbot.waitUntil(lambda: not model.sweep.busy, timeout=60000)
    assert model.sweep.stopped is None
    records = model.curves.records
    assert [(r.technique, r.tag) for r in records] == \
        [("hemisphere", "4"), ("hemisphere", "16"), ("gtao", "1x2"), ("gtao", "4x8")]
    assert [r.rays for r in records if r.technique == "gtao"] == [4, 64]
    assert {r.label for r in records} == {"fibonacci", "gtao"}
    for r in records:
        assert r.ssao_ms > 0 and np.isfinite(r.rmse("converged"))
    assert records[3].rmse("converged") < records[2].rmse("converged")
    # the plot: one line per label, tagged by slices x steps for GTAO
    tags = sorted(t.toPlainText() for t in dock.plot.tags)
    assert tags == sorted(["4", "16", "1x2", "4x8"])
    assert window.state.settings.technique == "hemisphere"  # the user's, restored
