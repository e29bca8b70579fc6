"""``ssao-inspector gui``: open the window, or take a screenshot of it, or time it.

Qt is imported here only, so ``ssao-inspector render`` never loads it.
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

from gl.context import GLUnavailableError
from gl.rays import DISTRIBUTIONS

READY_TIMEOUT_MS = 120_000
BENCHMARK_SIZE = (640, 480)
BENCHMARK_RAYS = 32
BURST = 5  # consecutive timed frames of one case in --benchmark-fps


def add_gui_arguments(parser: argparse.ArgumentParser, parse_size, parse_rays,
                      parse_radius) -> None:
    parser.add_argument("scene", nargs="?", help="a scene file (.toml) or a mesh file; "
                        "default: the last scene, else the built-in default scene")
    parser.add_argument("--screenshot", type=Path, metavar="FILE",
                        help="render, save a PNG of the whole window with its docks, exit")
    parser.add_argument("--benchmark-fps", type=int, metavar="FRAMES", nargs="?", const=20,
                        help=f"time FRAMES orbiting frames at {BENCHMARK_SIZE[0]}x"
                        f"{BENCHMARK_SIZE[1]} with {BENCHMARK_RAYS} rays, SSAO off and on; "
                        "print the frame rates and exit")
    parser.add_argument("--size", type=parse_size, metavar="WxH",
                        help="render at a fixed size (default: the viewport's own size)")
    parser.add_argument("--ssao", action="store_true", help="start with SSAO on (s toggles)")
    parser.add_argument("--rays", type=parse_rays, metavar="N")
    parser.add_argument("--radius", type=parse_radius, metavar="R")
    parser.add_argument("--distribution", choices=DISTRIBUTIONS)
    parser.add_argument("--seed", type=int)
    parser.add_argument("--buffer", help="the buffer shown (final, diffuse, position, normal, "
                        "depth, material, visibility, silhouette)")
    parser.add_argument("--select", metavar="COL,ROW",
                        help="select a pixel (column, row from the top-left) for the inspector")
    parser.add_argument("--window-size", type=parse_size, metavar="WxH", default=None,
                        help="main window size (default 1600x1000, or 90 %% of the screen "
                        "where that is smaller)")
    parser.add_argument("--references", action="store_true",
                        help="compute the references of the first frame (Accuracy vs cost "
                        "dock, brought to the front) before the screenshot or the window")
    parser.add_argument("--sweep", metavar="N,N,...", nargs="?", const="4,8,16,32,64,128",
                        help="then run the dock's sweep over these ray counts (default the "
                        "bench's; implies --references)")
    parser.add_argument("--no-settings", action="store_true",
                        help="neither read nor write the saved layout and parameters "
                        "(always so with --screenshot and --benchmark-fps)")


def _parse_pixel(text: str) -> tuple[int, int]:
    parts = text.split(",")
    if len(parts) != 2 or not all(p.strip().lstrip("-").isdigit() for p in parts):
        raise ValueError(f"--select must look like 320,240, got {text!r}")
    return int(parts[0]), int(parts[1])


def _check_display() -> None:
    """Qt aborts the process when it cannot reach a display: say so in one line first."""
    platform = os.environ.get("QT_QPA_PLATFORM", "")
    if platform.startswith("offscreen"):
        raise GLUnavailableError(
            "Qt's offscreen platform has no OpenGL here; run on an X server "
            "(e.g. xvfb-run -a ssao-inspector gui ...) with QT_QPA_PLATFORM=xcb")
    if sys.platform.startswith("linux") and platform in ("", "xcb") \
            and not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise GLUnavailableError(
            "no display (DISPLAY is not set); run on a desktop or under a virtual X server: "
            "xvfb-run -a -s '-screen 0 1600x1000x24' ssao-inspector gui ...")


def run_gui(args: argparse.Namespace) -> int:
    from gl.scene import load_scene

    _check_display()
    pixel = _parse_pixel(args.select) if args.select else None
    from .state import SHOWABLE

    if args.buffer is not None and args.buffer not in SHOWABLE:
        raise ValueError(f"--buffer must be one of {', '.join(SHOWABLE)}, got {args.buffer!r}")
    scene = load_scene(args.scene)  # a bad SCENE is one line and exit 2, before any window

    from .app import MainWindow, application, process_events_until

    app = application(sys.argv[:1])
    one_shot = args.screenshot is not None or args.benchmark_fps is not None
    persist = not (one_shot or args.no_settings)
    window = MainWindow(scene, persist=persist, restore=persist and args.scene is None)
    if args.window_size:
        window.resize(*args.window_size)
    changes = {k: v for k, v in (("ray_count", args.rays), ("radius", args.radius),
                                 ("distribution", args.distribution), ("seed", args.seed))
               if v is not None}
    if args.ssao:
        changes["enabled"] = True
    window.state.update_settings(**changes)
    if args.buffer:
        window.state.set_buffer(args.buffer)
    if args.size:
        window.set_render_size(args.size)
    window.show()
    if args.benchmark_fps is not None:
        try:
            return benchmark(window, args.benchmark_fps)
        finally:
            window.close()
    accuracy = args.references or args.sweep is not None
    if (pixel is not None or accuracy) and not process_events_until(
            lambda: window.viewport.frame is not None, READY_TIMEOUT_MS):
        raise GLUnavailableError(window.viewport.failure or "the viewport never rendered")
    if accuracy:
        prepare_accuracy(window, args.sweep)
    if pixel is not None:
        window.state.select_pixel(pixel)
    if args.screenshot is not None:
        try:
            return screenshot(window, args.screenshot)
        finally:
            window.close()
    return app.exec()


def prepare_accuracy(window, sweep: str | None = None) -> None:
    """Compute the references of the frame on screen (and run a sweep over the ray counts
    ``sweep``), waiting for them; the accuracy dock comes to the front."""
    from PySide6.QtCore import QEventLoop

    from .docks.accuracy import parse_ray_list

    def wait(*signals) -> None:
        # a blocking event loop rather than a polling one: polling holds the GIL so often
        # that the worker threads take half as long again
        loop = QEventLoop()
        for signal in signals:
            signal.connect(loop.quit)
        loop.exec()
        for signal in signals:
            signal.disconnect(loop.quit)

    model, dock = window.accuracy_model, window.accuracy
    dock.show()
    dock.raise_()
    start = time.perf_counter()
    rays = parse_ray_list(sweep) if sweep is not None else None  # bad input: before the wait
    model.compute_references(dock.converged_rays.value(), dock.truth_rays.value())
    computer = model.computer
    wait(computer.finished, computer.cancelled, computer.failed)
    if model.references is None:
        raise RuntimeError(f"the references were not computed: {model.message}")
    print(f"references: {model.message} ({time.perf_counter() - start:.1f} s in all)")
    if rays is not None:
        dock.sweep_rays.setText(",".join(map(str, rays)))
        start = time.perf_counter()
        model.run_sweep(dock.sweep_settings(), dock.sweep_repeat.value())
        wait(model.sweep.finished)
        if model.curves is None or model.curves["source"] != "sweep":
            raise RuntimeError(f"the sweep did not finish: {model.sweep.stopped}")
        print(f"sweep: {len(model.curves['records'])} settings in "
              f"{time.perf_counter() - start:.1f} s")


def _ready(window) -> bool:
    viewport = window.viewport
    frame = viewport.frame
    if viewport.failure or frame is None or not frame.is_current or window.loader.busy:
        return False
    if window.gbuffers.isVisible() and window.gbuffers.pictured_version != frame.version:
        window.gbuffers.refresh()
        return False
    selected = window.state.selected_pixel
    probe = window.probe.probe
    return selected is None or (probe is not None and probe.frame_version == frame.version)


def screenshot(window, path: Path) -> int:
    from .app import process_events_until

    if not process_events_until(lambda: _ready(window) or window.viewport.failure,
                                READY_TIMEOUT_MS):
        raise GLUnavailableError("the window did not finish rendering in time")
    if window.viewport.failure:
        raise GLUnavailableError(window.viewport.failure)
    process_events_until(lambda: False, 300)  # let the GL docks paint their last frame
    image = window.grab()
    path.parent.mkdir(parents=True, exist_ok=True)
    if not image.save(str(path)):
        raise OSError(f"cannot write {path}")
    frame = window.viewport.frame
    print(f"{window.state.scene.name}: {frame.size[0]}x{frame.size[1]}, "
          f"{frame.report.summary()}")
    print(f"wrote {path} ({image.width()}x{image.height()})")
    return 0


def _time_frame(window, change) -> tuple[float, float, list[str]]:
    """One frame after ``change()``: (paintGL ms, wall ms from the change until the frame
    is painted and handed on, the passes that ran)."""
    from .app import process_events_until

    viewport = window.viewport
    count = viewport.paint_count
    start = time.perf_counter()
    change()
    if not process_events_until(lambda: viewport.paint_count > count, 60_000):
        raise GLUnavailableError("the viewport stopped painting")
    process_events_until(lambda: not viewport._announce_pending, 1_000)
    wall = (time.perf_counter() - start) * 1e3
    frame = viewport.frame
    return frame.frame_ms, wall, [t.name for t in frame.report.ran]


def benchmark(window, frames: int) -> int:
    """Frames per second of the window's viewport on the default scene (or SCENE)."""
    from .app import process_events_until

    if frames < 2:
        raise ValueError("--benchmark-fps needs at least 2 frames")
    state, viewport = window.state, window.viewport
    window.gbuffers.close()  # the docks' read-backs are not part of a frame
    window.set_render_size(BENCHMARK_SIZE)
    state.update_settings(ray_count=BENCHMARK_RAYS, enabled=False)
    if not process_events_until(lambda: viewport.frame is not None or viewport.failure,
                                READY_TIMEOUT_MS) or viewport.failure:
        raise GLUnavailableError(viewport.failure or "the viewport never rendered")
    renderer = viewport.ctx.info.get("GL_RENDERER", "?")
    print(f"{state.scene.name}: {state.scene.triangle_count} triangles, "
          f"{BENCHMARK_SIZE[0]}x{BENCHMARK_SIZE[1]}, {BENCHMARK_RAYS} rays, {renderer}, "
          f"{os.cpu_count()} cores; window {window.width()}x{window.height()}, viewport "
          f"{viewport.width()}x{viewport.height()}")

    def orbit(enabled: bool):
        def change() -> None:
            state.update_settings(enabled=enabled)
            state.set_camera(state.camera.orbit(1.0, 0.0))
        return change

    flip = [1]

    def radius() -> None:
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
    state.reset_camera()
    return 0
