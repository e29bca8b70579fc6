"""The conventions engines write a frame in, each decoded to the project's own (eye space
as OpenGL's: x right, y up, the camera looking down -z; the first row the top of the
image; unit normals in eye space). Each is a closed form, tested against the encoding that
makes it (tests/test_conventions.py); gl/replay.py reads a frame through them.

Depth (``depth_kind``), with ``n``, ``f`` the camera's near and far planes and ``w = -z``
the distance along the view axis:

- ``view_z``: w itself (Blender's Depth pass); ``eye_z``: z, negative in front;
- ``distance``: the distance from the eye along the pixel's ray;
- ``ndc``: the hardware depth in [0, 1], 0 at near and 1 at far: f (w - n) / (w (f - n)),
  which OpenGL's window depth and Direct3D's both are (or the projection matrix's own,
  when the frame gives one); with ``infinite_far``, 1 - n / w;
- ``reversed_z``: 1 at near and 0 at far (Unity on D3D, Vulkan and Metal, Unreal, Godot
  4.3+): n (f - w) / (w (f - n)); with ``infinite_far``, n / w;
- ``linear01``: w / f (Unity's Linear01Depth);
- ``log``: three.js' logarithmic depth buffer, log2(1 + w) C / 2 with its constant
  C = logDepthBufFC = 2 / log2(f + 1) unless given (1, the cleared value, is background).

Normals (``normal_encoding``): ``signed`` [-1, 1]; ``unsigned`` [0, 1]; ``octahedral``
(two channels in [-1, 1], Cigolle et al. 2014) and ``octahedral01`` (the same in [0, 1]);
``spheremap``, the CS5625 framework's e = normalize(n.xy) sqrt(0.5 n.z + 0.5) (view
space: Lambert's azimuthal equal-area map); ``stereographic``, Unity's
EncodeViewNormalStereo (n.xy / (n.z + 1) / 1.7777 * 0.5 + 0.5; view space).
"""

from __future__ import annotations

import math

import numpy as np

DEPTH_KINDS = ("view_z", "eye_z", "ndc", "reversed_z", "linear01", "log", "distance")
NORMAL_ENCODINGS = ("signed", "unsigned", "octahedral", "octahedral01", "spheremap",
                    "stereographic")
VIEW_ENCODINGS = ("spheremap", "stereographic")  # hold view-space normals only
UNITY_STEREO_SCALE = 1.7777  # UnityCG.cginc's kScale


def log_constant(far: float) -> float:
    """three.js' logDepthBufFC for a camera's far plane: 2 / log2(far + 1)."""
    return 2.0 / math.log2(far + 1.0)


def view_distance(depth: np.ndarray, kind: str, near: float, far: float, *,
                  infinite_far: bool = False, log_c: float | None = None,
                  projection: np.ndarray | None = None,
                  ray_length: np.ndarray | None = None) -> np.ndarray:
    """w = -z (the distance along the view axis) of each pixel from a depth image of
    ``kind``; NaN where the value cannot be a surface (the cleared depth of the hardware
    kinds: 1 forward, 0 reversed). ``ray_length``: for ``distance``, the length of each
    pixel's ray with z = -1. ``projection``: for ``ndc``, the frame's own matrix (its z row
    decodes the depth; a jittered or off-centre one included)."""
    d = np.asarray(depth, dtype=np.float64)
    n, f = float(near), float(far)
    with np.errstate(divide="ignore", invalid="ignore"):
        if kind == "view_z":
            w = d
        elif kind == "eye_z":
            w = -d
        elif kind == "distance":
            if ray_length is None:
                raise ValueError("depth_kind distance needs each pixel's ray")
            w = d / ray_length
        elif kind == "linear01":
            w = np.where(d < 1.0, d * f, np.nan)
        elif kind == "log":
            c = log_constant(f) if log_c is None else float(log_c)
            w = np.where(d < 1.0, np.exp2(2.0 * d / c) - 1.0, np.nan)  # cleared: 1
        elif kind == "ndc":
            if projection is not None and not infinite_far:
                p = np.asarray(projection, dtype=np.float64)
                z_ndc = 2.0 * d - 1.0  # the window depth of glDepthRange(0, 1)
                z = (p[2, 3] - z_ndc * p[3, 3]) / (z_ndc * p[3, 2] - p[2, 2])
                w = -z
            elif infinite_far:
                w = n / (1.0 - d)
            else:
                w = f * n / (f - d * (f - n))
            w = np.where(d < 1.0, w, np.nan)
        elif kind == "reversed_z":
            w = n / d if infinite_far else f * n / (n + d * (f - n))
            w = np.where(d > 0.0, w, np.nan)
        else:
            raise ValueError(f"depth_kind must be one of {', '.join(DEPTH_KINDS)}, got {kind!r}")
    return w


