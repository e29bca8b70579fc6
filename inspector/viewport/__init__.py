"""The viewport: the QOpenGLWidget that hosts the engine's pipeline (widget.py), its marker
overlay (overlay.py) and the mouse's camera navigation (navigation.py)."""

from .widget import IDLE_BUILD_MS, Viewport

__all__ = ["IDLE_BUILD_MS", "Viewport"]
