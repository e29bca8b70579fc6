"""A headless OpenGL 3.3+ context through EGL (Mesa's llvmpipe without a GPU)."""

from __future__ import annotations

import moderngl

REQUIRED_GL = 330
INSTALL_HINT = (
    "install Mesa's EGL and GL drivers (Debian: apt-get install libegl1 libegl-mesa0 "
    "libgl1-mesa-dri libgl1)"
)


class GLUnavailableError(RuntimeError):
    """No OpenGL 3.3 context could be made; the message says what to install."""


def create_headless_context() -> moderngl.Context:
    try:
        return moderngl.create_standalone_context(backend="egl", require=REQUIRED_GL)
    except Exception as exc:  # glcontext raises bare Exceptions for a missing library
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise GLUnavailableError(
            f"no OpenGL 3.3 context could be created through EGL ({reason}); {INSTALL_HINT}"
        ) from None


def describe(ctx: moderngl.Context) -> dict[str, str]:
    return {
        "renderer": ctx.info.get("GL_RENDERER", "?"),
        "version": ctx.info.get("GL_VERSION", "?"),
        "vendor": ctx.info.get("GL_VENDOR", "?"),
    }