def encode_depth(w: np.ndarray, kind: str, near: float, far: float, *,
                 infinite_far: bool = False, log_c: float | None = None,
                 ray_length: np.ndarray | None = None) -> np.ndarray:
    """The depth image of ``kind`` an engine writes for distances ``w`` along the view
    axis (the inverse of ``view_distance``; how the tests and the conversions write
    frames)."""
    w = np.asarray(w, dtype=np.float64)
    n, f = float(near), float(far)
    if kind == "view_z":
        return w
    if kind == "eye_z":
        return -w
    if kind == "distance":
        return w * ray_length
    if kind == "linear01":
        return w / f
    if kind == "log":
        c = log_constant(f) if log_c is None else float(log_c)
        return np.log2(1.0 + w) * c / 2.0
    if kind == "ndc":
        return 1.0 - n / w if infinite_far else f * (w - n) / (w * (f - n))
    if kind == "reversed_z":
        return n / w if infinite_far else n * (f - w) / (w * (f - n))
    raise ValueError(f"depth_kind must be one of {', '.join(DEPTH_KINDS)}, got {kind!r}")


def depth_step(depth: np.ndarray, kind: str, near: float, far: float, *,
               step: np.ndarray | float | None = None, **decoding) -> np.ndarray:
    """The distance along the view axis between a stored depth value and the next one its
    format holds (``step``: the format's own spacing at each value, e.g. a 16-bit PNG's
    scale; else the spacing of ``depth``'s float type), per value, through the decoding
    of ``kind``: what the frame can tell apart there."""
    d = np.asarray(depth)
    if step is None:
        step = np.spacing(np.abs(d)).astype(np.float64)
    d64 = d.astype(np.float64)
    here = view_distance(d64, kind, near, far, **decoding)
    ahead = view_distance(d64 + step, kind, near, far, **decoding)
    back = view_distance(d64 - step, kind, near, far, **decoding)
    with np.errstate(invalid="ignore"):
        return np.fmax(np.abs(ahead - here), np.abs(back - here))


# --- normals ------------------------------------------------------------------------------
def _octahedral(e: np.ndarray) -> np.ndarray:
    """Unit-length-before-normalising vectors from octahedral coordinates in [-1, 1]^2."""
    x, y = e[..., 0], e[..., 1]
    z = 1.0 - np.abs(x) - np.abs(y)
    fold = z < 0
    x, y = (np.where(fold, (1.0 - np.abs(y)) * np.sign(x), x),
            np.where(fold, (1.0 - np.abs(x)) * np.sign(y), y))
    return np.stack([x, y, z], axis=-1)


def decode_normals(raw: np.ndarray, encoding: str) -> np.ndarray:
    """(H, W, 3) vectors (not yet normalised) from the file's values in ``encoding``;
    two channels for the octahedral, spheremap and stereographic ones."""
    v = np.asarray(raw, dtype=np.float64)
    if encoding == "signed":
        return v[..., :3]
    if encoding == "unsigned":
        return 2.0 * v[..., :3] - 1.0
    if encoding == "octahedral":
        return _octahedral(v[..., :2])
    if encoding == "octahedral01":
        return _octahedral(2.0 * v[..., :2] - 1.0)
    if encoding == "spheremap":
        e = v[..., :2]
        s = np.sum(e * e, axis=-1, keepdims=True)
        xy = 2.0 * e * np.sqrt(np.clip(1.0 - s, 0.0, None))
        return np.concatenate([xy, 2.0 * s - 1.0], axis=-1)
    if encoding == "stereographic":
        k = UNITY_STEREO_SCALE
        nn = v[..., :2] * (2.0 * k) - k
        g = 2.0 / (np.sum(nn * nn, axis=-1, keepdims=True) + 1.0)
        return np.concatenate([g * nn, g - 1.0], axis=-1)
    raise ValueError(f"normal_encoding must be one of {', '.join(NORMAL_ENCODINGS)}, "
                     f"got {encoding!r}")


