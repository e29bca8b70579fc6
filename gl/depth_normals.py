"""Normals rebuilt from a depth buffer, as most engines' SSAO passes rebuild them when the
frame has no normal buffer (three.js' SSAOPass before its normal pass, Godot's and many a
tutorial's): eye-space points of neighbouring pixels crossed.

- ``three_tap``: the pixel, its right and its upper neighbour: n = (P_right - P) x
  (P_up - P). Cheap; at a depth edge the neighbour on the other surface bends it.
- ``best_of_neighbours``: on each axis the neighbour (left or right, up or down) whose
  depth is closer to the pixel's, so that a pixel on an edge takes the side of its own
  surface (Turanszki 2018, "Improved normal reconstruction from depth").

Each normal faces the camera (its dot with the view vector is positive); a pixel with no
covered neighbour on an axis has none (zero)."""

from __future__ import annotations

import numpy as np

RECONSTRUCTIONS = ("three_tap", "best_of_neighbours")


def _shifted(a: np.ndarray, dr: int, dc: int, fill) -> np.ndarray:
    """a[r + dr, c + dc] at (r, c), ``fill`` outside."""
    out = np.full_like(a, fill)
    h, w = a.shape[:2]
    rs, rd = slice(max(dr, 0), h + min(dr, 0)), slice(max(-dr, 0), h + min(-dr, 0))
    cs, cd = slice(max(dc, 0), w + min(dc, 0)), slice(max(-dc, 0), w + min(-dc, 0))
    out[rd, cd] = a[rs, cs]
    return out


def _axis(p: np.ndarray, covered: np.ndarray, forward: tuple[int, int],
          best: bool) -> tuple[np.ndarray, np.ndarray]:
    """The difference along one image axis (towards ``forward``: (0, 1) right, (-1, 0)
    up) and where it exists."""
    ahead = _shifted(p, *forward, 0.0)
    ahead_ok = _shifted(covered, *forward, False) & covered
    behind = _shifted(p, -forward[0], -forward[1], 0.0)
    behind_ok = _shifted(covered, -forward[0], -forward[1], False) & covered
    d_ahead, d_behind = ahead - p, p - behind
    if best:
        take_ahead = ahead_ok & (~behind_ok | (np.abs(d_ahead[..., 2])
                                               <= np.abs(d_behind[..., 2])))
    else:
        take_ahead = ahead_ok  # the three taps; the other side only at the image's border
    d = np.where(take_ahead[..., None], d_ahead, d_behind)
    return d, ahead_ok | behind_ok


def rebuilt_normals(position: np.ndarray, method: str = "best_of_neighbours") -> np.ndarray:
    """(H, W, 3) unit eye-space normals from eye-space points (H, W, 3; background z = 0),
    rebuilt by ``method`` (RECONSTRUCTIONS); zero where there is none."""
    if method not in RECONSTRUCTIONS:
        raise ValueError(f"normal reconstruction must be one of {', '.join(RECONSTRUCTIONS)}, "
                         f"got {method!r}")
    p = np.asarray(position, dtype=np.float64)[..., :3]
    covered = p[..., 2] != 0
    best = method == "best_of_neighbours"
    dx, x_ok = _axis(p, covered, (0, 1), best)
    dy, y_ok = _axis(p, covered, (-1, 0), best)
    n = np.cross(dx, dy)
    # towards the camera: the view vector from the point to the eye is -p
    n = np.where((np.sum(n * p, axis=-1) > 0)[..., None], -n, n)
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    ok = (x_ok & y_ok)[..., None] & (length > 1e-30)
    return np.where(ok, n / np.where(ok, length, 1.0), 0.0)


def angles(a: np.ndarray, b: np.ndarray, where: np.ndarray) -> np.ndarray:
    """The angles in degrees between unit vectors ``a`` and ``b`` at ``where``."""
    cosine = np.clip(np.sum(a[where] * b[where], axis=-1), -1.0, 1.0)
    return np.degrees(np.arccos(cosine))


__all__ = ["RECONSTRUCTIONS", "angles", "rebuilt_normals"]
