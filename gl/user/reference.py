"""The assignment's algorithm in numpy at one pixel, for any turn of the frame about the
normal: the ray in the normal's frame, the sample ``p + radius d`` projected with the
projection matrix, the stored eye-space z read at the texel it lands in (nearest), blocked
where a stored surface is in front of the sample, a sample on the background open, each
weighted by ``dot(d, n)``. The probes (probes.py) and the pixel inspector's comparison of a
user's shader ray by ray (``best_turn``) set the user's values beside it. No GL here."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..capture import Capture

TURNS = np.radians(np.arange(0.0, 360.0, 5.0))


def frame_about(n: np.ndarray, turn: float = 0.0, mirror: bool = False):
    """An orthonormal (t, b) about unit ``n``, turned by ``turn`` radians (b mirrored)."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t0 = helper - n * (helper @ n)
    t0 /= np.linalg.norm(t0)
    b0 = np.cross(n, t0)
    t = math.cos(turn) * t0 + math.sin(turn) * b0
    b = np.cross(n, t)
    return t, (-b if mirror else b)


def reference_samples(capture: Capture, pixel, rays, radius, turn=0.0, mirror=False):
    """Per ray at ``pixel`` (column, row from the top-left): (open, weight, texel), the
    assignment's rules in numpy."""
    w, h = capture.size
    c, r = pixel
    p = capture.position[r, c].astype(np.float64)
    n = capture.normal[r, c].astype(np.float64)
    n = n / np.linalg.norm(n)
    t, b = frame_about(n, turn, mirror)
    rays = np.asarray(rays, dtype=np.float64)
    d = rays[:, :1] * t + rays[:, 1:2] * b + rays[:, 2:3] * n
    s = p + radius * d
    clip = np.concatenate([s, np.ones((len(s), 1))], axis=1) @ capture.projection.T
    ndc = clip[:, :2] / clip[:, 3:4]
    texel = np.floor((ndc * 0.5 + 0.5) * np.array([w, h])).astype(int)
    tx = np.clip(texel[:, 0], 0, w - 1)  # a rectangle texture clamps to its edge
    ty = np.clip(texel[:, 1], 0, h - 1)
    stored = capture.position[h - 1 - ty, tx, 2].astype(np.float64)
    blocked = (stored != 0.0) & (stored > s[:, 2])
    weight = np.maximum(d @ n, 0.0)
    return ~blocked, weight, np.stack([tx, h - 1 - ty], axis=1)


def reference_value(capture, pixel, rays, radius, turn=0.0, mirror=False,
                    cosine=True) -> float:
    open_, weight, _ = reference_samples(capture, pixel, rays, radius, turn, mirror)
    if not cosine:
        weight = np.ones_like(weight)
    total = weight.sum()
    return float((weight * open_).sum() / total) if total > 0 else 1.0


def every_turn(capture, pixel, rays, radius, cosine=True) -> np.ndarray:
    """The reference's value at ``pixel`` for every turn of the frame (TURNS) and then for
    every turn of its mirror: reference_value for each, at once."""
    w, h = capture.size
    c, r = pixel
    p = capture.position[r, c].astype(np.float64)
    n = capture.normal[r, c].astype(np.float64)
    n = n / np.linalg.norm(n)
    t0, b0 = frame_about(n)
    cos, sin = np.cos(TURNS)[:, None], np.sin(TURNS)[:, None]
    t = cos * t0 + sin * b0  # (T, 3)
    b = cos * b0 - sin * t0  # cross(n, t)
    rays = np.asarray(rays, dtype=np.float64)
    values = []
    for sign in (1.0, -1.0):
        d = (rays[None, :, :1] * t[:, None] + sign * rays[None, :, 1:2] * b[:, None]
             + rays[None, :, 2:3] * n)  # (T, N, 3)
        s = p + radius * d
        clip = s @ capture.projection[:3, :3].T + capture.projection[:3, 3]
        wclip = s @ capture.projection[3, :3] + capture.projection[3, 3]
        ndc = clip[..., :2] / wclip[..., None]
        texel = np.floor((ndc * 0.5 + 0.5) * np.array([w, h])).astype(int)
        tx = np.clip(texel[..., 0], 0, w - 1)
        ty = np.clip(texel[..., 1], 0, h - 1)
        stored = capture.position[h - 1 - ty, tx, 2].astype(np.float64)
        open_ = ~((stored != 0.0) & (stored > s[..., 2]))
        weight = np.maximum(d @ n, 0.0) if cosine else np.ones(d.shape[:2])
        total = weight.sum(axis=1)
        values.append(np.where(total > 0, (weight * open_).sum(axis=1)
                               / np.where(total > 0, total, 1.0), 1.0))
    return np.concatenate(values)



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
    with ``yours`` (the user's, gl/user/inspect.py: ray_verdicts); ties go to the
    smallest turn."""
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


__all__ = ["TURNS", "TurnMatch", "best_turn", "every_turn", "frame_about",
           "reference_samples", "reference_value"]
