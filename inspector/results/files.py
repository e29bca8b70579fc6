"""Writing a result file so that a failure never leaves half a file, and never harms the
file that was there: every output (render's pictures and arrays, the bench's JSON, CSV and
plot, the window's saved images and pixel exports) goes through ``write_atomic``."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path

from PIL import Image


def write_atomic(path: Path | str, write: Callable[[str], None]) -> Path:
    """Call ``write(tmp)`` to write a temporary file in ``path``'s folder, then rename it
    over ``path`` (atomic on one file system). On any failure the temporary file is removed
    and whatever was at ``path`` stays. Returns ``path``."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; a result file is the user's
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path: Path | str, text: str) -> Path:
    return write_atomic(path, lambda tmp: Path(tmp).write_text(text, encoding="utf-8"))


def write_png(path: Path | str, rgb) -> Path:
    """An (H, W, 3) uint8 array as a PNG file."""
    image = Image.fromarray(rgb)
    return write_atomic(path, lambda tmp: image.save(tmp, format="PNG"))
