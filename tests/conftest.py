"""Shared fixtures. Exactly one place makes the headless GL context (one per process:
a second standalone context would become current and silently take the first one's
draws), and every test that uses it fails on a GL error before or after."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
MESHES = ROOT / "scenes" / "meshes"
# the window tests' fixtures (Xvfb, a temporary QSettings file)
pytest_plugins = ["tests.gui_fixtures"]


@pytest.fixture(scope="session")
def _gl_context():
    from gl.context import GLUnavailableError, create_headless_context

    try:
        ctx = create_headless_context()
    except GLUnavailableError as exc:
        pytest.fail(str(exc))
    yield ctx
    ctx.release()


@pytest.fixture
def ctx(_gl_context):
    """The session's EGL context, made current for this test, with no GL error around it."""
    with _gl_context:
        assert _gl_context.error == "GL_NO_ERROR"
        yield _gl_context
        assert _gl_context.error == "GL_NO_ERROR"


@pytest.fixture(scope="session")
def default_scene():
    from gl.scene.loading import load_scene

    return load_scene()


@pytest.fixture
def make_pipeline(ctx):
    """Build pipelines that are released after the test."""
    from gl.pipeline import Pipeline

    made = []

    def make(scene, settings=None, size=(160, 120)):
        pipeline = Pipeline(ctx, scene, settings, size)
        made.append(pipeline)
        return pipeline

    yield make
    for pipeline in made:
        pipeline.release()


def render_buffers(pipeline, names=("position", "normal", "visibility")):
    pipeline.render(tuple(n for n in names if n != "material") or ("final",), force=True)
    return {n: pipeline.read(n) for n in names}


def agreement(a: np.ndarray, b: np.ndarray, tol: float = 1e-3) -> float:
    return float(np.mean(np.abs(a - b) <= tol))


CREATORS = ("texture", "depth_texture", "depth_renderbuffer", "framebuffer", "buffer", "program",
            "vertex_array")


@pytest.fixture
def created(monkeypatch):
    """Every moderngl object made through any context while the test runs (the creators
    are wrapped at class level, so this also sees the window's context)."""
    import moderngl

    made = []
    for name in CREATORS:
        original = getattr(moderngl.Context, name)

        def record(self, *args, _original=original, **kwargs):
            obj = _original(self, *args, **kwargs)
            made.append(obj)
            return obj

        monkeypatch.setattr(moderngl.Context, name, record)
    return made


def live(objects):
    """The ones not released yet."""
    return [o for o in objects if type(o.mglo).__name__ != "InvalidObject"]


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 1e6


@pytest.fixture
def user_shaders():
    """Register users' shaders (gl/user/technique.py) for a test: ``register(path)`` gives
    the technique; all are unregistered after the test. A window test asks for it before
    make_window, so that its windows (and their timers) are gone first."""
    from gl.techniques import BUILT_IN, TECHNIQUES, unregister
    from gl.user.shader import read_user_shader
    from gl.user.technique import register_user_shader

    made = []

    def register(path):
        spec = register_user_shader(read_user_shader(path))
        made.append(spec.name)
        return spec

    yield register
    for name in made:
        unregister(name)
    assert set(TECHNIQUES) == BUILT_IN
