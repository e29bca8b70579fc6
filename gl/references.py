"""What an SSAO setting is measured against: two references, and the error statistics.

- ``converged_reference``: the technique's own algorithm at a high setting (for the
  hemisphere technique, its CPU twin with thousands of deterministic rays; see
  gl/techniques.py). A setting's error against it is sampling error alone.
- ``raytraced_visibility``: for every covered pixel, the g-buffer's eye-space point and
  normal are taken back to the world and K rays over the same hemisphere are cast as
  segments of length ``radius`` against the scene's triangles. The screen-space method
  departs from it wherever it is biased: occluders hidden from the camera, surfaces
  treated as infinitely thick, samples only on the hemisphere's surface (so a thin
  occluder crossed by the segment but not at its end is missed, more so at large radii).

Both use the AO passes' convention (gl/estimate.py): rays in the local frame (Duff basis, +z the
normal), the estimate 1 - sum(w * blocked) / sum(w) with w = dot(N, d) when cosine
weighting is on, 1 otherwise; background and invalid-normal pixels are 1. Inputs are the
g-buffers as ``Pipeline.read`` gives them: (H, W, 3) float32, eye space, top row first.

Both take ``progress(done, total)`` (in covered pixels) and ``cancel`` (gl.progress), so
that the inspector can run them in a worker thread.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import asdict, dataclass

import numpy as np

from .alpha import MaskedSurfaces, split_masked
from .basis import duff_basis
from .camera import Camera
from .estimate import check_radius, covered_pixels, visibility_from_samples
from .progress import Cancel, Progress, check_cancel
from .rays import hemisphere_rays
from .scene.model import Scene
from .settings import SSAOSettings
from .techniques import technique

TRUTH_RAYS = 1024
# Deterministic: the truth's rays over the hemisphere, as the converged reference's.
TRUTH_DISTRIBUTION = "fibonacci"
BATCH_RAYS = 1 << 20  # rays per tracing batch: ~60 MB of temporaries, a cancel check each

# Ray origins are moved off the surface along the normal by
#   ORIGIN_OFFSET_ULPS * eps32 * (|p_world| + |p_eye|),
# the surface's own float precision, whatever the radius. Without it about half the rays
# would hit the pixel's own triangle at t ~ 0: the point comes from a float32 g-buffer
# (rounded relative to its eye distance), and Embree intersects in float32 world
# coordinates (rounded relative to their magnitude), so the point can sit a few float32
# ulps of either size below its surface. 32 ulps of both clear that with a wide margin.
# An offset that grew with the radius (it was 1e-4 of it) left the geometry at a radius
# large against the scene: the ground read 1.000 at radius 1e4. With the offset fixed,
# the same rays of a longer radius meet all that a shorter one meets: the truth falls
# monotonically with the radius, to the visibility of unbounded rays once the radius
# exceeds the scene.
ORIGIN_OFFSET_ULPS = 32.0
_EPS32 = float(np.finfo(np.float32).eps)


# A segment that meets a cut-out texel of a masked triangle goes on from just past it
# (MASK_STEP of the scene's extent), through at most MASK_LAYERS such texels (a ray along
# a stack of leaf cards); past them it counts as blocked.
MASK_STEP = 1e-6
MASK_LAYERS = 64


class SlowRayBackendWarning(UserWarning):
    """embreex is missing: rays go through trimesh's numpy code, 2-20 k rays/s."""


