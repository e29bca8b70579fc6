"""The window's accuracy against cost: references computed in a worker thread from the
frame on screen, the error maps and the current setting's error (checked against gl.references
and numpy on the same buffers), staleness, cancelling, a sweep through the viewport, a
bench file, and the pixel inspector's reference values."""

import csv
import json
import math

import numpy as np
import pytest

from gl.references import error_stats, raytraced_visibility
from gl.techniques.hemisphere.params import PARAMETERS
from gl.techniques.hemisphere.twin import converged_visibility
from inspector.results.pictures import ERROR_BUFFERS, error_rgb8

from .gui_fixtures import read_buffers, wait_for_frame
from .test_gui_inspector import wait_probe

pytestmark = pytest.mark.gui

SIZE = (128, 96)  # references in well under a second each
CONVERGED_RAYS = 512
TRUTH_RAYS = 64


def accuracy_window(qtbot, make_window, **kwargs):
    window = make_window(render_size=SIZE, **kwargs)
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    return window


def compute(qtbot, window, converged_rays=CONVERGED_RAYS, truth_rays=TRUTH_RAYS):
    """Compute the references through the dock's controls and wait for them."""
    model, dock = window.accuracy_model, window.accuracy
    dock.qualities["hemisphere"].setValue(converged_rays)
    dock.truth_rays.setValue(truth_rays)
    dock.compute.click()
    qtbot.waitUntil(lambda: not model.busy and model.references is not None, timeout=60000)
    qtbot.waitUntil(lambda: model.current is not None
                    and model.current.frame_version == window.viewport.frame.version)
    return model.references


def references_in_test(window, converged_rays=CONVERGED_RAYS, truth_rays=TRUTH_RAYS):
    """Both references computed here, with gl.references, from the viewport's buffers."""
    data = read_buffers(window, ("position", "normal", "visibility"))
    s, frame = window.state.settings, window.viewport.frame
    converged = converged_visibility(data["position"], data["normal"], frame.projection,
                                     s.radius, s.cosine, s.interpolate, converged_rays)
    raytraced = raytraced_visibility(window.state.scene, window.state.camera, data["position"],
                                     data["normal"], s.radius, truth_rays, s.cosine)
    mask = (data["position"][..., 2] != 0) & np.all(np.isfinite(data["normal"]), axis=-1) \
        & (np.linalg.norm(data["normal"], axis=-1) > 0)
    return data, converged, raytraced, mask


def record_frames(window):
    frames = []
    window.feed.frame_changed.connect(frames.append)
    return frames


def marked_ms(frames, current):
    """The SSAO time the marker should stand at: that of the announced frame that ran the
    pass for the current setting (the viewport announces only the latest of two quick
    paints: when that one ran nothing, the model timed the setting itself)."""
    ran = [f for f in frames if f.settings == current.settings and f.report.ms("hemisphere")]
    if current.ms_source == "frame":
        return ran[-1].report.ambient_ms
    assert current.ms_source == "measured"
    assert not any(f.version == current.frame_version for f in ran)
    return current.ssao_ms


def test_references_fill_the_error_maps_with_visibility_minus_each_reference(
        qtbot, make_window):
    window = accuracy_window(qtbot, make_window)
    refs = compute(qtbot, window)
    data, converged, raytraced, mask = references_in_test(window)

    np.testing.assert_array_equal(refs.converged, converged)
    np.testing.assert_array_equal(refs.raytraced, raytraced)
    np.testing.assert_array_equal(refs.mask, mask)
    assert refs.request.size == SIZE
    assert mask.sum() > 1000
    maps = window.accuracy_model.error_maps
    visibility = data["visibility"]
    for name, ref in zip(ERROR_BUFFERS, (converged, raytraced), strict=True):
        expected = np.where(mask, visibility - ref, 0.0).astype(np.float32)
        np.testing.assert_array_equal(maps[name], expected)
    # the SSAO pass misses occluders the truth sees: some pixels are darker, some brighter
    assert (maps["error_raytraced"] < -0.05).any() and (maps["error_raytraced"] > 0.05).any()

    dock = window.gbuffers
    qtbot.waitUntil(lambda: dock.pictured_errors is maps)
    for name in ERROR_BUFFERS:
        expected = error_rgb8(maps[name], mask, dock.error_limit)
        np.testing.assert_array_equal(dock.images[name].image, expected)
    # the exact value under the cursor
    rows, cols = np.nonzero(mask & (np.abs(maps["error_raytraced"]) > 0.05))
    col, row = int(cols[0]), int(rows[0])
    qtbot.waitUntil(lambda: dock.frame is not None)
    text = dock.describe("error_raytraced", col, row)
    assert f"<b>error_raytraced {maps['error_raytraced'][row, col]:+.6f}</b>" in text
    assert f"error_converged {maps['error_converged'][row, col]:+.6f}" in text

    # a smaller range pictures the same errors more strongly
    window.accuracy.error_limit.setCurrentIndex(0)
    assert dock.error_limit == 0.05
    np.testing.assert_array_equal(dock.images["error_converged"].image,
                                  error_rgb8(maps["error_converged"], mask, 0.05))


