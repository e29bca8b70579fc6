"""The window run by a script instead of a user: ``gui --references/--sweep`` (compute the
accuracy dock's contents first), ``gui --screenshot`` (save the whole window once it has
settled), ``gui --benchmark-fps`` (time frames while orbiting) and ``gui
--benchmark-latency`` (time each input until its picture is on screen)."""

from __future__ import annotations

import os
import statistics
import time
from pathlib import Path

from PySide6.QtCore import QEvent, QEventLoop, QObject, QPoint, Qt

from gl.context import GLUnavailableError
from gl.techniques import technique

from ..results.files import write_atomic
from ..viewport import IDLE_BUILD_MS
from .window import MainWindow, process_events_until

BURST = 5  # consecutive timed frames of one case in --benchmark-fps


def _wait(*signals) -> None:
    # a blocking event loop rather than a polling one: polling holds the GIL so often that
    # the worker threads take half as long again
    loop = QEventLoop()
    for signal in signals:
        signal.connect(loop.quit)
    loop.exec()
    for signal in signals:
        signal.disconnect(loop.quit)


def prepare_accuracy(window: MainWindow, sweep: tuple[str, ...] | None = None) -> None:
    """Compute the references of the frame on screen (and run a sweep over the techniques
    ``sweep``, their bench grids), waiting for them; the accuracy dock comes to the front."""
    model = window.accuracy_model
    window.accuracy.show()
    window.accuracy.raise_()
    start = time.perf_counter()
    model.compute_references()
    computer = model.computer
    _wait(computer.finished, computer.cancelled, computer.failed)
    if model.references is None:
        raise RuntimeError(f"the references were not computed: {model.message}")
    print(f"references: {model.message} ({time.perf_counter() - start:.1f} s in all)")
    if sweep is not None:
        start = time.perf_counter()
        model.run_sweep(model.sweep_settings(tuple(sweep)))
        _wait(model.sweep.finished)
        if model.curves is None or model.curves.source != "sweep":
            raise RuntimeError(f"the sweep did not finish: {model.sweep.stopped}")
        print(f"sweep: {len(model.curves.records)} settings in "
              f"{time.perf_counter() - start:.1f} s")


def screenshot(window: MainWindow, path: Path, timeout_ms: int) -> int:
    """Save a PNG of the whole window, with its docks, once it has settled."""
    if not process_events_until(lambda: window.settled() or window.viewport.failure,
                                timeout_ms):
        raise GLUnavailableError("the window did not finish rendering in time")
    if window.viewport.failure:
        raise GLUnavailableError(window.viewport.failure)
    process_events_until(lambda: False, 300)  # let the GL docks paint their last frame
    image = window.grab()
    path.parent.mkdir(parents=True, exist_ok=True)

    def save(tmp: str) -> None:
        if not image.save(tmp, "PNG"):
            raise OSError(f"cannot write {path}")

    write_atomic(path, save)
    frame = window.feed.frame
    print(f"{window.state.scene.name}: {frame.size[0]}x{frame.size[1]}, "
          f"{frame.report.summary()}")
    print(f"wrote {path} ({image.width()}x{image.height()})")
    return 0


def _time_frame(window: MainWindow, change) -> tuple[float, float, list[str]]:
    """One frame after ``change()``: (paintGL ms, wall ms from the change until the frame
    is painted and published, the passes that ran)."""
    viewport, feed = window.viewport, window.feed
    count, shown = viewport.paint_count, feed.shown
    start = time.perf_counter()
    change()
    if not process_events_until(lambda: viewport.paint_count > count, 60_000):
        raise GLUnavailableError("the viewport stopped painting")
    process_events_until(lambda: feed.shown > shown, 1_000)
    wall = (time.perf_counter() - start) * 1e3
    frame = viewport.frame
    return frame.frame_ms, wall, [t.name for t in frame.report.ran]