class OcclusionTracer:
    """Segment occlusion queries against fixed world-space triangles (T, 3, 3), and
    alpha-masked ones (``masked``: gl.alpha.MaskedSurfaces) through whose cut-out texels
    a segment goes on.

    ``backend``: "embree" (embreex), "trimesh" (trimesh's numpy ray code, needs rtree), or
    "auto": Embree when embreex imports, else trimesh with a SlowRayBackendWarning. Build
    it once per scene and reuse it (``for_scene``): building the BVH costs more than a
    small query.

    Triangles are moved to their bounding box's centre in float64 before Embree rounds
    them to float32, so a scene far from the origin keeps its precision.
    """

    def __init__(self, triangles: np.ndarray, backend: str = "auto",
                 masked: MaskedSurfaces | None = None):
        tri = np.asarray(triangles, dtype=np.float64).reshape(-1, 3, 3)
        every = tri if masked is None else np.concatenate([tri, masked.triangles])
        if len(every) == 0:
            raise ValueError("the scene has no triangles to trace against")
        if not np.all(np.isfinite(every)):
            raise ValueError("the scene has NaN or infinite vertex coordinates")
        lo, hi = every.reshape(-1, 3).min(axis=0), every.reshape(-1, 3).max(axis=0)
        self.origin = (lo + hi) / 2.0
        self.extent = float(np.max(hi - lo))
        self.masked = masked
        if backend not in ("auto", "embree", "trimesh"):
            raise ValueError(f"unknown ray backend {backend!r} (auto, embree or trimesh)")
        if backend in ("auto", "embree"):
            try:
                import embreex  # noqa: F401
            except ImportError:
                if backend == "embree":
                    raise
                warnings.warn(
                    "embreex is not installed: the ray-traced reference falls back to "
                    "trimesh's numpy ray code, about 1000x slower (pip install embreex)",
                    SlowRayBackendWarning,
                    stacklevel=2,
                )
                backend = "trimesh"
            else:
                backend = "embree"
        self.backend = backend
        self._opaque = _Triangles(tri - self.origin, backend) if len(tri) else None
        self._masked = None if masked is None else \
            _Triangles(masked.triangles - self.origin, backend)
        self.rays_cast = 0
        self.seconds = 0.0

    @classmethod
    def for_scene(cls, scene: Scene, backend: str = "auto") -> OcclusionTracer:
        """A tracer over the scene's objects, their alpha masks followed."""
        opaque, masked = split_masked(scene)
        return cls(opaque, backend, masked)

    @property
    def rays_per_second(self) -> float:
        """Rays per second of wall time inside ``occluded`` so far (nan before any)."""
        return self.rays_cast / self.seconds if self.seconds > 0 else math.nan

    def occluded(self, origins: np.ndarray, directions: np.ndarray, length: float) -> np.ndarray:
        """(N,) bool: does the segment origin + t * direction, 0 < t <= length, meet a
        triangle (a solid point of a masked one)? Origins in world space (float64 is kept
        until the shift to the triangles' centre); directions unit length."""
        local = np.asarray(origins, dtype=np.float64) - self.origin
        return self._occluded_local(local, np.asarray(directions), length)

    def occluded_fans(self, origins: np.ndarray, directions: np.ndarray,
                      length: float) -> np.ndarray:
        """(M, K) bool: ``occluded`` for K directions (M, K, 3) from each of M origins
        (M, 3). Cheaper than repeating the origins in float64 first."""
        m, k = directions.shape[:2]
        local = (np.asarray(origins, dtype=np.float64) - self.origin).astype(np.float32)
        fan = np.broadcast_to(local[:, None, :], (m, k, 3)).reshape(-1, 3)
        return self._occluded_local(fan, directions.reshape(-1, 3), length).reshape(m, k)

    def _occluded_local(self, local: np.ndarray, directions: np.ndarray,
                        length: float) -> np.ndarray:
        start = time.perf_counter()
        if self._opaque is not None:
            hit = self._opaque.occluded(local, directions, length)
        else:
            hit = np.zeros(len(local), dtype=bool)
        if self._masked is not None:
            rest = np.flatnonzero(~hit)
            hit[rest] = self._through_masks(np.asarray(local)[rest],
                                            np.asarray(directions)[rest], length)
        self.seconds += time.perf_counter() - start
        self.rays_cast += len(local)
        return hit

    def _through_masks(self, origins: np.ndarray, directions: np.ndarray,
                       length: float) -> np.ndarray:
        """(N,) bool: does each segment meet a solid point of a masked triangle? Each
        hit on a cut-out texel moves the segment's start just past it, up to
        MASK_LAYERS times (then it counts as blocked)."""
        blocked = np.zeros(len(origins), dtype=bool)
        todo = np.arange(len(origins))
        o = np.asarray(origins, dtype=np.float64).copy()
        d = np.asarray(directions, dtype=np.float64)
        left = np.full(len(origins), float(length))
        step = MASK_STEP * max(self.extent, 1e-30)
        for _ in range(MASK_LAYERS):
            if len(todo) == 0:
                return blocked
            triangle, t, u, v = self._masked.first_hits(o[todo], d[todo], left[todo])
            met = triangle >= 0
            solid = np.zeros(len(todo), dtype=bool)
            solid[met] = self.masked.solid(triangle[met], u[met], v[met])
            blocked[todo[solid]] = True
            on = met & ~solid
            todo, t = todo[on], t[on]
            o[todo] += d[todo] * (t + step)[:, None]
            left[todo] -= t + step
            keep = left[todo] > 0
            todo = todo[keep]
        blocked[todo] = True
        return blocked


