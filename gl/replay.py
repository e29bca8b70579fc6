"""A frame from another renderer, replayed: its depth, normals and camera become the
g-buffer every technique runs on, and its own AO pass (when it has one) is the truth.

A frame is a frame TOML that points at an OpenEXR file (Blender's multilayer EXR needs no
description of its channels) or at an ``.npz`` of ``render --npz`` and says how to read it
(an EXR holds no camera: given alone, the TOML of the same name beside it is read), or the
``.npz`` itself::

    [frame]
    preset = "blender"           # optional: an engine's conventions (PRESETS)
    file = "shot.exr"            # relative to the TOML (or depth_file, normal_file: PNGs)
    depth = "ViewLayer.Depth.Z"  # channel names; Blender's are the defaults
    depth_kind = "view_z"        # view_z | eye_z | distance | ndc | reversed_z | linear01 |
                                 # log (gl/conventions.py)
    infinite_far = false         # ndc and reversed_z with the far plane at infinity
    log_constant = 0.354         # log: three.js' logDepthBufFC (default 2 / log2(far + 1))
    origin = "top-left"          # or "bottom-left": the first row is the bottom
    units = "m"                  # or "cm", "mm": the file's and the camera's lengths
    normal = "ViewLayer.Normal"  # its .X .Y .Z (or .R .G .B; .X .Y for two channels)
    normal_space = "world"       # world | view
    normal_encoding = "signed"   # signed | unsigned | octahedral | octahedral01 |
                                 # spheremap | stereographic (the last two: view space)
    ao = "ViewLayer.AO"          # optional: the other renderer's AO, the truth
    ao_radius = 0.1              # the AO distance it was made with
    color = "ViewLayer.Combined" # optional: shown as the diffuse picture
    [camera]                     # a scene's camera keys, or world_to_camera (4x4 rows);
    projection = [[...], ...]    # optional: the frame's own 4x4 (OpenGL clip convention)
    fov_axis = "vertical"        # or "horizontal": fov spans the image's width
    view_forward = "-z"          # or "+z": a left-handed view space (Unity's camera, Unreal)

Conventions otherwise: the camera's vertical field of view spans the image's height and
its aspect is the image's; a pixel's depth is taken at its centre. Eye space is OpenGL's
(gl/camera.py). A pixel whose depth is not finite, not in front of the camera or at least
``far`` (Blender writes 1e10), or the hardware kinds' cleared value, is background. Every
part of a multi-part EXR is read (a channel whose name an earlier part holds is
"<part>.<channel>").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import tomllib

from .camera import Camera, perspective
from .capture import Capture
from .conventions import (
    DEPTH_KINDS,
    NORMAL_ENCODINGS,
    VIEW_ENCODINGS,
    channels_of,
    check_projection,
    decode_normals,
    depth_step,
    eye_points_at,
    eye_rays,
    is_orthographic,
    perspective_from_horizontal,
    view_distance,
)
from .depth_normals import RECONSTRUCTIONS, rebuilt_normals
from .frame_check import Figures, FrameCheck, check, figures
from .scene.assets import SceneError
from .scene.loading import (
    camera_from_table,
    check_bool,
    check_choice,
    check_positive,
    check_table,
    check_text,
)
from .scene.model import Scene

FRAME_SUFFIXES = (".exr", ".npz")
FROM_DEPTH = "from_depth"  # normal = "from_depth": no normal buffer, rebuilt from the depth
NORMAL_SPACES = ("world", "view")
ORIGINS = ("top-left", "bottom-left")
FOV_AXES = ("vertical", "horizontal")
VIEW_FORWARDS = ("-z", "+z")
DEFAULT_RADIUS = 0.1  # the techniques' default radius, where the frame gives none
UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}  # the file's length unit, in metres
# [frame] preset = NAME: the conventions an engine's buffers are written in, for the keys
# the frame does not give (docs/pages/frame-files.md: what each engine writes, and how to
# export a frame from it). A wrong guess is caught by the frame check, which names the fix.
PRESETS: dict[str, dict[str, object]] = {
    # the Depth pass (view z), the Normal pass (world, signed): inspector/blender_frame.py
    "blender": {"depth_kind": "view_z", "normal_space": "world", "normal_encoding": "signed"},
    # _CameraDepthTexture (reversed on D3D11/12, Vulkan, Metal: UNITY_REVERSED_Z) and the
    # normals of _CameraDepthNormalsTexture (EncodeViewNormalStereo, view space)
    "unity-builtin": {"depth_kind": "reversed_z", "normal_space": "view",
                      "normal_encoding": "stereographic"},
    # _CameraDepthTexture and _CameraNormalsTexture (world space since URP 10)
    "unity-urp": {"depth_kind": "reversed_z", "normal_space": "world",
                  "normal_encoding": "signed"},
    # the depth buffer and the normal AOV (world space)
    "unity-hdrp": {"depth_kind": "reversed_z", "normal_space": "world",
                   "normal_encoding": "signed"},
    # SceneDepth (linear, along the view axis, in centimetres); its world normals are in a
    # left-handed Z-up world: rebuilt from the depth unless the frame names a normal
    "unreal": {"depth_kind": "view_z", "units": "cm", "normal": "from_depth"},
    # DEPTH (reversed since 4.3) and hint_normal_roughness_texture (view space, 0.5 n + 0.5)
    "godot4": {"depth_kind": "reversed_z", "normal_space": "view",
               "normal_encoding": "unsigned"},
    # a DepthTexture (forward; "log" with logarithmicDepthBuffer), MeshNormalMaterial's
    # packNormalToRGB (view space), read back by readRenderTargetPixels: bottom row first
    "threejs": {"depth_kind": "ndc", "normal_space": "view", "normal_encoding": "unsigned",
                "origin": "bottom-left"},
}
BLENDER_LAYER = "ViewLayer"
DEFAULTS = {"depth": f"{BLENDER_LAYER}.Depth.Z", "depth_kind": "view_z",
            "normal": f"{BLENDER_LAYER}.Normal", "normal_space": "world",
            "normal_encoding": "signed", "ao": f"{BLENDER_LAYER}.AO",
            "color": f"{BLENDER_LAYER}.Combined", "origin": "top-left"}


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
    check: FrameCheck | None = None  # its self-consistency (gl/frame_check.py)

    @property
    def size(self) -> tuple[int, int]:
        return self.capture.size

    @property
    def problem(self) -> str | None:
        """The frame check's one line when the frame does not hold together, else None."""
        return None if self.check is None else self.check.problem