def benchmark(window: MainWindow, frames: int, size: tuple[int, int]) -> int:
    """Frames per second of the window's viewport on the default scene (or SCENE), with
    the technique and parameters the window was given."""
    if frames < 2:
        raise ValueError("--benchmark-fps needs at least 2 frames")
    state, viewport = window.state, window.viewport
    window.gbuffers.close()  # the docks' read-backs are not part of a frame
    window.set_render_size(size)
    state.update_settings(enabled=False)
    if not process_events_until(lambda: window.feed.frame is not None or viewport.failure,
                                120_000) or viewport.failure:
        raise GLUnavailableError(viewport.failure or "the viewport never rendered")
    renderer = viewport.ctx.info.get("GL_RENDERER", "?")
    what = technique(state.settings.technique).status_text(state.settings)
    print(f"{state.scene.name}: {state.scene.triangle_count} triangles, "
          f"{size[0]}x{size[1]}, {what}, {renderer}, "
          f"{os.cpu_count()} cores; window {window.width()}x{window.height()}, viewport "
          f"{viewport.width()}x{viewport.height()}")

    def orbit(enabled: bool):
        def change() -> None:
            viewport.set_moving(True)  # as a drag does: big meshes by their proxies
            state.update_settings(enabled=enabled)
            state.set_camera(state.camera.orbit(1.0, 0.0))
        return change

    flip = [1]

    def radius() -> None:
        viewport.set_moving(False)
        flip[0] = -flip[0]
        state.step_radius(flip[0])

    # Each case runs as a burst of consecutive frames, as a user's drag does (the first
    # frame of a burst, which switches SSAO on or off and so repaints the controls, is not
    # timed); the bursts are interleaved, so that the cases see the same background load
    # (timings on a shared 2-core machine drift by tens of percent from minute to minute).
    cases = {"SSAO off, orbiting": orbit(False), "SSAO on, orbiting": orbit(True),
             "SSAO on, radius changes": radius}
    times: dict[str, list[tuple[float, float]]] = {label: [] for label in cases}
    passes: dict[str, list[str]] = {}
    rounds = 1 + -(-frames // BURST)  # the first round warms up (compiles, allocations)
    for i in range(rounds):
        for label, change in cases.items():
            for j in range(BURST + 1):
                paint, wall, ran = _time_frame(window, change)
                if i > 0 and j > 0 and len(times[label]) < frames:
                    times[label].append((paint, wall))
                    passes[label] = ran
    for label, values in times.items():
        paint = statistics.median(v[0] for v in values)
        wall = statistics.median(v[1] for v in values)
        print(f"{label:24s} {1000.0 / wall:6.2f} fps  (median frame {wall:.1f} ms; "
              f"in paintGL {paint:.1f} ms = {1000.0 / paint:.1f} fps; "
              f"passes: {', '.join(passes[label])})")
    viewport.set_moving(False)
    if state.scene.has_proxies:
        geometries = state.scene.geometries()
        drawn = sum((g.proxy or g).triangle_count for g in geometries)
        print(f"while orbiting, big meshes drawn by their proxies: {drawn:,} of "
              f"{state.scene.triangle_count:,} triangles")
    _time_ray_steps(window, min(frames, 10))
    state.reset_camera()
    return 0


def _time_ray_steps(window: MainWindow, steps: int) -> None:
    """What an e or E costs until its picture is on screen: after a pause (the idle window
    has built the neighbouring counts' programs), and pressed again at once (a count with
    no program yet: the uniform loop draws it)."""
    state = window.state
    state.update_settings(enabled=True)
    direction = [1]
    spec = technique(state.settings.technique)  # e and E step its stepped count
    stepped = spec.parameters[spec.stepped]

    def step() -> None:
        value = getattr(state.values, spec.stepped)
        if not stepped.low < value + direction[0] < stepped.high:
            direction[0] = -direction[0]
        state.step_samples(direction[0])

    name = stepped.label
    for label, pause in ((f"{name} step after a pause", 4 * IDLE_BUILD_MS),
                         (f"{name} steps at once", 0)):
        walls, ssao, notes = [], [], 0
        for _ in range(steps + 1):
            process_events_until(lambda: False, pause)
            _, wall, _ = _time_frame(window, step)
            report = window.viewport.frame.report
            walls.append(wall)
            ssao.append(report.ambient_ms or 0.0)
            notes += bool(report.notes)
        print(f"{label:24s} {statistics.median(walls[1:]):6.1f} ms from the key to the frame, "
              f"SSAO {statistics.median(ssao[1:]):.1f} ms (medians of {steps}; {notes} of "
              f"{steps + 1} drawn by the uniform loop)")


# --- latency: an input event until its picture and the pixel inspector are on screen ----
LATENCY_WINDOW = (1440, 900)
LATENCY_KEYS = ("s", "r", "R", "e", "E", "Right", "Left", "Down", "Up")
LATENCY_PAUSE_MS = 300  # between two inputs: a user's pace (and the docks catch up)


class _Painted(QObject):
    """Records when each watched widget was last painted (a Paint event reached it)."""

    def __init__(self, widgets):
        super().__init__()
        self.at: dict[QObject, float] = {}
        self.widgets = list(widgets)
        for widget in self.widgets:
            widget.installEventFilter(self)

    def eventFilter(self, watched, event) -> bool:  # noqa: N802 (Qt's name)
        if event.type() == QEvent.Type.Paint:
            self.at[watched] = time.perf_counter()
        return False

    def remove(self) -> None:
        for widget in self.widgets:
            widget.removeEventFilter(self)


def _time_input(window: MainWindow, send, swaps, painted: _Painted, timeout_ms: int):
    """``send()`` an input; once it is on screen, (ms to the composite that showed its
    picture, ms to the one that showed the filled pixel inspector, paintGL ms and passes
    ms of its frame (0 when it needed none)); None if it never came."""
    state, viewport, inspector = window.state, window.viewport, window.inspector
    table = inspector.table.viewport()
    before = viewport.frame
    start = time.perf_counter()
    send()
    wanted = (state.settings, state.camera, state.scene)
    pixel = state.selected_pixel

    def shown() -> bool:
        frame = viewport.frame
        if frame is None or (frame.settings, frame.camera, frame.scene) != wanted:
            return False
        if frame is not before and not any(t > start and f is frame for t, f in swaps):
            return False  # rendered, not yet on screen
        probe = inspector.probe
        return pixel is None or (probe is not None and probe.pixel == pixel
                                 and probe.frame_version == frame.version
                                 and painted.at.get(table, 0) > start)

    if not process_events_until(shown, timeout_ms):
        return None
    process_events_until(lambda: swaps[-1][0] > painted.at.get(table, 0), 2_000)
    frame = viewport.frame
    picture = next((t for t, f in swaps if t > start and f is frame), None)
    if picture is None:  # no new frame (an arrow): the marker moved in the overlay
        overlay = painted.at.get(viewport.overlay, start)
        picture = next((t for t, _ in swaps if t > overlay), time.perf_counter())
    # the window composite that put the filled table on screen
    filled = painted.at.get(table, start)
    done = next((t for t, _ in swaps if t > filled), time.perf_counter())
    new = frame is not before
    return ((picture - start) * 1e3, (done - start) * 1e3,
            frame.frame_ms if new else 0.0, frame.report.total_ms if new else 0.0)


def benchmark_latency(window: MainWindow, rounds: int, size: tuple[int, int],
                      timeout_ms: int) -> int:
    """From an input (a key through Qt's shortcuts, a click on the viewport) until what it
    changes is on screen: the viewport's new frame composited (its ``frameSwapped``) and the
    pixel inspector painted with the selected pixel of that frame. Each kind ``rounds``
    times, interleaved, after a warm-up round; medians and maxima, and where the time went."""
    from PySide6.QtTest import QTest

    if rounds < 1:
        raise ValueError("--benchmark-latency needs at least 1 round")
    state, viewport, inspector = window.state, window.viewport, window.inspector
    window.set_render_size(size)
    state.update_settings(enabled=True)
    window.activateWindow()
    viewport.setFocus()
    if not process_events_until(lambda: window.feed.frame is not None or viewport.failure,
                                timeout_ms) or viewport.failure:
        raise GLUnavailableError(viewport.failure or "the viewport never rendered")
    centre = (size[0] // 2, size[1] // 2)
    state.select_pixel(centre)
    swaps: list[tuple[float, object]] = []
    viewport.frameSwapped.connect(lambda: swaps.append((time.perf_counter(), viewport.frame)))
    painted = _Painted([inspector.table.viewport(), viewport.overlay])
    renderer = viewport.ctx.info.get("GL_RENDERER", "?")
    print(f"{state.scene.name}: {size[0]}x{size[1]}, "
          f"{technique(state.settings.technique).status_text(state.settings)}, {renderer}, "
          f"{os.cpu_count()} cores; window {window.width()}x{window.height()}, viewport "
          f"{viewport.width()}x{viewport.height()}; a pixel selected")

    def settle() -> None:
        process_events_until(lambda: window.settled() or viewport.failure is not None,
                             timeout_ms)
        process_events_until(lambda: False, LATENCY_PAUSE_MS)

    clicks = [0]

    def click() -> None:
        # two points a little apart, in turn: each click selects a new pixel
        clicks[0] += 1
        x, _, w, _ = viewport.display_rect or (0, 0, viewport.width(), viewport.height())
        ratio = viewport.devicePixelRatioF()
        at = QPoint(int((x + w * (0.45 if clicks[0] % 2 else 0.55)) / ratio),
                    int(viewport.height() * 0.5))
        QTest.mouseClick(viewport, Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier,
                         at)

    def key(name: str):
        code = getattr(Qt.Key, f"Key_{name.upper() if len(name) == 1 else name}")
        shift = Qt.KeyboardModifier.ShiftModifier if name in ("R", "E") else \
            Qt.KeyboardModifier.NoModifier
        return lambda: QTest.keyClick(viewport, code, shift)

    kinds = {name: key(name) for name in LATENCY_KEYS}
    kinds["click"] = click  # another pixel while one is selected
    kinds["1st click"] = click  # with none selected: the probe's buffers are asked for
    results: dict[str, list[tuple[float, float, float, float]]] = {k: [] for k in kinds}
    for i in range(rounds + 1):
        for name, send in kinds.items():
            if name == "1st click":
                state.select_pixel(None)
            settle()
            timed = _time_input(window, send, swaps, painted, timeout_ms)
            if timed is None:
                raise GLUnavailableError(f"{name}: the window did not show it in time")
            if i > 0:
                results[name].append(timed)
    painted.remove()
    print(f"medians of {rounds} (max) in ms, from the input to the window composite that "
          "showed: its picture, the pixel inspector filled; of that, the frame's passes "
          "and the rest (probe, docks, composite)")
    print(f"{'input':9s} {'picture':>14s} {'inspector':>14s} {'passes':>7s} {'rest':>6s}")
    for name, values in results.items():
        pic = [v[0] for v in values]
        whole = [v[1] for v in values]
        passes = statistics.median(v[3] for v in values)
        print(f"{name:9s} {statistics.median(pic):6.1f} ({max(pic):5.0f}) "
              f"{statistics.median(whole):6.1f} ({max(whole):5.0f}) {passes:7.1f} "
              f"{statistics.median(whole) - passes:6.1f}")
    return 0
