"""A soak of the whole window on Xvfb: a seeded stream of keys, clicks, drags, wheel steps,
resizes down to a 1x1 viewport, render sizes down to 1x1, control and dock toggles, and
scene loads (good ones, and bad files that must leave the scene in place), for a bounded
time and number of actions. Afterwards: no Python exception, no GL error, no error logged,
the GL objects that live do not grow, and memory stays flat.

Run with ``-s`` to see the figures.
"""

import contextlib
import ctypes
import gc
import logging
import os
import subprocess
import sys
import time
import traceback
from collections import Counter
from dataclasses import fields, replace

import numpy as np
import pytest
from PySide6.QtCore import QPoint, QPointF, Qt
from PySide6.QtGui import QWheelEvent
from PySide6.QtWidgets import QApplication

from gl.resources import default_scene_path
from inspector.docks.gbuffers import REFRESH_DELAY_MS
from inspector.models.state import initial_settings

from .conftest import MESHES, ROOT, live, rss_mb
from .gui_fixtures import gl_error, wait_for_frame

pytestmark = pytest.mark.gui

SEED = 20240611
SOAK_SECONDS = 22.0  # the random phase; the warm-up and the two checkpoints come on top
MAX_ACTIONS = 900
WARMUP_ACTIONS = 40
LOAD_TIMEOUT_MS = 20000
# RSS growth allowed between the two checkpoints, which see the same state (a freshly
# loaded default scene, the same sizes, settings and docks), measured after malloc_trim.
# On this 2-core machine (Mesa llvmpipe, textures in system memory) it was +1 to +27 MB
# in nine runs (median +13), while the RSS sampled every 50 actions wanders over about
# 35 MB with the scene and sizes of the moment, with no trend. What the soak repeats
# leaks far more than the bound if it leaks at all: it loads about 20 scenes (a default
# scene is about 24 MB of Python arrays; three leaked pass the bound) and changes the
# render or window size about 60 times (one set of render targets at the viewport's size
# in a 1200x800 window, about 600x450 at some 60 bytes a pixel, is about 16 MB).
RSS_GROWTH_MB = 60.0

KEYS = [
    (Qt.Key.Key_S, False), (Qt.Key.Key_R, False), (Qt.Key.Key_R, True),
    (Qt.Key.Key_E, False), (Qt.Key.Key_E, True),
    *((getattr(Qt.Key, f"Key_{d}"), False) for d in "0123456"),
    (Qt.Key.Key_Left, False), (Qt.Key.Key_Right, False), (Qt.Key.Key_Up, False),
    (Qt.Key.Key_Down, False), (Qt.Key.Key_Escape, False),
]
RENDER_SIZES = [None, (192, 144), (1, 1), (1, 2), (3, 1), (64, 48), (320, 240)]
ACTIONS = {  # kind: weight
    "key": 30, "click": 10, "drag": 10, "wheel": 8, "resize": 6, "tiny viewport": 2,
    "render size": 5, "toggle": 12, "scene": 4, "bad file": 4,
}


@pytest.fixture
def bad_files(tmp_path):
    not_toml = tmp_path / "not_toml.toml"
    not_toml.write_text("name = [unclosed\n")
    empty = tmp_path / "empty.ply"
    empty.write_bytes(b"")
    return {"not TOML": not_toml, "empty mesh": empty, "missing": tmp_path / "missing.obj"}


