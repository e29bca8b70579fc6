"""A frame from another renderer, replayed: its depth, normals and camera become the
g-buffer every technique runs on, and its own AO pass (when it has one) is the truth.

A frame is a frame TOML that points at an OpenEXR file (Blender's multilayer EXR needs no
description of its channels) or at an ``.npz`` of ``render --npz`` and says how to read it
(an EXR holds no camera: given alone, the TOML of the same name beside it is read), or the
``.npz`` itself::

    [frame]
    file = "shot.exr"            # relative to the TOML
    depth = "ViewLayer.Depth.Z"  # channel names; Blender's are the defaults
    depth_kind = "view_z"        # view_z | eye_z | ndc (needs near/far) | distance
    normal = "ViewLayer.Normal"  # its .X .Y .Z (or .R .G .B)
    normal_space = "world"       # world | view
    normal_encoding = "signed"   # signed [-1, 1] | unsigned [0, 1] | octahedral (2 channels)
    ao = "ViewLayer.AO"          # optional: the other renderer's AO, the truth
    ao_radius = 0.1              # the AO distance it was made with
    color = "ViewLayer.Combined" # optional: shown as the diffuse picture
    [camera]                     # a scene's camera keys, or world_to_camera (4x4 rows)

Conventions: the file's first row is the top of the image; the camera's vertical field of
view spans the image's height and its aspect is the image's; a pixel's depth is taken at
its centre. Eye space is OpenGL's (gl/camera.py). A pixel whose depth is not finite, not
in front of the camera or at least ``far`` (Blender writes 1e10) is background.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomllib

from .camera import Camera, perspective
from .capture import Capture
from .scene.assets import SceneError
from .scene.loading import (
    camera_from_table,
    check_choice,
    check_positive,
    check_table,
    check_text,
)
from .scene.model import Scene

FRAME_SUFFIXES = (".exr", ".npz")
DEPTH_KINDS = ("view_z", "eye_z", "ndc", "distance")
NORMAL_SPACES = ("world", "view")
NORMAL_ENCODINGS = ("signed", "unsigned", "octahedral")
BLENDER_LAYER = "ViewLayer"
DEFAULTS = {"depth": f"{BLENDER_LAYER}.Depth.Z", "depth_kind": "view_z",
            "normal": f"{BLENDER_LAYER}.Normal", "normal_space": "world",
            "normal_encoding": "signed", "ao": f"{BLENDER_LAYER}.AO",
            "color": f"{BLENDER_LAYER}.Combined"}


@dataclass
class ReplayFrame:
    """A replayed frame: the g-buffer (``capture``), the camera it was seen through, the
    file's AO (H, W; None without one) and its radius, and what the file cannot give."""

    name: str
    path: Path
    capture: Capture
    camera: Camera
    truth: np.ndarray | None = None
    truth_radius: float | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def size(self) -> tuple[int, int]:
        return self.capture.size


def frame_scene(frame: ReplayFrame) -> Scene:
    """The scene a replayed frame is shown as: its camera, its notes, no objects (the
    pipeline replays its g-buffer: ``Scene.replay``)."""
    return Scene(camera=frame.camera, objects=[], name=frame.name, path=frame.path,
                 notes=list(frame.notes), replay=frame, radius=frame.truth_radius)


def is_frame(path: Path | str | None) -> bool:
    """Is ``path`` a frame (an EXR, an npz, or a TOML with a [frame] table)?"""
    if path is None:
        return False
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in FRAME_SUFFIXES:
        return True
    if suffix == ".toml" and path.is_file():
        try:
            return "frame" in tomllib.loads(path.read_text(encoding="utf-8"))
        except (tomllib.TOMLDecodeError, UnicodeDecodeError):
            return False
    return False