def frame_scene(frame: ReplayFrame) -> Scene:
    """The scene a replayed frame is shown as: its camera, its notes, no objects (the
    pipeline replays its g-buffer: ``Scene.replay``)."""
    notes = ([f"frame check: {frame.problem}"] if frame.problem else []) + list(frame.notes)
    return Scene(camera=frame.camera, objects=[], name=frame.name, path=frame.path,
                 notes=notes, replay=frame, radius=frame.truth_radius)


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
            out: dict[str, np.ndarray] = {}
            for part in exr.parts:  # every part (a multi-part file's AOVs), by its name
                for name, c in part.channels.items():
                    key = name if name not in out else f"{part.name()}.{name}"
                    out[key] = np.asarray(c.pixels)  # as stored: half, float or uint
            return out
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
    if name in channels and np.ndim(channels[name]) == 3 and channels[name].shape[2] >= count:
        return channels[name][..., :count]  # an npz's (H, W, 3) array
    for suffixes in ("XYZ", "RGB", "UVW"):
        names = [f"{name}.{s}" for s in suffixes[:count]]
        if all(n in channels for n in names):
            return np.stack([channels[n] for n in names], axis=-1)
    raise SceneError(f"{path}: no channels '{name}.X/.Y{'/.Z' if count > 2 else ''}' (or "
                     f"'.R/.G{'/.B' if count > 2 else ''}') for the {what} (has: "
                     f"{', '.join(sorted(channels))})")


