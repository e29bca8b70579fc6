"""A thousand renders in one process: no GL object outlives its pipeline, the number of
live objects stays flat, and memory does not grow."""


import numpy as np
import pytest

from gl.pipeline import Pipeline
from gl.scene.loading import load_scene
from gl.techniques import changed, make_settings

from .conftest import live, rss_mb

pytestmark = pytest.mark.gl


def test_a_thousand_renders_leak_nothing(ctx, created):
    scenes = [load_scene(), load_scene(load_scene().path.parent / "outlined.toml")]
    rng = np.random.default_rng(0)
    live_counts, memory = [], []
    renders = 0
    for cycle in range(5):
        pipeline = Pipeline(ctx, scenes[cycle % 2], make_settings(ray_count=8), (160, 120))
        for i in range(200):
            s = pipeline.settings
            pipeline.settings = changed(
                s, radius=float(rng.uniform(0.02, 0.3)), enabled=bool(rng.random() > 0.2),
                interpolate=bool(rng.random() > 0.5), silhouette=bool(rng.random() > 0.5),
                ray_count=int(rng.integers(1, 33)))
            if i % 10 == 0:
                pipeline.camera = pipeline.camera.orbit(float(rng.uniform(-20, 20)), 2.0)
            if i % 40 == 0:
                pipeline.resize((int(rng.integers(1, 320)), int(rng.integers(1, 240))))
            if i % 67 == 0:
                pipeline.scene = scenes[(cycle + i) % 2]
            pipeline.render(("final", "visibility") if i % 3 else ("normal",))
            pipeline.read("final" if i % 3 else "normal")
            renders += 1
        live_counts.append(len(live(created)))
        pipeline.release()
        assert live(created) == [], "GL objects outlived their pipeline"
        memory.append(rss_mb())
        assert ctx.error == "GL_NO_ERROR"
    assert renders == 1000
    assert len(created) > 100  # the recorder really saw the pipeline's objects
    # bounded by the pipeline's structure: g-buffer 11 (program, vertex and index buffers,
    # vertex array, framebuffer, 6 targets), SSAO 18 (at most 8 program variants with
    # their vertex arrays, framebuffer, target), blur 4, silhouette 4, final 18 (at most 8
    # variants: light count 1 or 2 here, times SSAO on/off, times silhouette), forward 8
    # (vertex and index buffers, a program and vertex array per light count, framebuffer,
    # depth buffer; its target is the final pass's) = 63. Measured: 50 to 52.
    assert max(live_counts) <= 63, live_counts
    # after the first cycle (shader compilation, allocator warm-up) memory stays flat
    print(f"renders {renders}, live GL objects per cycle {live_counts}, RSS MB {memory}")
    assert memory[-1] - memory[1] < 25, memory
