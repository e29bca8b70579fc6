"""The window with every registered technique, no test written for any one of them: chosen
in the Controls dock (its own rows shown, its pass run, the status bar naming it), each of
its controls writing the state and the state writing it back, e / E stepping its stepped
parameter within its range, a selected pixel's samples in the pixel inspector (the twin's
values, column by column), the hemisphere dock and the viewport's markers (what the
technique declares), the exports, and the references following the technique with one
shared truth, and a sweep over all of them."""

import csv
import json

import numpy as np
import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QCheckBox, QComboBox

from gl.settings import EVERY_TECHNIQUE
from gl.techniques import DEFAULT_TECHNIQUE, TECHNIQUES, technique
from inspector.docks.pixel_inspector import TEXT_OF_KIND

from .gui_fixtures import read_buffers, wait_for_frame
from .test_gui_inspector import click_pixel, partly_occluded_pixel

pytestmark = pytest.mark.gui
NAMES = list(TECHNIQUES)


def choose(qtbot, window, name):
    """Pick a technique in the Controls dock's technique box, as a user does."""
    box = window.controls.technique
    box.setCurrentIndex(box.findData(name))
    return wait_for_frame(qtbot, window)


def technique_window(qtbot, make_window, name, **kwargs):
    window = make_window(**kwargs)
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    choose(qtbot, window, name)
    return window


def ao_passes(frame):
    """The AO passes of a frame: run, or reused (nothing they read changed)."""
    ao = {t.pass_type.name for t in TECHNIQUES.values()}
    return [n for n in [t.name for t in frame.report.ran] + frame.report.reused if n in ao]


def other_value(p, value):
    """An allowed value of parameter ``p`` other than ``value``."""
    if p.kind is bool:
        return not value
    if p.kind is str:
        return next(c for c in p.choices if c != value)
    if p.kind is int:
        return value + 1 if p.high is None or value < p.high else value - 1
    step = p.step or 0.1
    if p.high is None:
        return value + step
    return min(p.high, value + step) if value < p.high else value - step


def set_widget(widget, value):
    if isinstance(widget, QCheckBox):
        widget.setChecked(value)
    elif isinstance(widget, QComboBox):
        widget.setCurrentText(value)
    else:
        widget.setValue(value)


def widget_value(widget):
    if isinstance(widget, QCheckBox):
        return widget.isChecked()
    if isinstance(widget, QComboBox):
        return widget.currentText()
    return widget.value()


@pytest.mark.parametrize("name", NAMES)
def test_choosing_a_technique_runs_its_pass_and_binds_its_rows(qtbot, make_window, name):
    window = make_window()
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    controls = window.controls
    assert [controls.technique.itemData(i) for i in range(controls.technique.count())] == NAMES
    spec = technique(name)
    frame = choose(qtbot, window, name)
    assert controls.technique.currentText() == spec.title
    assert frame.settings.technique == name
    assert ao_passes(frame) == [spec.pass_type.name]  # its pass alone
    for (owner, _), widget in controls.parameters.items():
        assert controls.form.isRowVisible(widget) == (owner == name)
    for shared, widget in controls.shared.items():
        assert controls.form.isRowVisible(widget) == (shared in (*EVERY_TECHNIQUE, *spec.reads))
    assert spec.status_text(window.state.settings) in window.params_label.text()

    # every control writes the state; the state writes it back
    for p in spec.parameters:
        widget = controls.widget(name, p.name)
        value = other_value(p, getattr(window.state.values, p.name))
        set_widget(widget, value)
        frame = wait_for_frame(qtbot, window)
        assert getattr(window.state.values, p.name) == pytest.approx(value)
        assert getattr(spec.values(frame.settings), p.name) == pytest.approx(value)
        window.state.update_values(name, **{p.name: p.default})
        assert widget_value(widget) == pytest.approx(p.default)
    # a value out of range is refused by the control (spin boxes clamp to the range)
    for p in spec.parameters:
        if p.kind is int and p.high is not None and p.high < 2**31 - 8:
            widget = controls.widget(name, p.name)
            widget.setValue(int(p.high) + 5)
            assert getattr(window.state.values, p.name) == p.high
    # the visibility of covered pixels is the technique's
    data = read_buffers(window, ("position", "normal", "visibility"))
    covered = data["position"][..., 2] != 0
    assert data["visibility"][covered].min() < 0.6