def eye_points(depth: np.ndarray, kind: str, camera: Camera, *,
               projection: np.ndarray | None = None, infinite_far: bool = False,
               log_c: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(H, W, 3) eye-space points from a depth image of ``kind`` (gl/conventions.py), and
    where they are (not background). ``projection``: the frame's own matrix (else the
    camera's perspective over the image)."""
    h, w = depth.shape
    if projection is None:
        projection = perspective(camera.fov, w / h, camera.near, camera.far)
    rays = eye_rays(projection, (w, h))
    distance = view_distance(depth, kind, camera.near, camera.far, infinite_far=infinite_far,
                             log_c=log_c, projection=projection,
                             ray_length=np.linalg.norm(rays, axis=-1))
    with np.errstate(invalid="ignore"):
        covered = np.isfinite(distance) & (distance > 0) & (distance < camera.far)
    points = eye_points_at(projection, (w, h), np.where(covered, distance, 1.0))
    return np.where(covered[..., None], points, 0.0), covered


def eye_normals(raw: np.ndarray, encoding: str, space: str, camera: Camera,
                covered: np.ndarray, view_forward: str = "-z",
                world_to_view: np.ndarray | None = None) -> np.ndarray:
    """(H, W, 3) unit eye-space normals (zero where there is none) from the file's."""
    v = decode_normals(raw, encoding)
    if space == "world":
        rotation = camera.view()[:3, :3] if world_to_view is None else world_to_view
        v = v @ np.asarray(rotation, dtype=np.float64).T
    elif view_forward == "+z":  # a left-handed view space (Unity's camera, Unreal): z flips
        v = v * np.array([1.0, 1.0, -1.0])
    length = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = covered[..., None] & np.isfinite(length) & (length > 1e-6)
    return np.where(ok, v / np.where(ok, length, 1.0), 0.0)


@dataclass(frozen=True)
class FrameCamera:
    """A frame's camera as the project's (``camera``), with the frame's own projection
    matrix (None: the camera's perspective over the image) and its view space's forward
    axis."""

    camera: Camera
    projection: np.ndarray | None
    view_forward: str
    # world_to_camera's rotation as given (OpenGL's view space), which a left-handed world
    # (Unity's, Unreal's) makes a reflection no eye/target/up can hold: world normals go
    # through it; None: the camera's own
    world_to_view: np.ndarray | None = None


def _matrix(value, where: str) -> np.ndarray:
    m = np.asarray(value, dtype=np.float64) if isinstance(value, list) else None
    try:
        ok = m is not None and m.shape == (4, 4) and np.isfinite(m).all()
    except TypeError:
        ok = False
    if not ok:
        raise SceneError(f"{where}: expected 4 rows of 4 numbers")
    return m


def _camera(table, where: str, size: tuple[int, int]) -> FrameCamera:
    """The [camera] table: a scene's camera keys or ``world_to_camera`` (4x4 rows), and
    the frame's own: ``projection`` (4x4 rows, OpenGL's clip convention: any perspective
    matrix, jittered and off-centre included), ``fov_axis`` (vertical | horizontal),
    ``view_forward`` (-z | +z: a left-handed view space, Unity's camera and Unreal's)."""
    if not isinstance(table, dict):
        raise SceneError(f"{where}: a frame needs a [camera] table (eye, target, up, fov, "
                         "near, far, or world_to_camera)")
    table = dict(table)
    forward = check_choice(VIEW_FORWARDS)(table.pop("view_forward", "-z"),
                                          f"{where}.view_forward")
    axis = check_choice(FOV_AXES)(table.pop("fov_axis", "vertical"), f"{where}.fov_axis")
    projection = table.pop("projection", None)
    if projection is not None:
        projection = _matrix(projection, f"{where}.projection")
        try:
            check_projection(projection)
        except ValueError as exc:
            raise SceneError(f"{where}.projection: {exc}") from None
        if is_orthographic(projection):
            raise SceneError(f"{where}.projection: an orthographic projection (its w row "
                             "is (0, 0, 0, 1)): the techniques' view vectors assume a "
                             "perspective camera, and orthographic frames are not replayed yet")
        if "fov" in table:
            raise SceneError(f"{where}: 'fov' and 'projection' both given (the matrix holds "
                             "the field of view)")
    elif axis == "horizontal" and "fov" in table:
        table["fov"] = perspective_from_horizontal(float(table["fov"]), size[0] / size[1])
    matrix = table.pop("world_to_camera", None)
    rotation = None
    if matrix is not None:
        m = _matrix(matrix, f"{where}.world_to_camera")
        if forward == "+z":  # to OpenGL's view space, the camera looking down -z
            m = np.diag([1.0, 1.0, -1.0, 1.0]) @ m
        rotation = m[:3, :3]
        if abs(abs(np.linalg.det(rotation)) - 1.0) > 1e-3:
            raise SceneError(f"{where}.world_to_camera: its 3x3 part is not a rotation (or a "
                             f"reflection): determinant {np.linalg.det(rotation):.4g}")
        to_world = np.linalg.inv(m)
        eye, ahead, up = to_world[:3, 3], -to_world[:3, 2], to_world[:3, 1]
        for key in ("eye", "target", "up"):
            if key in table:
                raise SceneError(f"{where}: '{key}' and 'world_to_camera' both given")
        table.update(eye=list(eye), target=list(eye + ahead / np.linalg.norm(ahead)),
                     up=list(up))
    return FrameCamera(camera_from_table(table, where), projection, forward, rotation)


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
    "origin": (check_choice(ORIGINS), DEFAULTS["origin"]),
    "infinite_far": (check_bool, False),
    "units": (check_choice(tuple(UNITS)), "m"),
    "depth_file": (check_text, None),
    "depth_scale": (check_positive, 1.0),
    "normal_file": (check_text, None),
    "normal_reconstruction": (check_choice(RECONSTRUCTIONS), "best_of_neighbours"),
    "log_constant": (check_positive, None),
}


