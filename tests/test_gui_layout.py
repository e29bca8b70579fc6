"""The layout on a laptop's screen: text never resizes a dock, a technique switch with
references computed leaves every size as it was, and a window shrunk to its minimum and
grown back gets its docks, its thumbnails and its viewport back, with every button usable
on the way."""

import pytest
from PySide6.QtCore import Qt
from PySide6.QtWidgets import QAbstractButton

from gl.techniques import TECHNIQUES

from .gui_fixtures import wait_for_frame
from .test_gui_accuracy import compute

pytestmark = pytest.mark.gui

LAPTOP = (1229, 691)  # the first window on a 1366x768 screen (90 % of it)
MIN_THUMBNAIL = 40  # px: the G-buffer views' height at the window's minimum


def thumbnail_sizes(window) -> dict[str, tuple[int, int]]:
    """Each G-buffer view's picture on screen: the frame's aspect fitted into its box."""
    width, height = window.viewport.frame.size
    sizes = {}
    for name, view in window.gbuffers.views.items():
        box = view.sceneBoundingRect()
        fit = min(box.width() / width, box.height() / height)
        sizes[name] = (round(width * fit), round(height * fit))
    return sizes


def layout(window) -> dict:
    return {"viewport": (window.viewport.width(), window.viewport.height()),
            "window": (window.width(), window.height()),
            "docks": {d.objectName(): (d.width(), d.height()) for d in window.docks
                      if d.isVisible()},
            "thumbnails": thumbnail_sizes(window),
            "plot": (window.accuracy.plot.graphics.width(),
                     window.accuracy.plot.graphics.height())}


def settle(qtbot, window):
    wait_for_frame(qtbot, window)
    qtbot.waitUntil(window.settled, timeout=30000)
    qtbot.wait(100)


def usable_buttons(window) -> list[str]:
    """The shown buttons that are smaller than their text needs."""
    small = []
    for button in window.findChildren(QAbstractButton):
        if button.isVisibleTo(window) and button.isVisible():
            hint = button.minimumSizeHint()
            if button.width() < hint.width() or button.height() < hint.height():
                small.append(f"{button.text() or button.objectName()} {button.size().toTuple()}"
                             f" < {hint.toTuple()}")
    return small


def test_a_laptop_window_survives_references_a_technique_switch_and_a_resize(qtbot,
                                                                            make_window):
    window = make_window(render_size=None)
    window.resize(*LAPTOP)
    window.dock_sizes.forget()
    window.resizeDocks([window.gbuffers], [int(0.36 * LAPTOP[1])], Qt.Orientation.Vertical)
    window.state.update_settings(enabled=True, ray_count=8)
    window.accuracy.show()
    window.accuracy.raise_()
    settle(qtbot, window)
    before = layout(window)
    print(before)
    assert min(h for _, h in before["thumbnails"].values()) >= 50
    assert before["plot"][1] >= 250, "the plot is readable without scrolling"
    assert usable_buttons(window) == []
    compute(qtbot, window, converged_rays=64, truth_rays=8)
    settle(qtbot, window)
    assert layout(window) == before  # the references' texts changed no size
    for name in (*TECHNIQUES, "hemisphere"):
        window.state.update_settings(technique=name)
        settle(qtbot, window)
        # the "stale" text (the references are the hemisphere's) resized nothing
        assert layout(window) == before, name
    model = window.accuracy_model
    assert model.current_references() is model.references  # the size never changed
    window.resize(window.minimumSizeHint())
    settle(qtbot, window)
    small = layout(window)
    print(small)
    assert min(h for _, h in small["thumbnails"].values()) >= MIN_THUMBNAIL
    assert small["viewport"][0] >= 320 and small["viewport"][1] >= 240
    for page in range(window.accuracy.tabs.count()):  # the dock's every page
        window.accuracy.tabs.setCurrentIndex(page)
        qtbot.wait(50)
        assert usable_buttons(window) == [], window.accuracy.tabs.tabText(page)
    window.accuracy.tabs.setCurrentIndex(0)
    window.hemisphere.raise_()  # the other tab of the right column, in front while small
    settle(qtbot, window)
    window.resize(*LAPTOP)
    settle(qtbot, window)
    tabbed = layout(window)
    assert tabbed["viewport"] == before["viewport"]
    assert tabbed["docks"]["hemisphere_dock"] == before["docks"]["accuracy_dock"]
    window.accuracy.raise_()
    window.resize(window.minimumSizeHint())
    settle(qtbot, window)
    window.resize(*LAPTOP)
    settle(qtbot, window)
    after = layout(window)
    print(after)
    for key in ("viewport", "window", "docks", "thumbnails", "plot"):
        assert after[key] == before[key], key


@pytest.mark.parametrize("technique", ["hemisphere", "gtao"])
def test_the_sample_table_shows_rows_at_a_laptops_size(qtbot, make_window, technique):
    """At 1229x691 the pixel inspector shows at least 5 sample rows (hemisphere rays) or 3
    under GTAO's slice lines (they were 6 and 2)."""
    window = make_window(render_size=(192, 144))
    window.resize(*LAPTOP)
    window.state.update_settings(enabled=True, technique=technique)
    wait_for_frame(qtbot, window)
    window.state.select_pixel((96, 80))
    qtbot.waitUntil(lambda: window.inspector.model.rowCount() > 0, timeout=20000)
    settle(qtbot, window)
    table = window.inspector.table
    rows = table.viewport().height() / table.verticalHeader().defaultSectionSize()
    assert rows >= (5 if technique == "hemisphere" else 3), rows
    assert window.inspector.details.isVisible() == (technique == "gtao")