class Soak:
    """The actions, each counted by kind."""

    def __init__(self, qtbot, window, rng, bad_files):
        self.qtbot, self.window, self.rng = qtbot, window, rng
        self.bad_files = bad_files
        self.meshes = sorted(p for p in MESHES.iterdir() if p.suffix in (".ply", ".obj", ".stl"))
        self.counts: Counter[str] = Counter()

    @property
    def viewport(self):
        return self.window.viewport

    def point(self) -> QPoint:
        w, h = self.viewport.width(), self.viewport.height()
        return QPoint(int(self.rng.integers(0, max(1, w))), int(self.rng.integers(0, max(1, h))))

    def run(self, kind: str) -> None:
        getattr(self, "do_" + kind.replace(" ", "_"))()
        self.counts[kind] += 1

    def do_key(self) -> None:
        key, shift = KEYS[self.rng.integers(len(KEYS))]
        modifier = Qt.KeyboardModifier.ShiftModifier if shift else Qt.KeyboardModifier.NoModifier
        self.qtbot.keyClick(self.viewport, key, modifier)

    def do_click(self) -> None:
        self.qtbot.mouseClick(self.viewport, Qt.MouseButton.LeftButton, pos=self.point())

    def do_drag(self) -> None:
        buttons = [(Qt.MouseButton.LeftButton, Qt.KeyboardModifier.NoModifier),
                   (Qt.MouseButton.LeftButton, Qt.KeyboardModifier.ShiftModifier),
                   (Qt.MouseButton.RightButton, Qt.KeyboardModifier.NoModifier),
                   (Qt.MouseButton.MiddleButton, Qt.KeyboardModifier.NoModifier)]
        button, modifier = buttons[self.rng.integers(len(buttons))]
        pos = self.point()
        self.qtbot.mousePress(self.viewport, button, modifier, pos)
        for _ in range(int(self.rng.integers(2, 7))):
            pos += QPoint(*(int(v) for v in self.rng.integers(-40, 41, size=2)))
            self.qtbot.mouseMove(self.viewport, pos)
        self.qtbot.mouseRelease(self.viewport, button, modifier, pos)

    def do_wheel(self) -> None:
        pos = QPointF(self.point())
        steps = int(self.rng.choice([-3, -1, 1, 2]))
        event = QWheelEvent(pos, self.viewport.mapToGlobal(pos), QPoint(), QPoint(0, 120 * steps),
                            Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier,
                            Qt.ScrollPhase.NoScrollPhase, False)
        QApplication.sendEvent(self.viewport, event)

    def do_resize(self) -> None:
        if self.rng.random() < 0.25:
            self.window.resize(1, 1)  # as small as the docks let it be
        else:
            self.window.resize(int(self.rng.integers(200, 1500)), int(self.rng.integers(150, 950)))

    def do_tiny_viewport(self) -> None:
        """The viewport at 1x1 (or one pixel wide or high): it keeps a 160x120 minimum in
        the app, lowered here, with every dock and bar hidden so the window can shrink."""
        window, viewport = self.window, self.viewport
        shown = [d for d in window.docks if d.isVisible()]
        viewport.setMinimumSize(1, 1)
        for widget in (*shown, window.menuBar(), window.statusBar()):
            widget.hide()
        size = [(1, 1), (1, 90), (120, 1)][self.rng.integers(3)]
        window.layout().activate()  # the smaller minimum size, now rather than later
        window.resize(*size)
        self.qtbot.waitUntil(lambda: viewport.size().toTuple() == size)
        frame = wait_for_frame(self.qtbot, window)
        if viewport.render_size is None:
            assert frame.size == viewport.framebuffer_size == size
        self.do_click()
        self.do_drag()
        viewport.setMinimumSize(160, 120)
        for widget in (*shown, window.menuBar(), window.statusBar()):
            widget.show()
        window.resize(1200, 800)

    def do_render_size(self) -> None:
        self.window.set_render_size(RENDER_SIZES[self.rng.integers(len(RENDER_SIZES))])

    def do_toggle(self) -> None:
        window, rng = self.window, self.rng
        controls = window.controls
        choice = rng.integers(8)
        if choice < 4:
            (controls.ssao, controls.cosine, controls.interpolate, controls.interleave)[
                choice].click()
        elif choice == 4:
            box = controls.widget("hemisphere", "distribution")
            box.setCurrentIndex(int(rng.integers(box.count())))
        elif choice == 5:
            controls.widget("hemisphere", "seed").setValue(int(rng.integers(0, 1000)))
        elif choice == 6:
            controls.buffer.setCurrentIndex(int(rng.integers(controls.buffer.count())))
        else:
            dock = (window.hemisphere, window.gbuffers, window.inspector)[rng.integers(3)]
            dock.toggleViewAction().trigger()

    def load(self, path) -> None:
        window = self.window
        window.last_error = None
        window.load_scene(path)
        self.qtbot.waitUntil(lambda: not window.loader.busy, timeout=LOAD_TIMEOUT_MS)

    def do_scene(self) -> None:
        path = default_scene_path() if self.rng.random() < 0.4 else \
            self.meshes[self.rng.integers(len(self.meshes))]
        self.load(path)
        assert self.window.last_error is None, self.window.last_error
        assert self.window.state.scene_path == path

    def do_bad_file(self) -> None:
        window = self.window
        kind = list(self.bad_files)[self.rng.integers(len(self.bad_files))]
        scene = window.state.scene
        self.load(self.bad_files[kind])
        assert window.state.scene is scene, kind
        assert window.last_error is not None and "the current scene stays" in window.last_error
        window._error_box.close()
        self.counts[f"bad file: {kind}"] += 1


