"""The accuracy model and its dock in the main window: where the error maps, the
pixel's reference values and the dock's controls meet the window's other parts.

``install_accuracy(window)`` is all the main window calls; the window stays the place
that wires parts together, without knowing how the accuracy model works.
"""

from __future__ import annotations

from PySide6.QtCore import Qt

from .accuracy import AccuracyModel
from .docks.accuracy import AccuracyDock


def error_map_note(model: AccuracyModel) -> str:
    """Why there are no error maps, in a word or two (the G-buffer views' titles)."""
    if model.references is None:
        return "computing…" if model.busy else "no references"
    if model.stale_reason is not None:
        return "stale"
    if model.current is None:
        return "SSAO off"
    return ""


def install_accuracy(window) -> tuple[AccuracyModel, AccuracyDock]:
    """Make the model and the "Accuracy vs cost" dock (tabbed with the ray hemisphere,
    which stays in front) and connect them to the G-buffers dock and the pixel probe."""
    model = AccuracyModel(window.state, window.viewport, window)
    dock = AccuracyDock(model, window)
    window.addDockWidget(Qt.DockWidgetArea.RightDockWidgetArea, dock)
    window.tabifyDockWidget(window.hemisphere, dock)
    window.hemisphere.raise_()

    def show_maps() -> None:
        references = model.references
        window.gbuffers.set_error_maps(model.error_maps,
                                       None if references is None else references.mask,
                                       error_map_note(model))

    model.changed.connect(show_maps)
    dock.error_limit_changed.connect(window.gbuffers.set_error_limit)
    window.probe.reference_lookup = model.pixel_references
    model.references_changed.connect(window.probe.refresh)
    show_maps()
    return model, dock
