"""Sample by sample, in a shader the project cannot see into: each ray's verdict obtained by
running the user's shader at one pixel with that one ray (NumRays = 1, the ray in slot 0,
a scissor of one pixel), set beside the assignment's reference's verdicts for the same rays
with the reference's frame about the normal turned (and mirrored) to the turn that agrees
best: a correct shader may build its frame differently, which changes where each ray
lands, so only what disagrees under the best turn is called a mistake."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..capture import Capture
from .passes import UserPass
from .probes import TURNS, reference_samples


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


@dataclass(frozen=True)
class TurnMatch:
    """The reference's frame turned to agree best with the user's verdicts."""

    turn_degrees: float
    mirrored: bool
    reference_open: np.ndarray  # (N,) bool, under that turn
    yours_open: np.ndarray  # (N,) bool: the user's verdicts, above one half
    texel: np.ndarray  # (N, 2) where each of the reference's samples landed (column, row)

    @property
    def disagree(self) -> np.ndarray:
        return np.nonzero(self.reference_open != self.yours_open)[0]

    def text(self) -> str:
        n = len(self.yours_open)
        turn = f"turned {self.turn_degrees:g}°" + (", mirrored" if self.mirrored else "")
        bad = self.disagree
        where = "" if not len(bad) else ": rays " + ", ".join(map(str, bad[:20])) + \
            (" …" if len(bad) > 20 else "")
        return (f"{len(bad)} of {n} rays disagree with the assignment's reference at its "
                f"best turn of the frame about the normal ({turn}){where}")


def best_turn(position, normal, projection, pixel, rays, radius, yours) -> TurnMatch:
    """The turn (and mirror) of the reference's frame whose per-ray verdicts agree most
    with ``yours`` (the user's, from ray_verdicts); ties go to the smallest turn."""
    capture = Capture(np.asarray(position, np.float32), np.asarray(normal, np.float32),
                      np.asarray(projection, np.float64))
    yours_open = np.asarray(yours) > 0.5
    best = None
    for mirrored in (False, True):
        for turn in TURNS:
            open_, _, texel = reference_samples(capture, pixel, rays, radius, turn, mirrored)
            score = int(np.count_nonzero(open_ == yours_open))
            if best is None or score > best[0]:
                best = (score, turn, mirrored, open_, texel)
    _, turn, mirrored, open_, texel = best
    return TurnMatch(round(math.degrees(turn), 6), mirrored, open_, yours_open, texel)


__all__ = ["TurnMatch", "best_turn", "ray_verdicts"]
