"""A perspective camera, with matrices in float64.

Eye space is OpenGL's: the camera at the origin looking down -z, +y up. Visible points
have z < 0. ``projection`` maps eye space to clip space as clip = P @ (x, y, z, 1).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np


def _normalized(v: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(v)
    if not np.isfinite(length) or length == 0.0:
        raise ValueError(f"cannot normalise the vector {v.tolist()}")
    return v / length


def look_at(eye: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """World-to-eye matrix (4, 4), float64."""
    eye = np.asarray(eye, dtype=np.float64)
    forward = _normalized(np.asarray(target, dtype=np.float64) - eye)
    side = np.cross(forward, np.asarray(up, dtype=np.float64))
    if np.linalg.norm(side) < 1e-12:
        raise ValueError("camera 'up' is parallel to the view direction")
    side = _normalized(side)
    true_up = np.cross(side, forward)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """OpenGL perspective projection (4, 4), float64; fov is vertical, in degrees."""
    f = 1.0 / np.tan(np.radians(fov_y_degrees) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0] = f / aspect
    proj[1, 1] = f
    proj[2, 2] = (far + near) / (near - far)
    proj[2, 3] = 2.0 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj


def perspective_terms(projection: np.ndarray) -> tuple[float, float, float, float]:
    """(P00, P02, P11, P12): the only entries of a perspective projection that give clip
    x and y; clip w = -z. Anything else (orthographic, oblique) is refused, not ignored."""
    p = np.asarray(projection, dtype=np.float64)
    zero = [p[0, 1], p[0, 3], p[1, 0], p[1, 3], p[3, 0], p[3, 1], p[3, 3]]
    if p.shape != (4, 4) or any(v != 0 for v in zero) or p[3, 2] != -1:
        raise ValueError("SSAO needs a perspective projection (clip w = -z)")
    return float(p[0, 0]), float(p[0, 2]), float(p[1, 1]), float(p[1, 2])


# Orbiting stops this many degrees short of straight above or below the target.
MAX_ELEVATION = 89.0
# An orbit camera's wheel: what one notch of the wheel adds to the radius, in scene units
# (the CS5625 framework adds Java's units to scroll, 3 a notch with the usual settings).
ORBIT_UNITS_PER_NOTCH = 3.0


@dataclass(frozen=True)
class Orbit:
    """An orbit camera's place about its target, as the CS5625 framework keeps it
    (SSAOSceneController): the eye is the rotation about +y by ``longitude`` times the
    rotation about +x by ``latitude`` (degrees) applied to (0, 0, ``radius``). A drag
    turns both by a degree a pixel, the latitude kept within MAX_ELEVATION; the wheel adds
    its units to the radius."""

    radius: float
    longitude: float
    latitude: float

    def __post_init__(self) -> None:
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"orbit radius must be a positive number, got {self.radius}")
        if not (np.isfinite(self.longitude) and abs(self.latitude) <= 90.0):
            raise ValueError("orbit needs a finite longitude and a latitude from -90 to 90 "
                             f"degrees, got {self.longitude}, {self.latitude}")

    def offset(self) -> np.ndarray:
        """(3,) float64: the eye's position relative to the target."""
        lon, lat = np.radians(self.longitude), np.radians(self.latitude)
        about_y = np.array([[np.cos(lon), 0.0, np.sin(lon)], [0.0, 1.0, 0.0],
                            [-np.sin(lon), 0.0, np.cos(lon)]])
        about_x = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(lat), -np.sin(lat)],
                            [0.0, np.sin(lat), np.cos(lat)]])
        return about_y @ about_x @ np.array([0.0, 0.0, self.radius])

    def dragged(self, dx: float, dy: float) -> Orbit:
        """A drag of (dx, dy) widget pixels, as the framework turns it: the longitude
        down by dx (wrapped to [0, 360]), the latitude down by dy unless that passes
        MAX_ELEVATION, where it stays at MAX_ELEVATION on its own side."""
        longitude = self.longitude - dx
        if longitude > 360.0:
            longitude -= 360.0
        elif longitude < 0.0:
            longitude += 360.0
        latitude = self.latitude - dy
        if abs(latitude) > MAX_ELEVATION:
            latitude = MAX_ELEVATION * float(np.sign(self.latitude) or 1.0)
        return replace(self, longitude=longitude, latitude=latitude)