@pytest.mark.parametrize("name", NAMES)
def test_e_and_shift_e_step_the_techniques_own_count(qtbot, make_window, name):
    window = technique_window(qtbot, make_window, name)
    spec = technique(name)
    p = spec.parameters[spec.stepped]
    others = {n: t.values(window.state.settings) for n, t in TECHNIQUES.items() if n != name}

    def press(key, shift=False):
        modifier = Qt.KeyboardModifier.ShiftModifier if shift else Qt.KeyboardModifier.NoModifier
        qtbot.keyClick(window.viewport, key, modifier)
        return wait_for_frame(qtbot, window)

    start = getattr(window.state.values, spec.stepped)
    frame = press(Qt.Key.Key_E)
    assert getattr(window.state.values, spec.stepped) == start - 1
    assert getattr(spec.values(frame.settings), spec.stepped) == start - 1
    press(Qt.Key.Key_E, shift=True)
    press(Qt.Key.Key_E, shift=True)
    assert getattr(window.state.values, spec.stepped) == start + 1
    assert widget_value(window.controls.widget(name, spec.stepped)) == start + 1
    for bound, key, shift in ((p.low, Qt.Key.Key_E, False), (p.high, Qt.Key.Key_E, True)):
        window.state.update_values(name, **{spec.stepped: int(bound)})
        wait_for_frame(qtbot, window)
        press(key, shift)
        assert getattr(window.state.values, spec.stepped) == bound  # clamped to its range
    # the other techniques' values stay
    assert {n: t.values(window.state.settings) for n, t in TECHNIQUES.items()
            if n != name} == others