def test_the_current_setting_marker_follows_the_ray_count_and_the_radius(qtbot, make_window):
    window = make_window(render_size=SIZE)
    frames = record_frames(window)  # before SSAO goes on: the frame that runs it is kept
    window.state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    model, dock = window.accuracy_model, window.accuracy
    refs = compute(qtbot, window)

    def expected_point(reference):
        qtbot.waitUntil(lambda: model.current is not None
                        and model.current.ssao_ms is not None)
        current = model.current
        visibility = read_buffers(window, ("visibility",))["visibility"]
        rmse = error_stats(visibility, reference, refs.mask).rmse
        return marked_ms(frames, current), rmse, current

    ms, rmse, current = expected_point(refs.converged)
    assert dock.reference_key == "converged"
    assert dock.current_point == (ms, rmse)
    assert current.settings == window.state.settings
    first = dock.current_point
    item = dock.plot.current_item  # what is drawn (log axes: the item keeps the linear data)
    assert (float(item.xData[0]), float(item.yData[0])) == first

    window.state.update_settings(ray_count=8)
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: model.current is not None
                    and model.current.settings.of(PARAMETERS).ray_count == 8)
    ms, rmse, current = expected_point(refs.converged)
    assert dock.current_point == (ms, rmse)
    assert rmse > first[1]  # 8 rays miss more of the converged result than 64
    assert model.references is refs and model.stale_reason is None
    # against the truth: the same frame, the other reference
    dock.reference.setCurrentIndex(1)
    ms, rmse, current = expected_point(refs.raytraced)
    assert dock.current_point == (ms, rmse)
    stats = current.raytraced
    assert f"{stats.rmse:.4f}" in dock.numbers.text()
    assert f"{stats.bias:+.4f}" in dock.numbers.text()
    assert f"{stats.p99:.4f}" in dock.numbers.text()

    # the references belong to one radius: a new radius hides the marker until they are
    # computed again; then it stands at the new setting
    window.state.update_settings(radius=0.2)
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: model.stale_reason is not None)
    assert "radius" in model.stale_reason
    assert dock.current_point is None
    refs = compute(qtbot, window)
    assert refs.request.radius == 0.2
    ms, rmse, current = expected_point(refs.raytraced)
    assert dock.current_point == (ms, rmse)


def test_a_camera_change_marks_the_references_stale(qtbot, make_window):
    window = accuracy_window(qtbot, make_window)
    model = window.accuracy_model
    refs = compute(qtbot, window)
    camera = window.state.camera

    window.state.set_camera(camera.orbit(10.0, 0.0))
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: model.stale_reason is not None)
    assert model.stale_reason == "the camera moved"
    assert model.current_references() is None
    assert model.error_maps is None and model.current is None
    assert window.accuracy.current_point is None
    assert "Stale" in window.accuracy.status.text()
    assert "camera moved" in window.accuracy.status.text()
    qtbot.waitUntil(lambda: window.gbuffers.pictured_errors is None)
    assert "stale" in window.gbuffers.titles["error_converged"].text
    assert window.gbuffers.images["error_converged"].image is None
    assert model.pixel_references(window.viewport.frame, (10, 10)) is None

    # back to the very view they were computed for: current again
    window.state.set_camera(camera)
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: model.stale_reason is None and model.error_maps is not None)
    assert model.references is refs


def test_cancel_stops_a_running_computation(qtbot, make_window):
    window = accuracy_window(qtbot, make_window)
    model, dock = window.accuracy_model, window.accuracy
    dock.qualities["hemisphere"].setValue(16384)  # long enough to be caught running
    dock.truth_rays.setValue(4096)
    with qtbot.waitSignal(model.progress, timeout=30000):
        dock.compute.click()
    assert model.busy
    assert dock.cancel.isEnabled()
    assert all(bar.isVisible() for bar in dock.bars.values())
    with qtbot.waitSignal(model.computer.cancelled, timeout=30000):
        dock.cancel.click()
    assert not model.busy
    assert model.references is None
    assert model.computer.last_error is None
    assert model.message.startswith("Cancelled")
    assert not any(bar.isVisible() for bar in dock.bars.values())
    assert not dock.cancel.isEnabled()
    # nothing of the cancelled run arrives later
    qtbot.wait(200)
    assert model.references is None