def checkpoint(qtbot, window, created):
    """The same state at both ends: a freshly loaded default scene at 1200x800, rendered at
    192x144, every dock but the shader log shown, the canonical settings; then the live GL
    objects by type and the resident memory."""
    window.viewport.setMinimumSize(160, 120)
    window.menuBar().show()
    window.statusBar().show()
    for dock in (window.controls, window.hemisphere, window.gbuffers, window.inspector):
        dock.show()
    window.resize(1200, 800)
    window.load_scene(default_scene_path())
    qtbot.waitUntil(lambda: not window.loader.busy, timeout=LOAD_TIMEOUT_MS)
    settings = replace(initial_settings(), enabled=True)
    window.state.update_settings(**{f.name: getattr(settings, f.name) for f in fields(settings)})
    window.state.select_pixel(None)
    for buffer in ("depth", "material", "final"):  # the presenter's two colour tables
        window.state.set_buffer(buffer)
        wait_for_frame(qtbot, window)
    # render targets are made when a buffer is first wanted and kept until a resize: a
    # resize first, so that both ends hold the targets of this state alone
    window.set_render_size((191, 144))
    wait_for_frame(qtbot, window)
    window.set_render_size((192, 144))
    wait_for_frame(qtbot, window)
    # the docks take the new frame after the paint (and the G-buffer dock after its refresh
    # delay): until then they hold the old one, and through it the old scene
    qtbot.wait(20 * REFRESH_DELAY_MS)
    gc.collect()
    by_type = Counter(type(o).__name__ for o in live(created))
    return by_type, trimmed_rss_mb()


def trimmed_rss_mb() -> float:
    """Resident memory once glibc has handed back what is free: freed blocks that its
    arenas keep (the loader thread has an arena of its own) would otherwise show as
    growth from whatever was freed last."""
    with contextlib.suppress(OSError, AttributeError):  # not glibc
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    return rss_mb()


def variant_objects_bound(pipeline) -> int:
    """How many more live objects the program cache may hold at the end than after the
    warm-up: a program and a vertex array per variant, at most ``capacity`` of each shader
    file compiled by variant (the SSAO pass by ray count, the final pass by light count)."""
    shaders = {p.shader for p in pipeline.passes.values()} | {"present.glsl"}
    return sum(2 * pipeline.programs.capacity for _ in shaders)


CHILD = "SSAO_INSPECTOR_SOAK_CHILD"


def test_the_window_survives_a_random_soak():
    """The soak, in a process of its own: its memory bound was measured in a fresh process,
    and a process that has run other window tests first holds a heap of theirs that the
    soak's frees and reuses move about by more than the bound (measured: +61 to +94 MB
    after a replay or a ray-file test, at this commit and at 47aaebe alike, against +39 MB
    alone), which no leak check should read as a leak."""
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider",
         f"{__file__}::test_soak_in_a_fresh_process"],
        capture_output=True, text=True, cwd=ROOT, timeout=600,
        env={**os.environ, CHILD: "1"})
    print(result.stdout[-4000:])
    assert result.returncode == 0, result.stdout[-6000:] + result.stderr[-2000:]
    assert "1 passed" in result.stdout


@pytest.mark.skipif(not os.environ.get(CHILD), reason="run by test_the_window_survives_a_"
                    "random_soak in a process of its own")
