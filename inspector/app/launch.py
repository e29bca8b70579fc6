"""``ssao-inspector gui``: open the window, or take a screenshot of it, or time it.

This module imports no Qt itself: ``ssao-inspector`` builds every command's arguments
from here and inspector/commands, so that ``render`` and ``bench`` never load Qt. The
window's modules are imported when ``run`` opens it.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from gl.context import GLUnavailableError
from gl.ray_file import RAY_FILE_HELP, RayFileError, load_ray_set
from gl.rays import MAX_RAYS
from gl.settings import SHARED
from gl.techniques import TECHNIQUES, check_most, scene_tables, technique

from ..commands.args import (
    UsageError,
    add_assignment_argument,
    add_frame_limit_argument,
    add_scene_argument,
    add_shared_arguments,
    add_technique_arguments,
    assignment_technique,
    input_from,
    parse_list,
    parse_pixel,
    parse_size,
    parse_technique,
    technique_changes,
    user_technique_from,
)

READY_TIMEOUT_MS = 120_000
BENCHMARK_SIZE = (640, 480)


def add_parser(sub) -> argparse.ArgumentParser:
    parser = sub.add_parser("gui", help="open the inspector window (the default command)")
    add_scene_argument(parser, "the last scene, else the built-in default scene")
    parser.add_argument("--screenshot", type=Path, metavar="FILE",
                        help="render, save a PNG of the whole window with its docks, exit")
    parser.add_argument("--benchmark-fps", type=int, metavar="FRAMES", nargs="?", const=20,
                        help=f"time FRAMES orbiting frames at {BENCHMARK_SIZE[0]}x"
                        f"{BENCHMARK_SIZE[1]} (or --size) with the settings given (e.g. "
                        "--rays 32), SSAO off and on; print the frame rates and exit")
    parser.add_argument("--benchmark-latency", type=int, metavar="ROUNDS", nargs="?", const=5,
                        help="time each key (s r R e E and the arrows) and a click on the "
                        "viewport, ROUNDS times, from the input until its picture and the "
                        "pixel inspector are on screen, in a 1440x900 window at "
                        f"{BENCHMARK_SIZE[0]}x{BENCHMARK_SIZE[1]}; print them and exit")
    parser.add_argument("--size", type=parse_size, metavar="WxH",
                        help="render at a fixed size (default: the viewport's own size)")
    parser.add_argument("--ssao", action="store_true", help="start with SSAO on (s toggles)")
    # the SSAO settings' flags, from the declarations; given ones apply for this run only
    add_assignment_argument(parser)
    add_shared_arguments(parser, defaults=False)
    add_technique_arguments(parser, defaults=False)
    parser.add_argument("--shader", type=Path, metavar="FILE",
                        help="your own SSAO fragment shader (the assignment's ssao.fp, or an "
                        "engine's pass, #version 330+): a technique of its own, named after "
                        "the file, chosen at the start")
    parser.add_argument("--rays-file", type=Path, metavar="FILE", help=RAY_FILE_HELP + " "
                        "(as Controls: Load rays…; Settings' rays goes back)")
    add_frame_limit_argument(parser)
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
    parser.add_argument("--sweep", metavar="T,T,...", nargs="?", type=parse_list(
                        parse_technique), const=tuple(TECHNIQUES),
                        help="then run the dock's sweep over these techniques' bench grids "
                        f"(default every one: {','.join(TECHNIQUES)}; implies --references)")
    parser.add_argument("--no-settings", action="store_true",
                        help="neither read nor write the saved layout and parameters "
                        "(always so with --screenshot and the benchmarks)")
    return parser


# The shared libraries Qt's xcb platform plugin loads (Debian's package names): without one
# Qt's own message blames xcb-cursor0 whichever is missing.
XCB_LIBRARIES = {"xcb-icccm": "libxcb-icccm4", "xcb-keysyms": "libxcb-keysyms1",
                 "xcb-cursor": "libxcb-cursor0", "xkbcommon-x11": "libxkbcommon-x11-0",
                 "xcb-render-util": "libxcb-render-util0", "xcb-image": "libxcb-image0"}


def missing_xcb_libraries(find=None) -> list[str]:
    """The Debian packages of the xcb plugin's libraries that are not installed."""
    import ctypes.util

    find = find or ctypes.util.find_library
    return [package for name, package in XCB_LIBRARIES.items() if find(name) is None]


def _check_display() -> None:
    """Qt aborts the process when it cannot reach a display or load its xcb plugin: say
    so in one line first."""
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
    if sys.platform.startswith("linux") and platform in ("", "xcb") \
            and not os.environ.get("WAYLAND_DISPLAY"):
        missing = missing_xcb_libraries()
        if missing:
            raise GLUnavailableError(
                f"Qt's xcb plugin needs {', '.join(missing)}, not installed: run "
                "`bash .ci/setup` as root (or apt-get install " + " ".join(missing) + ")")


