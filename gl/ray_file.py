"""Your own rays: a ray set read from a file for the SSAO hemisphere pass, and the checks
it gets before the pass takes it (count, unit length, the +z hemisphere, uniformity).

A ray file is text, one ray a line as ``x y z`` (spaces, tabs and/or commas between the
numbers; blank lines and lines starting with ``#`` ignored), or a ``.npy`` file holding an
N x 3 numeric array. Anything else is refused with one line naming the file (and, for text,
the line). The rays are in the local frame whose +z is the surface normal (gl/rays.py).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, fields
from functools import cached_property
from pathlib import Path

import numpy as np

from gl.uniformity import uniformity

RAY_FILE_HELP = (
    "your own rays for the hemisphere pass: a text file with one 'x y z' a line (spaces "
    "and/or commas between the numbers, blank lines and # comments ignored) or a .npy file "
    "holding an N x 3 array"
)

UNIT_TOLERANCE = 1e-3  # |length - 1| allowed, relative to the unit length
UNIFORM_SIGMAS = 4.0  # mean z this many standard errors from 1/2, or chi-square this many
# spreads above its dof, and the set is called non-uniform
FULL_SPHERE_SHARE = 0.25  # this share of rays below the surface or more suggests a sphere

_SEPARATOR = re.compile(r"\s*,\s*|\s+")
_SHOWN = 60  # characters of an offending line shown in a message


class RayFileError(ValueError):
    """A ray file that cannot be read as N x 3 finite numbers; the message is one line
    naming the file."""


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def _os_reason(exc: OSError) -> str:
    return _one_line(exc.strerror or exc)


def _shown(text: str) -> str:
    text = text if len(text) <= _SHOWN else text[: _SHOWN - 3] + "..."
    return repr(text)


def read_rays(path: str | Path) -> np.ndarray:
    """The rays of a ray file as float64, shape (N, 3), N >= 1, every value finite; a
    ``.npy`` suffix (any case) reads a NumPy array, anything else reads text. Raises
    RayFileError otherwise."""
    path = Path(path)
    rays = _read_npy(path) if path.suffix.lower() == ".npy" else _read_text(path)
    if len(rays) == 0:
        raise RayFileError(f"{path}: no rays (the file is empty or holds only comments)")
    return rays


def _read_npy(path: Path) -> np.ndarray:
    try:
        array = np.load(path, allow_pickle=False)
    except OSError as exc:
        raise RayFileError(f"{path}: cannot read the file: {_os_reason(exc)}") from exc
    except (ValueError, EOFError) as exc:
        raise RayFileError(f"{path}: not a .npy array file: {_one_line(exc)}") from exc
    if not isinstance(array, np.ndarray):
        raise RayFileError(f"{path}: not a .npy array file")
    dtype = array.dtype
    if not (np.issubdtype(dtype, np.integer) or np.issubdtype(dtype, np.floating)):
        raise RayFileError(f"{path}: holds {dtype} values, not real numbers")
    if array.ndim != 2 or array.shape[1] != 3:
        shape = "x".join(str(n) for n in array.shape) or "scalar"
        raise RayFileError(f"{path}: holds an array of shape {shape}, not N x 3")
    rays = array.astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(rays).all(axis=1))
    if len(bad):
        row = int(bad[0])
        raise RayFileError(
            f"{path}: row {row} holds a value that is not finite ({rays[row].tolist()}); "
            f"{len(bad)} such row(s)"
        )
    return rays


def _read_text(path: Path) -> np.ndarray:
    try:
        with path.open(encoding="utf-8-sig") as file:
            text = file.read()
    except UnicodeDecodeError as exc:
        raise RayFileError(
            f"{path}: not a UTF-8 text file (byte {exc.start} cannot be decoded); "
            "a NumPy array needs the .npy suffix"
        ) from exc
    except OSError as exc:
        raise RayFileError(f"{path}: cannot read the file: {_os_reason(exc)}") from exc
    if "\x00" in text:
        raise RayFileError(
            f"{path}: not a text file (it holds NUL bytes); a NumPy array needs the .npy suffix"
        )
    rays: list[tuple[float, float, float]] = []
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = _SEPARATOR.split(stripped)
        where = f"{path}: line {number}"
        if "" in fields:
            raise RayFileError(f"{where}: an empty value between separators: {_shown(stripped)}")
        if len(fields) != 3:
            raise RayFileError(
                f"{where}: expected 3 numbers (x y z), got {len(fields)}: {_shown(stripped)}"
            )
        values = []
        for field in fields:
            try:
                value = float(field)
            except ValueError:
                raise RayFileError(
                    f"{where}: {_shown(field)} is not a number: {_shown(stripped)}"
                ) from None
            if not np.isfinite(value):
                raise RayFileError(f"{where}: {field} is not a finite number: {_shown(stripped)}")
            values.append(value)
        rays.append((values[0], values[1], values[2]))
    return np.array(rays, dtype=np.float64).reshape(-1, 3)


@dataclass(frozen=True)
class RayCheck:
    count: int
    max_rays: int | None
    within_count: bool  # count <= max_rays (True with no max_rays)
    unit: bool  # every ray's length within UNIT_TOLERANCE of 1
    hemisphere: bool  # every ray has z >= 0
    uniform: bool  # False too where uniformity was not judged (fewer than 2 rays)
    worst_unit: tuple[int, float] | None  # (index, length) farthest from 1; None with no ray
    below: int  # rays with z < 0
    findings: tuple[str, ...]  # one line per failed check (or uniformity not judged)

    def as_json(self) -> dict:
        """The verdicts by their field names (count, within_count, unit, hemisphere,
        uniform) and the findings as a list."""
        out = {f: getattr(self, f) for f in JSON_FIELDS}
        out["findings"] = list(self.findings)
        return out


JSON_FIELDS = tuple(f.name for f in fields(RayCheck)
                    if f.name not in ("max_rays", "worst_unit", "below", "findings"))


def check_rays(rays: np.ndarray, max_rays: int | None = None) -> RayCheck:
    """Checks of an (N, 3) array of finite rays (``read_rays`` gives one): at most
    ``max_rays`` of them, unit length, on the +z hemisphere, uniform over it."""
    rays = np.asarray(rays, dtype=np.float64)
    if rays.ndim != 2 or rays.shape[1] != 3:
        raise ValueError(f"rays must have shape (N, 3), got {rays.shape}")
    if not np.isfinite(rays).all():
        raise ValueError("rays must be finite")
    if max_rays is not None and max_rays < 1:
        raise ValueError(f"max_rays must be at least 1, got {max_rays}")
    count = len(rays)
    findings: list[str] = []

    within_count = max_rays is None or count <= max_rays
    if not within_count:
        findings.append(f"{count} rays, more than the {max_rays} the pass takes")

    lengths = np.linalg.norm(rays, axis=1)
    worst_unit = None
    unit = True
    if count:
        off = np.abs(lengths - 1.0)
        worst = int(np.argmax(off))
        worst_unit = (worst, float(lengths[worst]))
        not_unit = int(np.count_nonzero(off > UNIT_TOLERANCE))
        unit = not_unit == 0
        if not unit:
            findings.append(
                f"ray {worst} has length {lengths[worst]:.6g}: {not_unit} of {count} rays "
                f"are not unit length (tolerance {UNIT_TOLERANCE:g})"
            )

    below = int(np.count_nonzero(rays[:, 2] < 0.0))
    hemisphere = below == 0
    if not hemisphere:
        line = f"{below} of {count} rays point below the surface (z < 0)"
        if below == count:
            line += ": is +z the surface normal in your frame?"
        elif below >= FULL_SPHERE_SHARE * count:
            line += ": a full-sphere set?"
        findings.append(line)

    uniform, line = _judge_uniformity(rays, lengths)
    if line:
        findings.append(line)

    return RayCheck(
        count=count, max_rays=max_rays, within_count=bool(within_count), unit=bool(unit),
        hemisphere=bool(hemisphere), uniform=bool(uniform), worst_unit=worst_unit,
        below=below, findings=tuple(findings),
    )


def _judge_uniformity(rays: np.ndarray, lengths: np.ndarray) -> tuple[bool, str | None]:
    """(uniform, the finding or None): the statistics of gl.uniformity over the rays made
    unit length, those with z >= 0 alone where there are any."""
    nonzero = lengths > 0.0
    directions = rays[nonzero] / lengths[nonzero, None]
    upper = directions[directions[:, 2] >= 0.0]
    if len(upper):
        directions = upper
    if len(directions) < 2:
        return False, f"uniformity not judged: {len(directions)} usable ray(s), needs 2"
    u = uniformity(directions)
    reasons = []
    sigmas = abs(u.mean_z - u.mean_z_expected) / u.mean_z_error
    if sigmas > UNIFORM_SIGMAS:
        reasons.append(
            f"mean z {u.mean_z:.3f}, uniform {u.mean_z_expected:.3f} ± {u.mean_z_error:.3f} "
            f"({sigmas:.1f} standard errors)"
        )
    if u.chi_square is not None and u.chi_square > u.dof + UNIFORM_SIGMAS * u.chi_square_spread:
        reasons.append(
            f"chi-square {u.chi_square:.1f} over {u.dof + 1} equal-area bins, "
            f"uniform {u.dof} ± {u.chi_square_spread:.1f}"
        )
    if reasons:
        return False, "not uniform over the hemisphere: " + "; ".join(reasons)
    return True, None


@dataclass(frozen=True)
class RaySet:
    """A user's rays as loaded: where from, the rays (N, 3) float32, and their check."""

    source: str
    rays: np.ndarray
    check: RayCheck

    @cached_property
    def pattern(self) -> dict:
        """The sample-pattern override a pass takes (gl/pipeline.py: pattern_override),
        one object: the pipeline knows it by its identity."""
        return {"rays": self.rays}

    def text(self) -> str:
        """One line for the hemisphere dock and the status bar."""
        findings = "; ".join(self.check.findings) or "count, length, hemisphere and " \
            "uniformity as expected"
        return f"your {self.check.count} rays ({self.source}): {findings}"


def load_ray_set(path, max_rays: int | None = None) -> RaySet:
    """``read_rays`` and ``check_rays`` of a file; RayFileError (one line) for one that is
    not N x 3 finite numbers or has more rays than ``max_rays``."""
    from pathlib import Path

    rays = read_rays(path)
    check = check_rays(rays, max_rays)
    if not check.within_count:
        raise RayFileError(f"{path}: {check.count} rays; the pass holds at most {max_rays}")
    return RaySet(Path(path).name, rays.astype(np.float32), check)