# --- reading ------------------------------------------------------------------------------
def _exr_channels(path: Path) -> dict[str, np.ndarray]:
    try:
        import OpenEXR
    except ImportError:
        raise SceneError(f"{path}: reading EXR needs the OpenEXR package "
                         "(pip install OpenEXR)") from None
    try:
        with OpenEXR.File(str(path), separate_channels=True) as exr:
            channels = exr.parts[0].channels
            return {name: np.asarray(c.pixels, dtype=np.float64)
                    for name, c in channels.items()}
    except Exception as exc:  # the reader raises many kinds for a bad file
        raise SceneError(f"{path}: not a readable OpenEXR file ({type(exc).__name__}: "
                         f"{str(exc)[:120]})") from None


def _vector(channels: dict, name: str, count: int, path: Path, what: str) -> np.ndarray:
    """(H, W, count) from ``name``.X/.Y/.Z (or .R/.G/.B), or ``name`` itself for one."""
    if count == 1:
        if name in channels:
            return channels[name][..., None]
        raise SceneError(f"{path}: no channel '{name}' for the {what} (has: "
                         f"{', '.join(sorted(channels))})")
    for suffixes in ("XYZ", "RGB", "UVW"):
        names = [f"{name}.{s}" for s in suffixes[:count]]
        if all(n in channels for n in names):
            return np.stack([channels[n] for n in names], axis=-1)
    raise SceneError(f"{path}: no channels '{name}.X/.Y{'/.Z' if count > 2 else ''}' (or "
                     f"'.R/.G{'/.B' if count > 2 else ''}') for the {what} (has: "
                     f"{', '.join(sorted(channels))})")


def _octahedral(e: np.ndarray) -> np.ndarray:
    """Unit vectors from octahedral coordinates in [-1, 1]^2 (Cigolle et al. 2014)."""
    x, y = e[..., 0], e[..., 1]
    z = 1.0 - np.abs(x) - np.abs(y)
    fold = z < 0
    x, y = (np.where(fold, (1.0 - np.abs(y)) * np.sign(x), x),
            np.where(fold, (1.0 - np.abs(x)) * np.sign(y), y))
    return np.stack([x, y, z], axis=-1)


def eye_directions(size: tuple[int, int], fov: float) -> np.ndarray:
    """(H, W, 3) for each pixel's centre the eye-space direction with z = -1, top row
    first, for a vertical field of view ``fov`` (degrees) over the image's height."""
    w, h = size
    t = math.tan(math.radians(fov) / 2.0)
    x = (2.0 * (np.arange(w) + 0.5) / w - 1.0) * t * (w / h)
    y = (1.0 - 2.0 * (np.arange(h) + 0.5) / h) * t
    xs, ys = np.meshgrid(x, y)
    return np.stack([xs, ys, -np.ones_like(xs)], axis=-1)


def eye_points(depth: np.ndarray, kind: str, camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) eye-space points from a depth image of ``kind``, and where they are
    (not background)."""
    h, w = depth.shape
    d = np.asarray(depth, dtype=np.float64)
    rays = eye_directions((w, h), camera.fov)
    if kind == "view_z":
        z = -d
    elif kind == "eye_z":
        z = d
    elif kind == "ndc":
        n, f = camera.near, camera.far
        z_ndc = 2.0 * d - 1.0
        with np.errstate(divide="ignore", invalid="ignore"):
            z = 2.0 * f * n / ((f - n) * z_ndc - (f + n))
        z = np.where(d < 1.0, z, np.nan)  # the cleared depth: background
    elif kind == "distance":
        with np.errstate(invalid="ignore"):
            z = -d / np.linalg.norm(rays, axis=-1)
    else:
        raise ValueError(f"depth_kind must be one of {', '.join(DEPTH_KINDS)}, got {kind!r}")
    with np.errstate(invalid="ignore"):
        covered = np.isfinite(z) & (z < 0) & (-z < camera.far)
    points = rays * np.where(covered, -z, 0.0)[..., None]
    return np.where(covered[..., None], points, 0.0), covered


def eye_normals(raw: np.ndarray, encoding: str, space: str, camera: Camera,
                covered: np.ndarray) -> np.ndarray:
    """(H, W, 3) unit eye-space normals (zero where there is none) from the file's."""
    v = np.asarray(raw, dtype=np.float64)
    if encoding == "unsigned":
        v = 2.0 * v - 1.0
    elif encoding == "octahedral":
        v = _octahedral(v[..., :2])
    elif encoding != "signed":
        raise ValueError(f"normal_encoding must be one of {', '.join(NORMAL_ENCODINGS)}, "
                         f"got {encoding!r}")
    if space == "world":
        v = v @ camera.view()[:3, :3].T
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = covered[..., None] & np.isfinite(length) & (length > 1e-6)
    return np.where(ok, v / np.where(ok, length, 1.0), 0.0)


