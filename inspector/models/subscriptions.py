"""How a view listens to the models: every connection it makes is kept, so that closing
the view for good disconnects them all and leaves no model signal calling into it."""

from __future__ import annotations


class Subscriptions:
    """The model signals a view listens to; ``disconnect_all`` when it is closed for good."""

    def __init__(self):
        self._connections: list[tuple[object, object]] = []

    def connect(self, signal, slot) -> None:
        signal.connect(slot)
        self._connections.append((signal, slot))

    def disconnect_all(self) -> None:
        for signal, slot in self._connections:
            signal.disconnect(slot)
        self._connections.clear()
