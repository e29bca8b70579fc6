"""What a frame costs the window besides its passes: one window composite per frame (a
second one, on llvmpipe, costs as much as the g-buffer pass), frame counters repainted a
few times a second, a first window that fits the screen."""

import re

import pytest
from PySide6.QtCore import QEvent, QObject

from inspector.app.status import StatusText
from inspector.app.window import STATUS_INTERVAL_MS, WINDOW_SIZE, initial_window_size

from .gui_fixtures import wait_for_frame

pytestmark = pytest.mark.gui


class _Counter(QObject):
    """Counts the events of the given types that reach one object."""

    def __init__(self, target, types):
        super().__init__()
        self.target, self.types, self.count = target, types, 0

    def eventFilter(self, obj, event):  # noqa: N802 (Qt's name)
        if obj is self.target and event.type() in self.types:
            self.count += 1
        return False


def _frames(qtbot, window, change, count):
    """``count`` frames, each after ``change()``, as a key repeat or a drag makes them."""
    for i in range(count):
        change(i)
        wait_for_frame(qtbot, window)


@pytest.mark.parametrize("what", ["radius", "orbit", "hover"])
def test_a_frame_is_one_window_composite(qtbot, make_window, gui, what):
    """A radius step changes the radius box and the parameters in the status bar, an orbit
    the camera, a mouse move the value under the cursor: each frame still makes exactly one
    update request of the window (each is one composite of the whole window), apart from
    the frame counters' own, at most four a second."""
    window = make_window()
    state = window.state
    state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    window._on_hovered((20, 30))  # the texts have been shown once: they have their room
    qtbot.wait(STATUS_INTERVAL_MS + 50)  # the counters of the frames so far are shown
    updates = _Counter(window, (QEvent.Type.UpdateRequest,))
    layouts = _Counter(window.statusBar(), (QEvent.Type.LayoutRequest,))
    gui.installEventFilter(updates)
    gui.installEventFilter(layouts)
    counters = []
    window.status_timer.timeout.connect(lambda: counters.append(1))
    if what == "radius":
        def change(i):
            state.step_radius(1 if i % 2 else -1)
    elif what == "orbit":
        def change(i):
            state.set_camera(state.camera.orbit(1.0, 0.0))
    else:
        def change(i):
            # the value under the cursor changes with the pixel; a camera change makes the
            # frame (the status text is set before it is painted)
            window._on_hovered((20 + 7 * i, 30 + 3 * i))
            state.set_camera(state.camera.orbit(0.5, 0.0))
    frames = 8
    try:
        _frames(qtbot, window, change, frames)
    finally:
        gui.removeEventFilter(updates)
        gui.removeEventFilter(layouts)
    # (a text that needs more room than it has had asks for a layout once, and the status
    # bar repaints: one more). A busy machine may split a frame's paint over two turns of
    # the event loop now and then (the full suite under two busy loops: 1 extra in 8, twice
    # in three runs); two such at most, far below the 8 more of a second composite a frame
    slack = 2
    assert updates.count <= frames + len(counters) + layouts.count + slack, \
        (updates.count, len(counters), layouts.count)
    assert updates.count >= frames  # the counter really saw the frames' updates
    # the changing texts do not ask the status bar for a new layout with each frame
    assert layouts.count <= 1


def test_frame_counters_are_repainted_a_few_times_a_second(qtbot, make_window):
    window = make_window()
    state = window.state
    state.update_settings(enabled=True)
    wait_for_frame(qtbot, window)
    qtbot.wait(STATUS_INTERVAL_MS + 50)
    texts = []
    original = window.fps_label.setText
    window.fps_label.setText = lambda text: (texts.append(text), original(text))
    frames = 12
    for _ in range(frames):
        state.set_camera(state.camera.orbit(1.0, 0.0))
        wait_for_frame(qtbot, window)
    qtbot.wait(STATUS_INTERVAL_MS + 100)  # the last burst's counters arrive
    assert 1 <= len(texts) < frames
    last = texts[-1]
    match = re.fullmatch(r"(?:(\d+\.\d) fps|idle \(up to \d+\.\d fps\)) · paintGL "
                         r"(\d+\.\d) ms", last)
    assert match, last
    if match.group(1):
        assert 0.1 < float(match.group(1)) < 1000.0
    assert float(match.group(2)) > 0.0
    frame = window.viewport.frame
    assert re.match(rf"frame {frame.version}, hemisphere rays: ran gbuffer ",
                    window.passes_label.text()), window.passes_label.text()
    # the passes shown are those of the latest frame that ran any
    assert all(f"{t.name} " in window.passes_label.text() for t in frame.report.ran)


def test_a_status_field_keeps_its_room_and_elides_what_does_not_fit(qtbot, gui):
    text = StatusText()
    qtbot.addWidget(text)
    text.setText("short")
    room = text.sizeHint()
    text.setText("a much longer line of status text than the first one, and longer still")
    assert text.sizeHint() == room  # the text never asks for room: the bar shares it out
    text.resize(120, room.height())
    assert text.elided
    assert text.toolTip() == text.text()  # the whole text, where it is cut
    text.setText("tiny")
    assert not text.elided


@pytest.mark.parametrize(("screen", "expected"), [
    ((1366, 768), (1229, 691)),  # a laptop: 90 % of its screen
    ((2560, 1440), WINDOW_SIZE),  # a large screen: the full layout's size
    ((1920, 1080), (1600, 972)),
])
def test_the_first_window_fits_the_screen(screen, expected):
    assert initial_window_size(screen) == expected


def test_gbuffer_dock_has_the_gbuffers_drawn_only_when_it_pictures(qtbot, make_window):
    """With SSAO off, frames of a drag draw only the final image (the forward pass), even
    with the G-buffers dock open; once the frames stop, the dock has one frame draw the
    g-buffers, pictures it, and the next drag is forward again."""
    window = make_window()
    state, viewport, dock = window.state, window.viewport, window.gbuffers
    assert dock.isVisible() and not state.settings.enabled
    qtbot.waitUntil(lambda: dock.pictured_version == viewport.frame.version)
    runs = []
    window.feed.frame_changed.connect(lambda f: runs.append([t.name for t in f.report.ran]))
    for _ in range(5):  # a burst, faster than the dock's refresh delay
        state.set_camera(state.camera.orbit(2.0, 0.0))
        wait_for_frame(qtbot, window)
    drag = [r for r in runs if r]
    assert drag and all(r == ["forward"] for r in drag), runs
    # at rest: one frame draws the g-buffers (the final pass too, as the forward pass
    # wrote its texture), and the dock pictures that frame
    qtbot.waitUntil(lambda: dock.pictured_version == viewport.frame.version, timeout=10000)
    assert ["gbuffer", "final"] in runs[len(drag):]
    frame = viewport.frame
    assert {"diffuse", "position", "normal", "depth", "material"} <= frame.available
    assert not dock.asking and window.feed.wanted("gbuffers") == frozenset()
    runs.clear()
    state.set_camera(state.camera.orbit(2.0, 0.0))
    wait_for_frame(qtbot, window)
    assert [r for r in runs if r] == [["forward"]]