def open_window(args: argparse.Namespace):
    """The main window the ``gui`` arguments describe, not shown yet: the saved layout and
    parameters (unless a one-shot run or --no-settings), the last scene only when none is
    named, and the flags over them for this run. Raises on bad arguments (one line)."""
    from ..models.state import SHOWABLE
    from .window import MainWindow, application

    if args.buffer is not None and args.buffer not in SHOWABLE:
        raise ValueError(f"--buffer must be one of {', '.join(SHOWABLE)}, got {args.buffer!r}")
    # a bad SCENE, or a flag above the scene's most, is one line and exit 2, before any
    # window
    # a frame that does not hold together as declared opens all the same: the window says
    # so over the viewport (the line is on stderr too), where its pictures show it
    args.accept_frame = True
    scene, _ = input_from(args, proxies=True)  # the window moves big meshes
    ray_set = rays_file_from(args)  # --rays-file: a file that is not N x 3 numbers, likewise
    for name, given in technique_changes(args).items():
        check_most(scene, name, given)
    application(sys.argv[:1])
    one_shot = args.screenshot is not None or args.benchmark_fps is not None \
        or args.benchmark_latency is not None
    persist = not (one_shot or args.no_settings)
    window = MainWindow(scene, persist=persist, restore=persist,
                        restore_scene=args.scene is None)
    if args.window_size:
        window.resize(*args.window_size)
    elif args.benchmark_latency is not None:
        from .scripted import LATENCY_WINDOW

        window.resize(*LATENCY_WINDOW)
    changes = {name: getattr(args, p.dest) for name, p in SHARED.items()
               if getattr(args, p.dest) is not None}
    values = technique_changes(args)
    if args.scene is not None:  # the scene's own starting values, where no flag gives them
        if "radius" not in changes and scene.radius is not None:
            changes["radius"] = scene.radius  # a frame's AO pass's, a view's, a scene file's
        for name, (own, _) in scene_tables(scene).items():
            for param in scene.ssao[name]:
                if param != "most" and param not in values.get(name, {}):
                    values.setdefault(name, {})[param] = getattr(own, param)
    if args.technique is not None:
        changes["technique"] = args.technique
    if args.ssao:
        changes["enabled"] = True
    window.for_this_run(buffer=args.buffer, render_size=args.size, values=values,
                        as_assignment=args.as_assignment, **changes)
    if ray_set is not None:
        window.state.set_ray_set(ray_set)
    return window


def rays_file_from(args: argparse.Namespace):
    """The user's rays of --rays-file FILE, checked (gl/ray_file.py: a RaySet), its findings
    on stderr one line each; None without it. UsageError for a file that is not N x 3
    finite numbers, more rays than the pass holds, or --technique one that takes none."""
    if getattr(args, "rays_file", None) is None:
        return None
    spec = technique(args.technique) if args.technique is not None else None
    if spec is not None and "ray_count" not in {p.name for p in spec.parameters}:
        raise UsageError(f"--rays-file gives rays to the hemisphere pass or your own shader, "
                         f"not {spec.name}")
    user = getattr(spec, "user", None)
    try:
        ray_set = load_ray_set(args.rays_file, user.max_rays if user is not None
                               and user.max_rays else MAX_RAYS)
    except RayFileError as exc:
        raise UsageError(str(exc)) from None
    for finding in ray_set.check.findings:
        print(f"note: {ray_set.source}: {finding}", file=sys.stderr)
    return ray_set


def run(args: argparse.Namespace) -> int:
    user_technique_from(args)  # a file of neither contract: one line, before any window
    technique_changes(args)  # a parameter out of range: one line, before any window
    assignment_technique(args)
    _check_display()
    pixel = parse_pixel(args.select) if args.select else None
    # the window (and Qt) from here on: imported when it opens, see the module's docstring
    from . import scripted
    from .window import application, process_events_until

    window = open_window(args)
    app = application()
    window.show()
    if args.benchmark_fps is not None:
        try:
            return scripted.benchmark(window, args.benchmark_fps, args.size or BENCHMARK_SIZE)
        finally:
            window.close()
    if args.benchmark_latency is not None:
        try:
            return scripted.benchmark_latency(window, args.benchmark_latency, BENCHMARK_SIZE,
                                              READY_TIMEOUT_MS)
        finally:
            window.close()
    accuracy = args.references or args.sweep is not None
    if (pixel is not None or accuracy) and not process_events_until(
            lambda: window.feed.frame is not None, READY_TIMEOUT_MS):
        raise GLUnavailableError(window.viewport.failure or "the viewport never rendered")
    if accuracy:
        scripted.prepare_accuracy(window, args.sweep)
    if pixel is not None:
        window.state.select_pixel(pixel)
    if args.screenshot is not None:
        try:
            return scripted.screenshot(window, args.screenshot, READY_TIMEOUT_MS)
        finally:
            window.close()
    # an error in a slot is a bug: the window says so (the details go to stderr)
    sys.excepthook = window.report_unexpected
    try:
        return app.exec()
    finally:
        sys.excepthook = sys.__excepthook__