def test_a_short_sweep_measures_each_setting_and_restores_the_users(qtbot, make_window):
    window = accuracy_window(qtbot, make_window)
    window.state.update_settings(ray_count=24, distribution="hammersley", seed=3)
    wait_for_frame(qtbot, window)
    model, dock = window.accuracy_model, window.accuracy
    refs = compute(qtbot, window)
    before = window.state.settings
    visibility_before = read_buffers(window, ("visibility",))["visibility"]

    dock.axes["rays"].setText("4,16")
    dock.axes["distributions"].setText("fibonacci")
    for name, box in dock.techniques.items():  # the hemisphere technique's grid alone
        box.setChecked(name == "hemisphere")
    dock.interleave.setCurrentText("plain")
    dock.sweep_repeat.setValue(1)
    dock.run_sweep.click()
    assert model.sweep.busy
    qtbot.waitUntil(lambda: not model.sweep.busy, timeout=60000)

    assert model.sweep.stopped is None
    records = model.curves.records
    assert [(r.rays, r.distribution, r.interleave) for r in records] == \
        [(4, "fibonacci", False), (16, "fibonacci", False)]
    for r in records:
        assert r.ssao_ms > 0 and len(r.ssao_ms_runs) == 1
        assert (r.radius, r.cosine, r.params["seed"]) == (before.radius, before.cosine, 3)
        assert isinstance(r.pareto["converged"], bool)
    assert records[1].rmse("converged") < records[0].rmse("converged")
    assert dock.pictured_curves is model.curves
    # the user's setting, exactly, in the state and on screen
    assert window.state.settings == before
    frame = wait_for_frame(qtbot, window)
    assert frame.settings == before
    np.testing.assert_array_equal(read_buffers(window, ("visibility",))["visibility"],
                                  visibility_before)
    assert model.current_references() is refs

    # what the sweep measured at 4 rays is what that setting gives when chosen
    window.state.update_settings(ray_count=4, distribution="fibonacci")
    wait_for_frame(qtbot, window)
    visibility = read_buffers(window, ("visibility",))["visibility"]
    assert error_stats(visibility, refs.converged, refs.mask).rmse == records[0].rmse("converged")
    assert error_stats(visibility, refs.raytraced, refs.mask).rmse == records[0].rmse("raytraced")


def test_the_sweep_needs_current_references(qtbot, make_window):
    window = accuracy_window(qtbot, make_window)
    window.accuracy.run_sweep.click()
    assert not window.accuracy_model.sweep.busy
    assert "compute them first" in window.accuracy.source.text()


def test_a_bench_file_gives_the_curves(qtbot, make_window, tmp_path):
    window = accuracy_window(qtbot, make_window)
    model, dock = window.accuracy_model, window.accuracy
    records = [{"rays": n, "distribution": d, "interleave": False, "ssao_ms": ms,
                "rmse_converged": e, "rmse_raytraced": 0.1 + e}
               for d, scale in (("uniform", 2.0), ("fibonacci", 1.0))
               for n, ms, e in ((4, 1.0 * scale, 0.06), (16, 3.0 * scale, 0.02))]
    path = tmp_path / "bench.json"
    path.write_text(json.dumps({"size": [320, 240], "scene": {"name": "default"},
                                "records": records}))
    assert dock.load_file(path)
    loaded = model.curves.records
    assert [{k: r.to_json()[k] for k in records[0]} for r in loaded] == records
    # a file without the front gets it computed: uniform is beaten at both ray counts
    assert [r.pareto["converged"] for r in loaded] == [False, False, True, True]
    assert dock.pictured_curves is model.curves
    assert "320×240" in dock.source.text() and "differs from the render size" in \
        dock.source.text()

    bad = tmp_path / "bad.json"
    bad.write_text("{\"records\": []}")
    assert not dock.load_file(bad)
    assert "no 'records'" in dock.source.text()
    assert model.curves.records is loaded  # the last good curves stay


