"""Sample by sample, in a shader the project cannot see into: each ray's verdict obtained by
running the user's shader at one pixel with that one ray (NumRays = 1, the ray in slot 0,
a scissor of one pixel), set beside the assignment's reference's verdicts for the same rays
with the reference's frame about the normal turned (and mirrored) to the turn that agrees
best: a correct shader may build its frame differently, which changes where each ray
lands, so only what disagrees under the best turn is called a mistake."""

from __future__ import annotations

import numpy as np

from .passes import UserPass
from .reference import TurnMatch, best_turn


def ray_verdicts(pipeline, pixel: tuple[int, int]) -> np.ndarray:
    """The user's shader's value at ``pixel`` (column, row from the top-left) with each ray
    of the last frame alone: (N,) in [0, 1], 1 = open. The pixel's own value is drawn
    back afterwards. RuntimeError when the last frame did not run the user's pass."""
    frame = pipeline.last_frame
    user = pipeline.ambient_pass
    if frame is None or not isinstance(user, UserPass) or user.framebuffer is None:
        raise RuntimeError("the last frame did not run a user's shader")
    w, h = frame.size
    col, row = pixel
    if not (0 <= col < w and 0 <= row < h):
        raise ValueError(f"pixel {pixel} is outside the {w}x{h} frame")
    rays = np.asarray(frame.pattern["rays"], dtype=np.float32)
    target = user.framebuffer
    window_y = h - 1 - row
    user.bind_inputs(pipeline.textures, set(pipeline.textures))
    uniforms = user.uniforms(frame)
    count_name = "NumRays" if "NumRays" in uniforms else "RayCount"
    ray_name = "SampleRays" if "SampleRays" in uniforms else "Rays"
    out = np.empty(len(rays), dtype=np.float32)
    target.scissor = (col, window_y, 1, 1)
    try:
        for i, ray in enumerate(rays):
            user.set_uniforms({**uniforms, count_name: 1, ray_name: ray[None, :]})
            user.draw()
            out[i] = np.frombuffer(target.read(viewport=(col, window_y, 1, 1), components=1,
                                               dtype="f4"), dtype=np.float32)[0]
        user.set_uniforms(uniforms)  # the pixel's own value, with every ray, back
        user.draw()
    finally:
        target.scissor = None
    return out


__all__ = ["TurnMatch", "best_turn", "ray_verdicts"]
