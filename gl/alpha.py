"""Alpha masks on the CPU, for the ray-traced truth: a ray through a texel whose alpha is
below its material's cutoff goes on, as the object passes drop that fragment
(shaders/surface.glsl, ALPHA_TEST).

The alpha at a hit is the texture's, sampled bilinearly from its full-size image with the
file's wrap modes (the object passes sample it mipmapped: the two agree where a texel is
larger than a pixel), times the material's alpha factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .scene.model import Scene, Texture


def _wrap(i: np.ndarray, size: int, mode: str) -> np.ndarray:
    if mode == "clamp":
        return np.clip(i, 0, size - 1)
    if mode == "mirror":
        period = np.mod(i, 2 * size)
        return np.where(period < size, period, 2 * size - 1 - period)
    return np.mod(i, size)


def alpha_channel(texture: Texture) -> np.ndarray:
    """(H, W) uint8 the texture's alpha, bottom row first (as t runs up); 255 for RGB."""
    pixels = texture.pixels
    if pixels.shape[2] < 4:
        return np.full(pixels.shape[:2], 255, dtype=np.uint8)
    return np.ascontiguousarray(pixels[::-1, :, 3])


def texture_alpha(texture: Texture, uv: np.ndarray, alpha: np.ndarray | None = None
                  ) -> np.ndarray:
    """(N,) float64 in [0, 1]: the texture's alpha at ``uv`` (N, 2), OpenGL's convention
    (v up from the image's bottom row), bilinear over the full-size image (``alpha``: its
    ``alpha_channel``, when the caller keeps it)."""
    alpha = alpha_channel(texture) if alpha is None else alpha
    h, w = alpha.shape
    x = uv[:, 0] * w - 0.5
    y = uv[:, 1] * h - 0.5
    x0, y0 = np.floor(x).astype(np.int64), np.floor(y).astype(np.int64)
    fx, fy = x - x0, y - y0
    xs = [_wrap(x0 + k, w, texture.wrap[0]) for k in (0, 1)]
    ys = [_wrap(y0 + k, h, texture.wrap[1]) for k in (0, 1)]
    a = alpha.astype(np.float64) / 255.0
    top = a[ys[0], xs[0]] * (1 - fx) + a[ys[0], xs[1]] * fx
    bottom = a[ys[1], xs[0]] * (1 - fx) + a[ys[1], xs[1]] * fx
    return top * (1 - fy) + bottom * fy


@dataclass
class MaskedSurfaces:
    """The triangles of a scene's alpha-masked objects, world space, with what decides
    whether a point on one is solid: per triangle its corners' texture coordinates and
    which material it has."""

    triangles: np.ndarray  # (T, 3, 3) float64
    uvs: np.ndarray  # (T, 3, 2) float64
    material: np.ndarray  # (T,) index into textures / factors / cutoffs
    textures: list[Texture | None]
    factors: np.ndarray  # (M,) alpha factor
    cutoffs: np.ndarray  # (M,)
    alphas: list[np.ndarray | None] = None  # each texture's alpha_channel, kept

    def __post_init__(self) -> None:
        if self.alphas is None:
            self.alphas = [None if t is None else alpha_channel(t) for t in self.textures]

    def solid(self, triangle: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(N,) bool: is the point at barycentric (u, v) (Embree's: weights 1 - u - v,
        u, v of corners 0, 1, 2) of each ``triangle`` solid?"""
        out = np.zeros(len(triangle), dtype=bool)
        corners = self.uvs[triangle]
        uv = corners[:, 0] * (1.0 - u - v)[:, None] + corners[:, 1] * u[:, None] + \
            corners[:, 2] * v[:, None]
        which = self.material[triangle]
        for m in np.unique(which):
            rows = which == m
            texture = self.textures[m]
            alpha = np.ones(int(rows.sum())) if texture is None else \
                texture_alpha(texture, uv[rows], self.alphas[m])
            out[rows] = alpha * self.factors[m] >= self.cutoffs[m]
        return out


def split_masked(scene: Scene) -> tuple[np.ndarray, MaskedSurfaces | None]:
    """The scene's triangles (T, 3, 3) world space: those of opaque objects, and the
    masked ones (None when there are none)."""
    opaque, masked = [], []
    for obj in scene.objects:
        (masked if obj.material.masked else opaque).append(obj)
    triangles = [o.world_vertices[o.geometry.indices].reshape(-1, 3, 3) for o in opaque]
    opaque_triangles = np.concatenate(triangles) if triangles else np.zeros((0, 3, 3))
    if not masked:
        return opaque_triangles, None
    materials = list({id(o.material): o.material for o in masked}.values())
    index = {id(m): i for i, m in enumerate(materials)}
    tris, uvs, which = [], [], []
    for obj in masked:
        g = obj.geometry
        tris.append(obj.world_vertices[g.indices].reshape(-1, 3, 3))
        corner_uv = np.zeros((len(g.indices), 2)) if g.uvs is None else \
            np.asarray(g.uvs, dtype=np.float64)[g.indices]
        uvs.append(corner_uv.reshape(-1, 3, 2))
        which.append(np.full(g.triangle_count, index[id(obj.material)], dtype=np.int64))
    surfaces = MaskedSurfaces(
        triangles=np.concatenate(tris), uvs=np.concatenate(uvs), material=np.concatenate(which),
        textures=[m.texture for m in materials],
        factors=np.array([m.alpha for m in materials], dtype=np.float64),
        cutoffs=np.array([m.cutoff for m in materials], dtype=np.float64))
    return opaque_triangles, surfaces