def _camera(table, where: str) -> Camera:
    if not isinstance(table, dict):
        raise SceneError(f"{where}: a frame needs a [camera] table (eye, target, up, fov, "
                         "near, far, or world_to_camera)")
    table = dict(table)
    matrix = table.pop("world_to_camera", None)
    if matrix is not None:
        m = np.asarray(matrix, dtype=np.float64) if isinstance(matrix, list) else None
        if m is None or m.shape != (4, 4) or not np.isfinite(m).all():
            raise SceneError(f"{where}.world_to_camera: expected 4 rows of 4 numbers")
        to_world = np.linalg.inv(m)
        eye, forward, up = to_world[:3, 3], -to_world[:3, 2], to_world[:3, 1]
        for key in ("eye", "target", "up"):
            if key in table:
                raise SceneError(f"{where}: '{key}' and 'world_to_camera' both given")
        table.update(eye=list(eye), target=list(eye + forward / np.linalg.norm(forward)),
                     up=list(up))
    return camera_from_table(table, where)


_FRAME_SPEC = {
    "file": (check_text, None),
    "depth": (check_text, DEFAULTS["depth"]),
    "depth_kind": (check_choice(DEPTH_KINDS), DEFAULTS["depth_kind"]),
    "normal": (check_text, DEFAULTS["normal"]),
    "normal_space": (check_choice(NORMAL_SPACES), DEFAULTS["normal_space"]),
    "normal_encoding": (check_choice(NORMAL_ENCODINGS), DEFAULTS["normal_encoding"]),
    "ao": (check_text, DEFAULTS["ao"]),
    "ao_radius": (check_positive, None),
    "color": (check_text, DEFAULTS["color"]),
}


