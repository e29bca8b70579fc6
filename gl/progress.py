"""Progress and cancellation for the long computations (the references, the bench).

They run on the command line (with a tqdm bar) and in a worker thread of the inspector
(with a progress bar and a Cancel button), so they take two plain arguments and know
nothing of either:

- ``progress(done, total)``: called from the computing thread after each batch, ``done``
  and ``total`` in the function's own unit (pixels for the references). A GUI must hand
  it to its own thread (a queued signal), not touch widgets from it.
- ``cancel``: a ``threading.Event`` (or anything with ``is_set()``), or a callable that
  returns True once the work should stop. It is looked at between batches, so a cancel
  takes effect within one batch (well under a second at the default batch sizes), and
  the function raises ``CancelledError``, leaving nothing half-written behind.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol, Union


class CancelledError(Exception):
    """The computation was cancelled through its ``cancel`` flag."""


class _Flag(Protocol):
    def is_set(self) -> bool: ...


Progress = Callable[[int, int], None]
Cancel = Union[_Flag, Callable[[], bool]]  # noqa: UP007 (a runtime alias on Python 3.10)


def is_cancelled(cancel: Cancel | None) -> bool:
    if cancel is None:
        return False
    is_set = getattr(cancel, "is_set", None)
    return bool(is_set() if is_set is not None else cancel())


def check_cancel(cancel: Cancel | None) -> None:
    """Raise CancelledError if the flag is set."""
    if is_cancelled(cancel):
        raise CancelledError("cancelled")