def test_the_pixel_inspector_shows_the_pixels_reference_values(qtbot, make_window, tmp_path):
    window = accuracy_window(qtbot, make_window)
    data = read_buffers(window, ("visibility", "position"))
    rows, cols = np.nonzero((data["position"][..., 2] != 0) & (data["visibility"] < 0.8))
    pixel = (int(cols[len(cols) // 2]), int(rows[len(rows) // 2]))
    window.state.select_pixel(pixel)
    probe = wait_probe(qtbot, window, pixel)
    assert probe.references is None
    assert "references" not in window.inspector.verdict.text()

    refs = compute(qtbot, window)
    qtbot.waitUntil(lambda: window.probe.probe.references is not None)
    probe = window.probe.probe
    converged = float(refs.converged[pixel[1], pixel[0]])
    raytraced = float(refs.raytraced[pixel[1], pixel[0]])
    assert (probe.references.converged, probe.references.raytraced) == (converged, raytraced)
    text = window.inspector.verdict.text()
    assert f"converged {converged:.6f} ({CONVERGED_RAYS} fibonacci rays)" in text
    assert f"ray-traced {raytraced:.6f} ({TRUTH_RAYS} rays)" in text
    assert f"GPU {probe.gpu_visibility:.6f}" in text

    window.saving.export_samples(tmp_path / "pixel.json")
    saved = json.loads((tmp_path / "pixel.json").read_text())
    assert (saved["visibility_converged"], saved["visibility_raytraced"]) == \
        (converged, raytraced)
    assert saved["reference_rays"] == {"converged": CONVERGED_RAYS, "raytraced": TRUTH_RAYS}
    window.saving.export_samples(tmp_path / "pixel.csv")
    with open(tmp_path / "pixel.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {(float(r["visibility_converged"]), float(r["visibility_raytraced"]))
            for r in rows} == {(converged, raytraced)}

    # stale references: the values go, rather than describe another view
    window.state.set_camera(window.state.camera.orbit(5.0, 0.0))
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(lambda: window.probe.probe is not None
                    and window.probe.probe.frame_version == window.viewport.frame.version)
    assert window.probe.probe.references is None
    assert math.isfinite(window.probe.probe.cpu_visibility)


def test_without_an_announced_ssao_frame_the_model_times_the_setting(qtbot, make_window):
    """Two quick paints are announced as one frame; when the announced one ran nothing,
    the SSAO time comes from the model's own run of the setting through the viewport."""
    window = accuracy_window(qtbot, make_window)
    model = window.accuracy_model
    compute(qtbot, window)
    version = window.viewport.frame.version
    model._measured = None  # as if no announced frame had run the SSAO pass
    model._evaluated = None
    model.on_frame(window.viewport.frame)
    assert model.current.ssao_ms is None
    qtbot.waitUntil(lambda: model.current is not None and model.current.ms_source == "measured")
    assert model.current.ssao_ms > 0
    assert model.current.frame_version > version  # the viewport painted the user's again
    assert window.accuracy.current_point[0] == model.current.ssao_ms
    assert model.current.settings == window.state.settings


def test_cancel_stops_a_sweep_and_keeps_the_users_setting(qtbot, make_window):
    window = accuracy_window(qtbot, make_window)
    model, dock = window.accuracy_model, window.accuracy
    compute(qtbot, window)
    before = window.state.settings
    dock.axes["rays"].setText("4,8,16,32,64,128")
    dock.sweep_repeat.setValue(1)
    with qtbot.waitSignal(model.sweep.progress, timeout=30000,
                          check_params_cb=lambda done, total: done >= 1):
        dock.run_sweep.click()
    assert dock.sweep_bar.isVisible() and dock.cancel.isEnabled()
    with qtbot.waitSignal(model.sweep.finished, timeout=30000) as finished:
        dock.cancel.click()
    assert finished.args == [None]
    assert model.sweep.stopped == "cancelled"
    assert 1 <= len(model.sweep.records) < len(model.sweep.settings)
    assert model.curves is None
    assert not dock.sweep_bar.isVisible()
    assert window.state.settings == before
    assert wait_for_frame(qtbot, window).settings == before


def test_closing_the_window_while_computing_stops_the_worker(qtbot, make_window):
    window = accuracy_window(qtbot, make_window)
    model, dock = window.accuracy_model, window.accuracy
    dock.qualities["hemisphere"].setValue(16384)
    dock.truth_rays.setValue(4096)
    with qtbot.waitSignal(model.progress, timeout=30000):
        dock.compute.click()
    window.close()  # cancels and waits for the batch in progress
    assert not model.computer._thread.isRunning()
    assert model.references is None
