"""A user's shader timed where it can be stopped, before it runs where it cannot.

llvmpipe has no watchdog: a draw that takes minutes holds the window (or the command) for
minutes. So before the user's shader is drawn in-process (the window, render, bench; and
again after each save in the window), it is drawn once in a process of its own on a small
frame of the probes (gl/user/probes.py: scene_frame), and stopped there if it takes longer
than the limit. Its time there, scaled by the pixels of the frame it is meant for, says
whether one frame there would take longer than the limit too: such a shader is refused,
named, in one line.
"""

from __future__ import annotations

import multiprocessing
import time
from pathlib import Path

import numpy as np

from .shader import UserShaderError

FRAME_LIMIT_S = 10.0  # one frame of the user's shader, at the size it is meant for, at most
START_LIMIT_S = 60.0  # the test process's start and the shader's build
PROBE_RAYS = 64


def _draw_once(path: str, rays: np.ndarray, queue) -> None:
    """In its own process: the seconds one draw of the probes' scene frame takes."""
    try:
        from ..context import create_headless_context
        from .probes import scene_frame
        from .shader import UserRun, read_user_shader

        ctx = create_headless_context()
        run = UserRun(ctx, read_user_shader(path))
        capture = scene_frame()
        queue.put(("ready", None, None))  # started and built: the draws are timed from here
        # llvmpipe compiles a program's code at its first draw: that one is not the
        # frame's time (it would be scaled by the pixels with it), the second is
        start = time.perf_counter()
        run.run(capture, rays, 0.1)
        queue.put(("first", time.perf_counter() - start, capture.size))
        start = time.perf_counter()
        run.run(capture, rays, 0.1)
        queue.put(("seconds", time.perf_counter() - start, capture.size))
    except UserShaderError as exc:
        queue.put(("error", str(exc), None))
    except Exception as exc:  # an engine failure: named
        queue.put(("error", f"{path}: {type(exc).__name__}: {exc}", None))


def _next(queue, process, seconds: float):
    """The process's next message, or None when none came within ``seconds``."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if not queue.empty():
            return queue.get()
        if not process.is_alive() and queue.empty():
            return ("error", "the shader's test run stopped before it finished", None)
        time.sleep(0.02)
    return None


def preflight(path: Path | str, size: tuple[int, int], limit: float = FRAME_LIMIT_S,
              rays: np.ndarray | None = None) -> float:
    """The estimated seconds of one frame of ``path``'s shader at ``size``; UserShaderError
    (one line) when the small frame alone takes longer than ``limit`` (it is stopped), when
    the estimate does, or when it does not build."""
    from ..rays import hemisphere_rays

    rays = hemisphere_rays(PROBE_RAYS, "uniform", seed=0) if rays is None else rays
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=_draw_once, args=(str(path), rays, queue), daemon=True)
    process.start()
    try:
        # the process's own start (Python, numpy, a GL context, the build) is not timed
        message = _next(queue, process, START_LIMIT_S)
        for step in ("ready", "first"):  # each draw within the limit, the first too
            if message is not None and message[0] == step:
                message = _next(queue, process, limit)
    finally:
        if process.is_alive() and queue.empty():
            process.kill()
        process.join(5)
    if message is None:
        raise UserShaderError(f"{Path(path).name}: one draw of a 160x120 frame did not "
                              f"finish within {limit:g} s (a loop that never ends?): stopped "
                              "before it could hold the window")
    kind, value, probe_size = message
    if kind == "error":
        raise UserShaderError(value)
    estimate = value * (size[0] * size[1]) / (probe_size[0] * probe_size[1])
    if value > limit or estimate > limit:
        raise UserShaderError(
            f"{Path(path).name}: one frame at {size[0]}x{size[1]} would take about "
            f"{estimate:.0f} s (a 160x120 frame took {value:.1f} s), more than the "
            f"{limit:g} s a frame may: not run (check it with `ssao-inspector check`)")
    return estimate


__all__ = ["FRAME_LIMIT_S", "preflight"]