def load_frame(path: Path | str) -> ReplayFrame:
    """The frame ``path`` names (see the module's docstring); SceneError, one line, if it
    cannot be used."""
    path = Path(path)
    if not path.is_file():
        raise SceneError(f"{path}: no such frame file")
    suffix = path.suffix.lower()
    if suffix == ".npz":
        return _npz_frame(path)
    if suffix == ".exr":  # its camera is in the frame TOML beside it, when there is one
        beside = path.with_suffix(".toml")
        if beside.is_file() and is_frame(beside):
            return load_frame(beside)
        raise SceneError(f"{path}: an EXR holds no camera (Blender writes none) and there is "
                         f"no frame TOML beside it ({beside.name}): give one with [frame] "
                         "file = and a [camera] table (inspector/blender_frame.py writes "
                         "both from Blender)")
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SceneError(f"{path}: not valid TOML ({exc})") from None
    for key in data:
        if key not in ("frame", "camera"):
            raise SceneError(f"{path.name}: unknown key '{key}' (expected one of: frame, "
                             "camera)")
    spec = check_table(data.get("frame"), _FRAME_SPEC, f"{path.name}: frame")
    if spec["file"] is None:
        raise SceneError(f"{path.name}: frame: missing key 'file'")
    image = path.parent / spec["file"]
    if not image.is_file():
        raise SceneError(f"{path.name}: frame.file: no such file {image}")
    if image.suffix.lower() == ".npz":
        return _npz_frame(image, path.name)
    channels = _exr_channels(image)
    depth = _vector(channels, spec["depth"], 1, image, "depth")[..., 0]
    h, w = depth.shape
    camera = _camera(data.get("camera"), f"{path.name}: camera")
    notes = []
    points, covered = eye_points(depth, spec["depth_kind"], camera)
    count = 2 if spec["normal_encoding"] == "octahedral" else 3
    normals = eye_normals(_vector(channels, spec["normal"], count, image, "normal"),
                          spec["normal_encoding"], spec["normal_space"], camera, covered)
    color = None
    try:
        color = np.clip(_vector(channels, spec["color"], 3, image, "colour"), 0.0, 1.0)
    except SceneError:
        notes.append(f"no colour channels '{spec['color']}': the diffuse picture is grey")
    if color is not None and not (color[covered] > 1e-3).any():
        notes.append(f"the colour channels '{spec['color']}' are black (a render with no "
                     "light): the diffuse picture is grey")
        color = None
    truth = None
    if any(n.startswith(spec["ao"] + ".") or n == spec["ao"] for n in channels):
        ao = _vector(channels, spec["ao"], 3, image, "AO") if spec["ao"] not in channels \
            else channels[spec["ao"]][..., None]
        truth = np.where(covered, np.clip(ao[..., 0], 0.0, 1.0), 1.0).astype(np.float32)
        if spec["ao_radius"] is None:
            raise SceneError(f"{path.name}: frame: the file has an AO pass ('{spec['ao']}'): "
                             "say the distance it was made with (ao_radius)")
    else:
        notes.append(f"no AO pass '{spec['ao']}' in {image.name}: the truth is absent "
                     "(the converged references still work)")
    notes.append("replayed frame: no triangles, so the ray-traced truth is the file's AO "
                 "pass and silhouettes from material ids are unavailable")
    projection = perspective(camera.fov, w / h, camera.near, camera.far)
    capture = Capture(position=points.astype(np.float32), normal=normals.astype(np.float32),
                      projection=projection, diffuse=color)
    return ReplayFrame(path.stem, path, capture, camera, truth, spec["ao_radius"], notes)


def _npz_frame(path: Path, shown: str | None = None) -> ReplayFrame:
    """``render --npz`` output: its g-buffer and projection (and camera, when written)."""
    try:
        capture = Capture.from_npz(path)
    except (ValueError, OSError) as exc:
        raise SceneError(f"{shown or path}: {exc}") from None
    with np.load(path) as data:
        camera = _npz_camera(data, capture)
        truth = np.asarray(data["truth"], np.float32) if "truth" in data.files else None
        radius = float(data["radius"]) if "radius" in data.files else None
    notes = ["replayed frame: no triangles, so the ray-traced truth is the npz's 'truth' "
             "(render --truth) and silhouettes are unavailable"]
    if truth is None:
        notes.append("no 'truth' array in the npz: the truth is absent")
    return ReplayFrame(path.stem, path, capture, camera, truth, radius, notes)


def _npz_camera(data, capture: Capture) -> Camera:
    if "camera" in data.files:
        c = np.asarray(data["camera"], dtype=np.float64)
        return Camera(eye=tuple(c[0:3]), target=tuple(c[3:6]), up=tuple(c[6:9]),
                      fov=float(c[9]), near=float(c[10]), far=float(c[11]))
    # no camera written (older files): the projection's own near, far and fov, looking
    # down -z from the origin (eye space is then world space)
    p = capture.projection
    fov = math.degrees(2.0 * math.atan(1.0 / p[1, 1]))
    a, b = p[2, 2], p[2, 3]
    near, far = b / (a - 1.0), b / (a + 1.0)
    return Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), fov=fov, near=near, far=far)