class _Triangles:
    """One set of triangles (local coordinates) behind one ray backend."""

    def __init__(self, local: np.ndarray, backend: str):
        self.backend = backend
        if backend == "embree":
            from embreex import rtcore_scene
            from embreex.mesh_construction import TriangleMesh

            self._embree = rtcore_scene.EmbreeScene()
            # keep the float32 vertices alive as long as the scene that points at them
            self._vertices = np.ascontiguousarray(local, dtype=np.float32)
            TriangleMesh(self._embree, self._vertices)
        else:
            from trimesh import triangles as triangles_module

            self._triangles = local
            self._tree = triangles_module.bounds_tree(local)
            normals, ok = triangles_module.normals(local)
            # degenerate triangles get a zero normal: no plane, so never hit
            self._normals = np.zeros((len(local), 3))
            self._normals[ok] = normals

    def occluded(self, origins, directions, length: float) -> np.ndarray:
        if self.backend == "embree":
            return self._embree.run(
                np.ascontiguousarray(origins, dtype=np.float32),
                np.ascontiguousarray(directions, dtype=np.float32),
                query="OCCLUDED",
                dists=float(length),
            ) != -1
        return self._occluded_trimesh(np.asarray(origins, np.float64),
                                      np.asarray(directions, np.float64), length)

    def first_hits(self, origins, directions, lengths):
        """Per segment (lengths (N,)): the first triangle met (-1: none), its distance and
        the hit's barycentric (u, v) (corner 1's and corner 2's weights)."""
        n = len(origins)
        if self.backend == "embree":
            found = self._embree.run(
                np.ascontiguousarray(origins, dtype=np.float32),
                np.ascontiguousarray(directions, dtype=np.float32),
                dists=np.ascontiguousarray(lengths, dtype=np.float32), output=1)
            triangle = found["primID"].astype(np.int64)
            return (triangle, found["tfar"].astype(np.float64),
                    found["u"].astype(np.float64), found["v"].astype(np.float64))
        from trimesh.ray.ray_triangle import ray_triangle_id
        from trimesh.triangles import points_to_barycentric

        triangle, t = np.full(n, -1, dtype=np.int64), np.full(n, np.inf)
        u, v = np.zeros(n), np.zeros(n)
        if n == 0:
            return triangle, t, u, v
        index_tri, index_ray, location = ray_triangle_id(
            self._triangles, origins, directions, triangles_normal=self._normals,
            tree=self._tree, multiple_hits=True)
        if len(index_ray):
            dist = np.einsum("ij,ij->i", location - origins[index_ray], directions[index_ray])
            ok = (dist > 0) & (dist <= lengths[index_ray])
            for ray, tri, s, at in zip(index_ray[ok], index_tri[ok], dist[ok], location[ok],
                                       strict=True):
                if s < t[ray]:
                    t[ray], triangle[ray] = s, tri
                    bary = points_to_barycentric(self._triangles[tri][None], at[None])[0]
                    u[ray], v[ray] = bary[1], bary[2]
        return triangle, t, u, v

    def _occluded_trimesh(self, origins, directions, length):
        from trimesh.ray.ray_triangle import ray_triangle_id

        hit = np.zeros(len(origins), dtype=bool)
        if len(origins) == 0:
            return hit
        _, index_ray, location = ray_triangle_id(
            self._triangles, origins, directions, triangles_normal=self._normals,
            tree=self._tree, multiple_hits=True,
        )
        if len(index_ray):
            # trimesh keeps hits up to 1e-6 behind the origin; a segment starts at t > 0
            t = np.einsum("ij,ij->i", location - origins[index_ray], directions[index_ray])
            hit[index_ray[(t > 0) & (t <= length)]] = True
        return hit


def _reference_rays(rays: int | np.ndarray) -> np.ndarray:
    if isinstance(rays, (int, np.integer)) and not isinstance(rays, bool):
        return hemisphere_rays(int(rays), TRUTH_DISTRIBUTION)
    rays = np.asarray(rays, dtype=np.float32)
    if rays.ndim != 2 or rays.shape[1] != 3 or len(rays) == 0:
        raise ValueError(f"rays must be a count or an (N, 3) array, got shape {rays.shape}")
    return rays


