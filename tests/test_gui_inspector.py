"""The pixel inspector: a click on a known pixel fills the table with exactly the CPU
reference's numbers, next to the GPU's value there; markers, arrow keys and export."""

import csv
import json
import math

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt

from gl.rays import sample_rays
from gl.techniques.hemisphere.twin import HemisphereInspection, inspect_pixel

from .gui_fixtures import read_buffers, wait_for_frame

pytestmark = pytest.mark.gui


def ssao_window(qtbot, make_window, **kwargs):
    window = make_window(**kwargs)
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    return window


def partly_occluded_pixel(window):
    """A pixel with some samples blocked and some not, near the middle of the picture."""
    data = read_buffers(window, ("visibility", "position"))
    vis, covered = data["visibility"], data["position"][..., 2] != 0
    h, w = vis.shape
    rows, cols = np.nonzero(covered & (vis > 0.3) & (vis < 0.7))
    assert len(rows), "the default scene has partly occluded pixels"
    best = np.argmin((rows - h / 2) ** 2 + (cols - w / 2) ** 2)
    return int(cols[best]), int(rows[best])


def click_pixel(qtbot, window, pixel):
    center = window.viewport.texel_center(*pixel)
    qtbot.mouseClick(window.viewport, Qt.MouseButton.LeftButton,
                     pos=QPoint(math.floor(center.x()), math.floor(center.y())))


def reference_for(window, pixel):
    frame = window.viewport.frame
    s = window.state.settings
    v = window.state.values
    data = read_buffers(window, ("position", "normal", "visibility"))
    w, h = frame.size
    projection = window.state.camera.projection(w / h)
    rays = sample_rays(v.ray_count, v.distribution, v.seed)
    ref = inspect_pixel(data["position"], data["normal"], projection, rays, s.radius, pixel,
                        cosine=s.cosine, interpolate=s.interpolate)
    return ref, float(data["visibility"][pixel[1], pixel[0]])


def wait_probe(qtbot, window, pixel):
    def probed():
        probe = window.probe.probe
        assert probe is not None
        assert probe.pixel == pixel
        assert probe.frame_version == window.viewport.frame.version
        assert window.inspector.model.rowCount() == window.state.values.ray_count
    qtbot.waitUntil(probed, timeout=20000)
    return window.probe.probe


def table_value(model, row, title):
    column = [c.title for c in HemisphereInspection.fields].index(title)
    index = model.index(row, column)
    return model.data(index, Qt.ItemDataRole.UserRole), model.data(index)


def assert_table_equals(model, ref):
    assert model.rowCount() == len(ref.rays)
    vectors = {"ray (local)": ref.rays, "direction (eye)": ref.direction,
               "sample point": ref.sample, "projected (x, y)": ref.image_xy}
    scalars = {"stored z nearest": ref.stored_z_nearest, "stored z linear": ref.stored_z_linear,
               "sample z": ref.sample[:, 2], "weight": ref.weight,
               "contribution": ref.contribution}
    for i in range(len(ref.rays)):
        for title, values in vectors.items():
            raw, _ = table_value(model, i, title)
            np.testing.assert_array_equal(np.array(raw, dtype=np.float32), values[i])
        for title, values in scalars.items():
            raw, text = table_value(model, i, title)
            np.testing.assert_array_equal(np.float32(raw), values[i])
            if not np.isnan(values[i]):
                assert float(text) == pytest.approx(float(values[i]), rel=1e-5, abs=1e-6)
        raw, text = table_value(model, i, "texel (x, y)")
        assert tuple(raw) == tuple(ref.texel[i])
        raw, text = table_value(model, i, "blocked")
        assert raw == bool(ref.blocked[i])
        assert text == ("yes" if ref.blocked[i] else "no")


def test_a_click_fills_the_table_with_the_cpu_reference(qtbot, make_window):
    window = ssao_window(qtbot, make_window)
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)
    assert window.state.selected_pixel == pixel
    probe = wait_probe(qtbot, window, pixel)

    ref, gpu = reference_for(window, pixel)
    assert ref.status == "ok"
    assert 0 < np.count_nonzero(ref.blocked) < len(ref.rays)
    assert_table_equals(window.inspector.model, ref)
    assert probe.cpu_visibility == ref.visibility
    assert probe.gpu_visibility == gpu
    assert abs(gpu - ref.visibility) <= 1e-5
    assert probe.agree is True
    assert "agree" in window.inspector.verdict.text()
    assert f"{ref.visibility:.6f}" in window.inspector.verdict.text()

    # one marker per on-screen sample, at its texel, coloured by what it found
    overlay = window.viewport.overlay
    on = ref.texel[:, 0] >= 0
    # at the texels' centres (image positions: a texel's corner + 0.5)
    assert sorted((x - 0.5, y - 0.5) for x, y, _ in overlay.markers) == \
        sorted(map(tuple, ref.texel[on]))
    kinds = [k for _, _, k in overlay.markers]
    assert kinds.count("blocked") == np.count_nonzero(ref.blocked)
    assert overlay.selection == pixel


def test_arrow_keys_move_the_selection_by_one_pixel(qtbot, make_window):
    window = ssao_window(qtbot, make_window)
    col, row = partly_occluded_pixel(window)
    click_pixel(qtbot, window, (col, row))
    wait_probe(qtbot, window, (col, row))
    for key, expected in ((Qt.Key.Key_Right, (col + 1, row)), (Qt.Key.Key_Up, (col + 1, row - 1)),
                          (Qt.Key.Key_Left, (col, row - 1)), (Qt.Key.Key_Down, (col, row))):
        qtbot.keyClick(window.viewport, key)
        assert window.state.selected_pixel == expected
        wait_for_frame(qtbot, window)
        wait_probe(qtbot, window, expected)
        ref, _ = reference_for(window, expected)
        assert_table_equals(window.inspector.model, ref)
    qtbot.keyClick(window.viewport, Qt.Key.Key_Escape)
    assert window.state.selected_pixel is None
    qtbot.waitUntil(lambda: window.inspector.model.rowCount() == 0)
    assert window.viewport.overlay.markers == []