@dataclass
class Decoded:
    """A frame's g-buffer as its declaration reads it: eye-space points and normals, and
    the covered pixels."""

    position: np.ndarray
    normal: np.ndarray
    covered: np.ndarray


def decode(depth: np.ndarray, raw_normal: np.ndarray | None, spec: dict,
           view: FrameCamera) -> Decoded:
    """The g-buffer of a frame's depth and normals (as the file holds them, top row
    first) read by the [frame] keys ``spec`` (depth_kind, infinite_far, log_constant,
    normal_encoding, normal_space, normal_reconstruction) and its camera ``view``.
    ``raw_normal`` None: the normals are rebuilt from the depth."""
    camera = view.camera
    kind = spec["depth_kind"]
    if kind == "eye_z" and view.view_forward == "+z":
        kind = "view_z"  # the eye's z in a view space looking down +z is the distance
    points, covered = eye_points(depth, kind, camera, projection=view.projection,
                                 infinite_far=spec["infinite_far"], log_c=spec["log_constant"])
    if raw_normal is None:
        normals = rebuilt_normals(points, spec["normal_reconstruction"])
    else:
        normals = eye_normals(raw_normal, spec["normal_encoding"], spec["normal_space"],
                              camera, covered, view.view_forward, view.world_to_view)
    return Decoded(points, normals, covered)


PRECISION_SHARE = 0.01  # a depth step above this share of the AO radius is said


def precision_note(depth: np.ndarray, covered: np.ndarray, spec: dict, camera: Camera,
                   step: float | None = None) -> str | None:
    """One line when the stored depth cannot tell apart what the techniques compare: its
    step (the next value its format holds, through the decoding) at the median covered
    pixel above PRECISION_SHARE of the AO radius (the file's, else the default 0.1 of the
    scene's units); None otherwise."""
    if not covered.any():
        return None
    values = depth[covered]
    kind = spec["depth_kind"]
    steps = depth_step(values, kind, camera.near, camera.far, step=step,
                       infinite_far=spec["infinite_far"], log_c=spec["log_constant"])
    steps = steps[np.isfinite(steps)]
    if not steps.size:
        return None
    median = float(np.median(steps))
    radius = spec["ao_radius"] or DEFAULT_RADIUS
    if median <= PRECISION_SHARE * radius:
        return None
    stored = "a 16-bit picture" if step is not None else f"{np.dtype(depth.dtype).name}"
    fix = ("store it as 32-bit floats" if depth.dtype == np.float16 else
           "a larger near plane, depth_kind = \"reversed_z\" in floats, or a linear depth"
           if kind in ("ndc", "log") else "store it with a finer step")
    return (f"the depth ({kind}, {stored}) tells apart {median:.3g} along the view axis at "
            f"the median pixel, {100 * median / radius:.0f} % of the AO radius {radius:g}: "
            f"samples nearer each other than that compare wrongly; {fix}")