def raytraced_visibility(
    scene: Scene | None,
    camera: Camera,
    position: np.ndarray,
    normal: np.ndarray,
    radius: float,
    rays: int | np.ndarray = TRUTH_RAYS,
    cosine: bool = True,
    *,
    tracer: OcclusionTracer | None = None,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
    batch_rays: int = BATCH_RAYS,
) -> np.ndarray:
    """Ray-traced visibility (H, W), float32, top row first; 1 where nothing is covered.

    ``camera`` is the one the g-buffers were rendered with (its ``view()`` takes world to
    eye space). ``rays``: a count K (that many Fibonacci rays) or a (K, 3) array in the
    local frame. ``radius`` in scene units. ``tracer``: an OcclusionTracer built by
    ``OcclusionTracer.for_scene(scene)``, to reuse its BVH (then ``scene`` may be None).
    """
    radius = check_radius(radius)
    rays = _reference_rays(rays)
    position = np.asarray(position, dtype=np.float32)
    normal = np.asarray(normal, dtype=np.float32)
    h, w = position.shape[:2]
    visibility = np.ones((h, w), dtype=np.float32)
    rows, cols = np.nonzero(covered_pixels(position, normal))
    if tracer is None:
        if scene is None:
            raise ValueError("raytraced_visibility needs a scene or a tracer")
        tracer = OcclusionTracer.for_scene(scene)
    # float64 for the way back: the view's inverse applied to a float32 point adds no
    # rounding of its own, so only the g-buffer's float32 rounding is left
    eye_to_world = np.linalg.inv(camera.view())
    rotation, translation = eye_to_world[:3, :3], eye_to_world[:3, 3]
    k = len(rays)
    rays = np.ascontiguousarray(rays, dtype=np.float32)
    step = max(1, int(batch_rays) // k)
    for start in range(0, len(rows), step):
        check_cancel(cancel)
        r, c = rows[start:start + step], cols[start:start + step]
        p, n = position[r, c], normal[r, c]
        # directions built in eye space exactly as the shader builds them (float32), so
        # the truth samples the very directions the converged reference does
        # the shader's frame (Duff basis of the eye-space normal) turned to the world;
        # d = T r.x + B r.y + N r.z for all M x K pairs is then one matrix product
        t, b = duff_basis(n)
        frame = np.stack([t, b, n], axis=1).astype(np.float64) @ rotation.T  # (M, 3, 3)
        d = rays @ frame.astype(np.float32).transpose(1, 0, 2).reshape(3, -1)  # (K, M*3)
        d = np.ascontiguousarray(d.reshape(k, len(r), 3).transpose(1, 0, 2))  # (M, K, 3)
        # w = dot(N, d) = r . (N.T, N.B, N.N), as the shader weighs a sample
        n_dot = np.stack([np.einsum("mi,mi->m", n, v) for v in (t, b, n)], axis=1)
        weight = n_dot @ rays.T
        p_world = p.astype(np.float64) @ rotation.T + translation
        n_world = frame[:, 2] / np.linalg.norm(frame[:, 2], axis=1, keepdims=True)
        magnitude = np.abs(p_world - tracer.origin).max(axis=1) + np.abs(p).max(axis=1)
        offset = ORIGIN_OFFSET_ULPS * _EPS32 * magnitude
        blocked = tracer.occluded_fans(p_world + offset[:, None] * n_world, d, radius)
        visibility[r, c] = visibility_from_samples(blocked, weight, cosine)
        if progress is not None:
            progress(start + len(r), len(rows))
    return visibility


def converged_reference(
    position: np.ndarray,
    normal: np.ndarray,
    projection: np.ndarray,
    settings: SSAOSettings,
    quality: int | None = None,
    *,
    progress: Progress | None = None,
    cancel: Cancel | None = None,
) -> np.ndarray:
    """The converged result (H, W), float32, of ``settings.technique``: its own algorithm
    at a high setting (``quality``: its sample count; None for the technique's default),
    with the settings' radius, weighting and depth filtering."""
    return technique(settings.technique).converged(
        position, normal, projection, settings, quality, progress=progress, cancel=cancel)


@dataclass(frozen=True)
class ErrorStats:
    """Error of a visibility image against a reference, over the covered pixels.

    ``bias`` is mean(estimate - reference): positive when the estimate is too bright
    (finds too little occlusion). ``p99`` is the 99th percentile of |estimate - reference|.
    All are nan when no pixel is covered.
    """

    rmse: float
    bias: float
    p99: float
    max: float
    pixels: int

    def as_dict(self, suffix: str = "") -> dict[str, float]:
        return {f"{k}{suffix}": v for k, v in asdict(self).items() if k != "pixels"}


def error_stats(estimate: np.ndarray, reference: np.ndarray, mask: np.ndarray) -> ErrorStats:
    """RMSE, mean bias, 99th percentile and maximum of the absolute error, where ``mask``."""
    e = estimate[mask].astype(np.float64) - reference[mask].astype(np.float64)
    if e.size == 0:
        return ErrorStats(math.nan, math.nan, math.nan, math.nan, 0)
    a = np.abs(e)
    return ErrorStats(
        rmse=float(np.sqrt(np.mean(e * e))),
        bias=float(np.mean(e)),
        p99=float(np.percentile(a, 99)),
        max=float(a.max()),
        pixels=int(e.size),
    )