@dataclass(frozen=True)
class Camera:
    """``orbit``: an orbit camera's place about its target (the eye is then where it puts
    it); None for a free camera. A camera whose eye is set otherwise (--eye) is free."""

    eye: tuple[float, float, float] = (3.0, 2.0, 3.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov: float = 45.0
    near: float = 0.05
    far: float = 100.0
    orbit_about: Orbit | None = None

    def __post_init__(self) -> None:
        if not 0.0 < self.fov < 180.0:
            raise ValueError(f"camera fov must be between 0 and 180 degrees, got {self.fov}")
        if not (0.0 < self.near < self.far) or not np.isfinite(self.far):
            raise ValueError(
                f"camera needs 0 < near < far (finite), got near={self.near}, far={self.far}"
            )
        look_at(np.array(self.eye), np.array(self.target), np.array(self.up))
        if self.orbit_about is not None:
            placed = np.asarray(self.target, dtype=np.float64) + self.orbit_about.offset()
            if not np.allclose(placed, self.eye, rtol=0.0,
                               atol=1e-9 * max(1.0, self.orbit_about.radius)):
                object.__setattr__(self, "orbit_about", None)  # moved by other means

    @classmethod
    def orbiting(cls, orbit: Orbit, target=(0.0, 0.0, 0.0), **lens) -> Camera:
        """An orbit camera about ``target`` (world +y up), with ``lens`` (fov, near,
        far)."""
        target = tuple(float(v) for v in target)
        eye = tuple(float(v) for v in np.asarray(target, dtype=np.float64) + orbit.offset())
        return cls(eye=eye, target=target, up=(0.0, 1.0, 0.0), orbit_about=orbit, **lens)

    def placed(self, orbit: Orbit) -> Camera:
        """This orbit camera at ``orbit`` about the same target."""
        eye = tuple(float(v) for v in np.asarray(self.target, dtype=np.float64) + orbit.offset())
        return replace(self, eye=eye, orbit_about=orbit)

    def view(self) -> np.ndarray:
        return look_at(np.array(self.eye), np.array(self.target), np.array(self.up))

    def projection(self, aspect: float) -> np.ndarray:
        return perspective(self.fov, aspect, self.near, self.far)

    # Interactive moves, used by the inspector's viewport. Each returns a new camera.
    def elevation(self) -> float:
        """Degrees of the eye above the target's horizontal plane (up is ``self.up``)."""
        offset = _normalized(np.array(self.eye) - np.array(self.target))
        return float(np.degrees(np.arcsin(np.clip(offset @ _normalized(np.array(self.up)),
                                                  -1.0, 1.0))))

    def orbit(self, yaw_degrees: float, pitch_degrees: float) -> Camera:
        """Turn the eye around the target: yaw about world up, pitch about the side axis,
        the elevation clamped to +-MAX_ELEVATION so that it never passes over a pole (where
        the view would flip upside down)."""
        target, up = np.array(self.target), _normalized(np.array(self.up))
        offset = _rotate(np.array(self.eye) - target, up, np.radians(yaw_degrees))
        side = np.cross(up, offset)
        if np.linalg.norm(side) > 1e-12:
            elevation = self.elevation()
            wanted = float(np.clip(elevation + pitch_degrees, -MAX_ELEVATION, MAX_ELEVATION))
            offset = _rotate(offset, _normalized(side), np.radians(elevation - wanted))
        return replace(self, eye=tuple(target + offset))

    def dolly(self, factor: float) -> Camera:
        """Move the eye towards (factor < 1) or away from (factor > 1) the target."""
        target = np.array(self.target)
        offset = (np.array(self.eye) - target) * factor
        if np.linalg.norm(offset) < self.near * 2:
            return self
        return replace(self, eye=tuple(target + offset))

    def zoom_toward(self, point, factor: float) -> Camera:
        """Move the eye and the target toward a world ``point`` (factor < 1) or away from it
        (factor > 1), scaling both about it: the point stays where it is on the screen, so
        the wheel walks into what is under the cursor (an interior) and the orbit's centre
        follows. Unchanged when the eye would come nearer the point than two near planes."""
        p = np.asarray(point, dtype=np.float64)
        eye = p + (np.array(self.eye) - p) * factor
        if np.linalg.norm(eye - p) < self.near * 2:
            return self
        target = p + (np.array(self.target) - p) * factor
        return replace(self, eye=tuple(eye), target=tuple(target))

    def as_toml(self) -> str:
        """The camera as a scene file's [camera] table (what Copy camera gives); an orbit
        camera as its orbit about its target."""
        def vector(v) -> str:
            return "[" + ", ".join(f"{float(x):.6g}" for x in v) + "]"

        lens = f"fov = {self.fov:.6g}\nnear = {self.near:.6g}\nfar = {self.far:.6g}\n"
        if self.orbit_about is not None:
            o = self.orbit_about
            return (f"[camera]\ntarget = {vector(self.target)}\norbit = {{ radius = "
                    f"{o.radius:.9g}, longitude = {o.longitude:.9g}, latitude = "
                    f"{o.latitude:.9g} }}\n" + lens)
        return (f"[camera]\neye = {vector(self.eye)}\ntarget = {vector(self.target)}\n"
                f"up = {vector(self.up)}\n" + lens)

    def pan(self, dx: float, dy: float) -> Camera:
        """Shift eye and target along the view plane; dx, dy in units of the target distance."""
        view = self.view()
        side, up = view[0, :3], view[1, :3]
        distance = np.linalg.norm(np.array(self.eye) - np.array(self.target))
        shift = (side * dx + up * dy) * distance
        return replace(
            self,
            eye=tuple(np.array(self.eye) + shift),
            target=tuple(np.array(self.target) + shift),
        )


def _rotate(v: np.ndarray, axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation of v about a unit axis."""
    c, s = np.cos(angle), np.sin(angle)
    return v * c + np.cross(axis, v) * s + axis * np.dot(axis, v) * (1.0 - c)