def test_a_parameter_change_updates_the_selected_pixels_table(qtbot, make_window):
    window = ssao_window(qtbot, make_window)
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)
    wait_probe(qtbot, window, pixel)
    window.state.update_settings(cosine=False, ray_count=20)
    wait_for_frame(qtbot, window)
    probe = wait_probe(qtbot, window, pixel)
    ref, gpu = reference_for(window, pixel)
    assert_table_equals(window.inspector.model, ref)
    np.testing.assert_array_equal(probe.inspection.weight, 1.0)
    assert probe.agree
    assert probe.gpu_visibility == gpu


def test_with_ssao_off_the_table_says_there_is_nothing_to_compare(qtbot, make_window):
    window = make_window()
    pixel = (96, 100)
    click_pixel(qtbot, window, pixel)
    probe = wait_probe(qtbot, window, pixel)
    assert probe.gpu_visibility is None
    assert probe.agree is None
    assert "SSAO is off" in window.inspector.verdict.text()


def test_export_csv_and_json_hold_the_table(qtbot, make_window, tmp_path):
    window = ssao_window(qtbot, make_window)
    pixel = partly_occluded_pixel(window)
    click_pixel(qtbot, window, pixel)
    probe = wait_probe(qtbot, window, pixel)
    records = probe.inspection.records()

    assert window.saving.export_samples(tmp_path / "samples.csv") == tmp_path / "samples.csv"
    with open(tmp_path / "samples.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(records) == window.state.values.ray_count
    assert {(int(r["pixel_x"]), int(r["pixel_y"])) for r in rows} == {tuple(pixel)}
    assert {r["technique"] for r in rows} == {"hemisphere"}
    assert {float(r["radius"]) for r in rows} == {window.state.settings.radius}
    assert rows[0]["setting"] == "64 fibonacci rays"
    for row, record in zip(rows, records, strict=True):
        assert int(row["index"]) == record["index"]
        assert [float(row[f"direction_{c}"]) for c in "xyz"] == record["direction"]
        assert [int(row["texel_x"]), int(row["texel_y"])] == record["texel"]
        assert float(row["weight"]) == record["weight"]
        assert (row["blocked"] == "True") == record["blocked"]

    window.saving.export_samples(tmp_path / "samples.json")
    data = json.loads((tmp_path / "samples.json").read_text())
    assert data["pixel"] == list(pixel)
    assert data["visibility_cpu"] == probe.cpu_visibility
    assert data["visibility_gpu"] == probe.gpu_visibility
    assert data["agree"] is True
    assert data["settings"]["params"]["ray_count"] == len(data["samples"])
    for sample, record in zip(data["samples"], records, strict=True):
        subset = {k: sample[k] for k in record}
        assert json.dumps(subset, sort_keys=True) == json.dumps(record, sort_keys=True)


def test_a_click_on_a_gbuffer_view_selects_that_pixel(qtbot, make_window):
    window = ssao_window(qtbot, make_window)
    dock = window.gbuffers
    qtbot.waitUntil(lambda: dock.pictured_version == window.viewport.frame.version)
    pixel = partly_occluded_pixel(window)
    view = dock.views["normal"]
    # zoomed in, as one would to hit a single texel (the views are linked: all zoom)
    view.setRange(xRange=(pixel[0] - 8, pixel[0] + 8), yRange=(pixel[1] - 8, pixel[1] + 8),
                     padding=0)
    # the titles' text can still change the rows' heights (they wrap to their columns):
    # aim once the views stay put
    place = []
    qtbot.waitUntil(lambda: place.append(view.sceneBoundingRect()) or
                    (len(place) > 3 and place[-1] == place[-2] == place[-3]), timeout=5000)
    scene_pos = view.mapViewToScene(QPointF(pixel[0] + 0.5, pixel[1] + 0.5))
    pos = dock.graphics.mapFromScene(scene_pos)

    qtbot.mouseMove(dock.graphics.viewport(), pos)
    normal = read_buffers(window, ("normal",))["normal"][pixel[1], pixel[0]]
    qtbot.waitUntil(lambda: f"pixel ({pixel[0]}, {pixel[1]})" in dock.value_label.text())
    assert f"{normal[0]:+.5f}" in dock.value_label.text()

    qtbot.mouseClick(dock.graphics.viewport(), Qt.MouseButton.LeftButton, pos=pos)
    qtbot.waitUntil(lambda: window.state.selected_pixel == pixel)
    wait_probe(qtbot, window, pixel)
    ref, _ = reference_for(window, pixel)
    assert_table_equals(window.inspector.model, ref)


def test_the_status_bar_shows_the_value_under_the_cursor(qtbot, make_window):
    window = make_window()
    window.state.set_buffer("position")
    wait_for_frame(qtbot, window)
    pixel = (100, 90)
    center = window.viewport.texel_center(*pixel)
    qtbot.mouseMove(window.viewport, QPoint(math.floor(center.x()), math.floor(center.y())))
    position = read_buffers(window, ("position",))["position"][pixel[1], pixel[0]]
    qtbot.waitUntil(lambda: "pixel (100, 90) from top-left: position" in window.hover_label.text())
    assert f"{position[2]:+.5f}" in window.hover_label.text()