@pytest.mark.parametrize("name", NAMES)
def test_a_selected_pixel_fills_the_inspector_the_hemisphere_and_the_markers(
        qtbot, make_window, tmp_path, name):
    window = technique_window(qtbot, make_window, name)
    spec = technique(name)
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)

    def probed():
        probe = window.probe.probe
        assert probe is not None and probe.pixel == pixel
        assert probe.frame_version == window.viewport.frame.version
        assert probe.technique == name
    qtbot.waitUntil(probed, timeout=20000)
    probe = window.probe.probe
    i = probe.inspection

    # the table: the inspection's own columns, the values the twin computes here
    frame = window.viewport.frame
    data = read_buffers(window, ("position", "normal", "visibility"))
    ref = spec.inspect(data["position"], data["normal"], frame.projection, frame.settings,
                       frame.pattern, pixel)
    model = window.inspector.model
    fields = type(ref).fields
    assert model.rowCount() == ref.sample_count == i.sample_count > 0
    assert [model.headerData(c, Qt.Orientation.Horizontal) for c in range(model.columnCount())] \
        == [f.title for f in fields]
    for row in range(ref.sample_count):
        for c, field in enumerate(fields):
            assert model.data(model.index(row, c)) == TEXT_OF_KIND[field.kind](
                field.value(ref, row))
    assert probe.cpu_visibility == ref.visibility
    assert probe.agree is True, (probe.cpu_visibility, probe.gpu_visibility)
    assert set(probe.kinds) <= {k.name for k in spec.kinds}
    assert spec.pixel_summary(ref, frame.settings) in window.inspector.summary.text()
    assert window.inspector.detail_lines == spec.pixel_lines(ref)
    assert window.inspector.details.isVisible() == bool(spec.pixel_lines(ref))

    # the viewport's markers and lines: what the technique declares, coloured by kind
    overlay = window.viewport.overlay
    declared = spec.overlay(ref, probe.kinds)
    assert overlay.markers == declared.markers and overlay.lines == declared.lines
    assert len(overlay.markers) > 0
    for kind in spec.kinds:
        assert overlay.colors[kind.name].getRgb()[:3] == kind.color

    # the hemisphere dock: the technique's figure of this pixel
    dock = window.hemisphere
    qtbot.waitUntil(lambda: dock.mode == "pixel" and dock.figure is not None
                    and dock.figure.pixel_text.startswith(f"pixel {probe.pixel}"))
    figure = spec.pixel_figure(probe)
    assert dock.point_count == len(figure.points)
    np.testing.assert_allclose(dock.figure.points, figure.points)
    assert dock.at_pixel.text() == spec.figure_label

    # exports: the twin's own record keys, vectors split; the JSON's summary
    assert window.saving.export_samples(tmp_path / "samples.csv") is not None
    with open(tmp_path / "samples.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    records = i.records()
    assert len(rows) == len(records) == i.sample_count
    for row, kind in zip(rows, probe.kinds, strict=True):
        assert row["kind"] == kind
    assert window.saving.export_samples(tmp_path / "samples.json") is not None
    saved = json.loads((tmp_path / "samples.json").read_text())
    assert saved["technique"] == name
    assert saved["sample_setting"] == spec.samples_text(spec.values(window.state.settings))
    assert saved["settings"]["params"] == spec.parameters.as_dict(window.state.values)
    assert len(saved["samples"]) == len(records)
    for sample, record in zip(saved["samples"], records, strict=True):
        assert json.dumps({k: sample[k] for k in record}, sort_keys=True, default=str) == \
            json.dumps(record, sort_keys=True, default=str)
    for key in spec.export_fields(i):
        assert key in saved

    # no pixel: the technique's pattern on the hemisphere, with its caption
    window.state.select_pixel(None)
    qtbot.waitUntil(lambda: dock.mode == "local")
    pattern = spec.pattern_figure(window.state.settings, window.viewport.frame.pattern)
    assert dock.figures.text() == pattern.caption
    assert dock.point_count == len(pattern.points)


def test_the_references_follow_the_technique_and_a_sweep_covers_every_one(qtbot, make_window):
    window = make_window(render_size=(96, 72))
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    model, dock = window.accuracy_model, window.accuracy
    for box in dock.qualities.values():  # quick references
        box.setValue(box.minimum())
    dock.truth_rays.setValue(16)
    dock.compute.click()
    qtbot.waitUntil(lambda: not model.busy and model.current is not None, timeout=60000)
    first = model.current_references()
    assert first.request.technique == DEFAULT_TECHNIQUE
    truth = first.raytraced

    # every other technique: its own converged reference comes by itself, the same truth
    for name in NAMES[1:]:
        choose(qtbot, window, name)
        qtbot.waitUntil(lambda name=name: model.current_references() is not None
                        and model.current_references().request.technique == name
                        and model.current is not None
                        and model.current.settings.technique == name, timeout=60000)
        own = model.current_references()
        assert own.raytraced is truth
        assert own.request.converged_rays == dock.qualities[name].value()
        assert not np.array_equal(own.converged, first.converged)
        frame = wait_for_frame(qtbot, window)
        visibility = read_buffers(window, (frame.ambient_buffer,))[frame.ambient_buffer]
        expected = np.where(own.mask, visibility - own.converged, 0.0).astype(np.float32)
        qtbot.waitUntil(lambda frame=frame: model.error_frame_version == frame.version)
        np.testing.assert_array_equal(model.error_maps["error_converged"], expected)
    # back: the first technique's references again, without computing
    window.state.update_settings(technique=DEFAULT_TECHNIQUE)
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: model.current_references() is first)

    # a sweep over every technique, the first point of each of its axes
    for spec in TECHNIQUES.values():
        for axis in spec.bench_axes:
            dock.axes[axis.dest].setText(axis.item_text(axis.default[0]))
    for box in dock.techniques.values():
        box.setChecked(True)
    dock.interleave.setCurrentText("plain")
    dock.sweep_repeat.setValue(1)
    before = window.state.settings
    dock.run_sweep.click()
    assert model.sweep.busy
    qtbot.waitUntil(lambda: not model.sweep.busy, timeout=120000)
    assert model.sweep.stopped is None
    records = model.curves.records
    assert [r.technique for r in records] == NAMES
    for r in records:
        spec = technique(r.technique)
        assert r.ssao_ms > 0 and np.isfinite(r.rmse("converged"))
        assert r.tag == spec.point_tag(spec.parameters.values(**r.params))
    tags = sorted(t.toPlainText() for t in dock.plot.tags)
    assert tags == sorted(r.tag for r in records)
    assert window.state.settings == before  # the user's, restored