def test_soak_in_a_fresh_process(qtbot, make_window, created, bad_files, caplog):
    caplog.set_level(logging.WARNING)
    rng = np.random.default_rng(SEED)
    kinds, weights = list(ACTIONS), np.array(list(ACTIONS.values()), dtype=float)
    started = time.perf_counter()
    with qtbot.captureExceptions() as exceptions:
        window = make_window(render_size=None)
        soak = Soak(qtbot, window, rng, bad_files)
        # warm-up: every kind of action a few times (shader variants, allocator pools)
        for i in range(WARMUP_ACTIONS):
            soak.run(kinds[i % len(kinds)])
            qtbot.wait(5)
        wait_for_frame(qtbot, window)
        warm_objects, warm_rss = checkpoint(qtbot, window, created)
        soak_start = time.perf_counter()
        actions = 0
        rss_trace = []
        while actions < MAX_ACTIONS and time.perf_counter() - soak_start < SOAK_SECONDS:
            soak.run(kinds[rng.choice(len(kinds), p=weights / weights.sum())])
            actions += 1
            qtbot.wait(int(rng.integers(0, 15)))  # let some paints through, coalesce others
            if actions % 10 == 0:
                wait_for_frame(qtbot, window)
            if actions % 50 == 0:
                rss_trace.append(round(trimmed_rss_mb()))
        soak_seconds = time.perf_counter() - soak_start
        end_objects, end_rss = checkpoint(qtbot, window, created)
    pipeline = window.viewport.pipeline
    bound = variant_objects_bound(pipeline)

    print(f"\nsoak: {actions} random actions in {soak_seconds:.1f} s after "
          f"{WARMUP_ACTIONS} warm-up actions (seed {SEED}; "
          f"{time.perf_counter() - started:.1f} s in all)")
    print(f"  actions by kind (the warm-up's {WARMUP_ACTIONS} included):")
    for kind, count in sorted(soak.counts.items()):
        print(f"  {kind:22s} {count}")
    print(f"  paints                 {window.viewport.paint_count}")
    print(f"live GL objects after the warm-up: {sum(warm_objects.values())} {dict(warm_objects)}")
    print(f"live GL objects at the end:        {sum(end_objects.values())} {dict(end_objects)}")
    print(f"  (programs and vertex arrays may grow by at most {bound}: the variant caches)")
    print(f"GL objects made during the test: {len(created)}")
    print(f"RSS every 50 actions (MB): {rss_trace}")
    print(f"RSS after the warm-up {warm_rss:.1f} MB, at the end {end_rss:.1f} MB "
          f"(growth {end_rss - warm_rss:+.1f} MB, bound {RSS_GROWTH_MB:g} MB)")

    assert exceptions == [], "\n".join(
        "".join(traceback.format_exception(*e)) for e in exceptions)
    assert actions >= 100, "the soak ran too few actions to mean anything"
    assert all(soak.counts[kind] > 0 for kind in ACTIONS), soak.counts
    assert window.viewport.gl_errors == []
    assert gl_error(window) == "GL_NO_ERROR"
    assert window.viewport.failure is None and window.viewport.render_error is None
    errors = [r for r in caplog.records if r.levelno >= logging.ERROR]
    assert errors == [], [r.getMessage() for r in errors]
    # GL objects: textures, framebuffers and buffers exactly as many in the same state (a
    # resize or a scene swap that leaked its old ones would show here); programs and
    # vertex arrays within the variant caches' bound
    fixed = ("Texture", "Framebuffer", "Buffer")
    assert {k: end_objects[k] for k in fixed} == {k: warm_objects[k] for k in fixed}
    variable = ("Program", "VertexArray")
    growth = sum(end_objects[k] for k in variable) - sum(warm_objects[k] for k in variable)
    assert growth <= bound, (warm_objects, end_objects)
    assert sum(end_objects.values()) - sum(warm_objects.values()) <= bound
    assert len(created) > 100  # the recorder saw the pipeline's objects being made
    assert end_rss - warm_rss < RSS_GROWTH_MB