def _figures(d: Decoded, camera: Camera, rebuilt: bool) -> Figures:
    return figures(d.position, None if rebuilt else d.normal, d.covered, camera.near,
                   camera.far)


def check_decoded(depth: np.ndarray, raw_normal: np.ndarray | None, spec: dict,
                  view: FrameCamera, decoded: Decoded) -> FrameCheck:
    """The frame as declared checked (gl/frame_check.py), against the readings a wrong
    declaration would have needed: another depth kind (of those its values' range allows),
    the far plane finite or infinite, the other row order, and for stored normals the other
    space, sign and handedness."""
    rebuilt = raw_normal is None
    camera = view.camera

    def reading(changes: dict | None = None, *, flip: bool = False, forward: str | None = None):
        def run() -> Figures:
            d, n = (depth[::-1], None if rebuilt else raw_normal[::-1]) if flip else \
                (depth, raw_normal)
            v = view if forward is None else FrameCamera(camera, view.projection, forward,
                                                         view.world_to_view)
            return _figures(decode(d, n, {**spec, **(changes or {})}, v), camera, rebuilt)
        return run

    alternatives = {}
    values = depth[np.isfinite(depth)]
    unit = values.size > 0 and values.min() >= 0.0 and values.max() <= 1.0
    for kind in (("ndc", "reversed_z", "linear01", "log") if unit else
                 ("view_z", "eye_z", "distance")):
        if kind != spec["depth_kind"]:
            alternatives[f'depth_kind = "{kind}"'] = reading({"depth_kind": kind})
    if spec["depth_kind"] in ("ndc", "reversed_z"):
        other = not spec["infinite_far"]
        alternatives[f"infinite_far = {str(other).lower()}"] = reading({"infinite_far": other})
    other_origin = "top-left" if spec["origin"] == "bottom-left" else "bottom-left"
    alternatives[f'origin = "{other_origin}"'] = reading(flip=True)
    if not rebuilt:
        encoding, space = spec["normal_encoding"], spec["normal_space"]
        if encoding not in VIEW_ENCODINGS:
            other_space = "view" if space == "world" else "world"
            alternatives[f'normal_space = "{other_space}"'] = reading({"normal_space": other_space})
        if encoding in ("signed", "unsigned"):
            other_sign = "unsigned" if encoding == "signed" else "signed"
            alternatives[f'normal_encoding = "{other_sign}"'] = \
                reading({"normal_encoding": other_sign})
        other_forward = "+z" if view.view_forward == "-z" else "-z"
        alternatives[f'[camera] view_forward = "{other_forward}"'] = \
            reading(forward=other_forward)
    return check(_figures(decoded, camera, rebuilt), alternatives, "depth")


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
    given = data.get("frame")
    if isinstance(given, dict) and "preset" in given:
        given = dict(given)
        preset = check_choice(tuple(PRESETS))(given.pop("preset"), f"{path.name}: frame.preset")
        given = {**PRESETS[preset], **given}  # the frame's own keys over the engine's
        data = {**data, "frame": given}
    spec = check_table(given, _FRAME_SPEC, f"{path.name}: frame")
    if spec["file"] is None and spec["depth_file"] is None:
        raise SceneError(f"{path.name}: frame: missing key 'file' (or 'depth_file')")
    channels: dict[str, np.ndarray] = {}
    image = path
    picture_step = None
    if spec["file"] is not None:
        image = path.parent / spec["file"]
        if not image.is_file():
            raise SceneError(f"{path.name}: frame.file: no such file {image}")
        if image.suffix.lower() == ".npz":
            channels = _npz_arrays(image)
            if "depth" not in given and spec["depth_file"] is None:
                return _npz_frame(image, path.name)  # render --npz's: no names needed
        else:
            channels = _exr_channels(image)
    for key, what in (("depth_file", "depth"), ("normal_file", "normal")):
        if spec[key] is not None:  # a picture of its own: a 16-bit PNG depth, normals
            picture = path.parent / spec[key]
            values = _picture(picture, path.name, key)
            if what == "depth":
                channels[key] = values[..., 0] * spec["depth_scale"]
                if values.dtype.kind in "ui":  # one integer step of it
                    picture_step = spec["depth_scale"]
            else:
                channels[key] = values[..., :3] / float(np.iinfo(values.dtype).max) \
                    if values.dtype.kind in "ui" else values[..., :3]
            spec[what] = key
    if spec["normal_file"] is not None and "normal_encoding" not in data["frame"]:
        spec["normal_encoding"] = "unsigned"  # a picture's normals: 0.5 n + 0.5
    encoding = spec["normal_encoding"]
    if encoding in VIEW_ENCODINGS:
        if "normal_space" in data["frame"] and spec["normal_space"] != "view":
            raise SceneError(f"{path.name}: frame: normal_encoding '{encoding}' holds view-space "
                             "normals (normal_space = \"view\")")
        spec["normal_space"] = "view"
    if spec["origin"] == "bottom-left":  # glReadPixels' and three.js' row order
        channels = {name: np.ascontiguousarray(c[::-1]) for name, c in channels.items()}
    depth = _vector(channels, spec["depth"], 1, image, "depth")[..., 0]
    h, w = depth.shape
    view = _camera(data.get("camera"), f"{path.name}: camera", (w, h))
    camera = view.camera
    notes = []
    raw_normal = None if spec["normal"] == FROM_DEPTH else \
        _vector(channels, spec["normal"], channels_of(encoding), image, "normal")
    decoded = decode(depth, raw_normal, spec, view)
    points, covered, normals = decoded.position, decoded.covered, decoded.normal
    consistency = check_decoded(depth, raw_normal, spec, view, decoded)
    if raw_normal is None:
        notes.append(f"normals rebuilt from the depth ({spec['normal_reconstruction']})")
    note = precision_note(depth, covered, spec, camera, picture_step)
    if note:
        notes.insert(0, note)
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
    projection = view.projection if view.projection is not None else \
        perspective(camera.fov, w / h, camera.near, camera.far)
    radius = spec["ao_radius"]
    scale = UNITS[spec["units"]]
    if scale != 1.0:  # every length in the file's units (Unreal's centimetres) to metres
        points, radius = points * scale, None if radius is None else radius * scale
        camera = replace(camera, eye=tuple(scale * np.asarray(camera.eye)),
                         target=tuple(scale * np.asarray(camera.target)),
                         near=camera.near * scale, far=camera.far * scale, orbit_about=None)
        projection = np.array(projection, dtype=np.float64)
        projection[:, 3] *= scale  # the same clip coordinates of the scaled points
        notes.append(f"lengths in {spec['units']}: read as metres (x {scale:g})")
    capture = Capture(position=points.astype(np.float32), normal=normals.astype(np.float32),
                      projection=projection, diffuse=color)
    return ReplayFrame(path.stem, path, capture, camera, truth, radius, notes, consistency)


def _npz_arrays(path: Path) -> dict[str, np.ndarray]:
    """An npz's numeric arrays by name (the user's own depth and normals: the frame TOML
    names them)."""
    try:
        with np.load(path) as data:
            return {name: np.asarray(data[name]) for name in data.files
                    if data[name].dtype.kind in "fiub" and data[name].ndim in (2, 3)}
    except (ValueError, OSError) as exc:
        raise SceneError(f"{path}: not a readable npz file ({exc})") from None


def _picture(path: Path, shown: str, key: str) -> np.ndarray:
    """(H, W, C) of an image file as stored (a 16-bit PNG's integers kept)."""
    from PIL import Image, UnidentifiedImageError

    if not path.is_file():
        raise SceneError(f"{shown}: frame.{key}: no such file {path}")
    try:
        with Image.open(path) as image:
            values = np.asarray(image)
    except (UnidentifiedImageError, OSError) as exc:
        raise SceneError(f"{shown}: frame.{key}: not a readable image ({exc})") from None
    if values.dtype == np.int32:  # PIL's mode "I" of a 16-bit PNG
        values = values.astype(np.uint16)
    return values[..., None] if values.ndim == 2 else values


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