def encode_normals(n: np.ndarray, encoding: str) -> np.ndarray:
    """Unit normals (H, W, 3) in ``encoding`` (the inverse of ``decode_normals``)."""
    n = np.asarray(n, dtype=np.float64)
    if encoding == "signed":
        return n
    if encoding == "unsigned":
        return 0.5 * n + 0.5
    if encoding in ("octahedral", "octahedral01"):
        l1 = np.sum(np.abs(n), axis=-1, keepdims=True)
        e = n[..., :2] / np.where(l1 > 0, l1, 1.0)
        x, y = e[..., 0], e[..., 1]
        fold = n[..., 2] < 0
        e = np.stack([np.where(fold, (1.0 - np.abs(y)) * np.sign(x), x),
                      np.where(fold, (1.0 - np.abs(x)) * np.sign(y), y)], axis=-1)
        return e if encoding == "octahedral" else 0.5 * e + 0.5
    if encoding == "spheremap":  # along +-z its limit e = (sqrt(0.5 n.z + 0.5), 0)
        xy = n[..., :2]
        length = np.linalg.norm(xy, axis=-1, keepdims=True)
        direction = np.where(length > 0, xy / np.where(length > 0, length, 1.0), [1.0, 0.0])
        return direction * np.sqrt(np.clip(0.5 * n[..., 2:3] + 0.5, 0.0, None))
    if encoding == "stereographic":
        return n[..., :2] / (n[..., 2:3] + 1.0) / UNITY_STEREO_SCALE * 0.5 + 0.5
    raise ValueError(f"normal_encoding must be one of {', '.join(NORMAL_ENCODINGS)}, "
                     f"got {encoding!r}")


def channels_of(encoding: str) -> int:
    """How many channels ``encoding`` stores."""
    return 3 if encoding in ("signed", "unsigned") else 2


# --- pixels -------------------------------------------------------------------------------
def pixel_ndc(size: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) x and y in normalised device coordinates of each pixel's centre, top row
    first."""
    w, h = size
    x = 2.0 * (np.arange(w) + 0.5) / w - 1.0
    y = 1.0 - 2.0 * (np.arange(h) + 0.5) / h
    return np.meshgrid(x, y)


def check_projection(projection: np.ndarray) -> np.ndarray:
    """``projection`` as float64 (4, 4) if it is a perspective or orthographic matrix whose
    w row is (0, 0, p32, p33), jittered and off-centre ones included; ValueError (one line)
    otherwise."""
    p = np.asarray(projection, dtype=np.float64)
    if p.shape != (4, 4) or not np.isfinite(p).all():
        raise ValueError("a projection must be 4 rows of 4 finite numbers")
    if abs(np.linalg.det(p)) < 1e-12:
        raise ValueError("the projection is singular (its determinant is 0)")
    if abs(p[3, 0]) > 1e-12 or abs(p[3, 1]) > 1e-12:
        raise ValueError("not a projection: its w row must be (0, 0, p32, p33)")
    m = p[:2, :2]
    if abs(np.linalg.det(m)) < 1e-12 or abs(p[2, 2]) < 1e-12:
        raise ValueError("the projection is singular (its x/y block or its z term is 0)")
    return p


def eye_rays(projection: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """(H, W, 3) for each pixel's centre the eye-space point at z = -1 that ``projection``
    (``check_projection``) maps there."""
    x, y = pixel_ndc(size)
    return _solve(check_projection(projection), x, y, -1.0)


def _solve(p: np.ndarray, x: np.ndarray, y: np.ndarray, z) -> np.ndarray:
    """The eye-space points at depth ``z`` (a number or (H, W)) that ``p`` takes to NDC
    (x, y): with the w row (0, 0, p32, p33), x and y solve a 2 x 2 system."""
    z = np.broadcast_to(np.asarray(z, dtype=np.float64), x.shape)
    w_clip = p[3, 2] * z + p[3, 3]
    rhs = np.stack([x * w_clip - p[0, 2] * z - p[0, 3], y * w_clip - p[1, 2] * z - p[1, 3]],
                   axis=-1)
    xy = rhs @ np.linalg.inv(p[:2, :2]).T
    return np.concatenate([xy, z[..., None]], axis=-1)


def is_orthographic(projection: np.ndarray) -> bool:
    return abs(float(np.asarray(projection, dtype=np.float64)[3, 2])) < 1e-12


def eye_points_at(projection: np.ndarray, size: tuple[int, int], w: np.ndarray) -> np.ndarray:
    """(H, W, 3) the eye-space point of each pixel's centre at distance ``w`` along the
    view axis (``projection``: ``check_projection``)."""
    x, y = pixel_ndc(size)
    return _solve(check_projection(projection), x, y, -np.asarray(w, np.float64))


def perspective_from_horizontal(fov_x: float, aspect: float) -> float:
    """The vertical field of view (degrees) of a horizontal one over an image of
    ``aspect`` = width / height."""
    return math.degrees(2.0 * math.atan(math.tan(math.radians(fov_x) / 2.0) / aspect))


__all__ = ["DEPTH_KINDS", "NORMAL_ENCODINGS", "UNITY_STEREO_SCALE", "VIEW_ENCODINGS",
           "channels_of", "check_projection", "decode_normals", "depth_step", "encode_depth",
           "encode_normals", "eye_points_at", "eye_rays", "is_orthographic", "log_constant",
           "perspective_from_horizontal", "pixel_ndc", "view_distance"]
