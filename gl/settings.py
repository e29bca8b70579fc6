"""The SSAO parameters a user changes (keys, controls, command-line flags)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .rays import DEFAULT_RAY_COUNT, DISTRIBUTIONS, MAX_RAYS


@dataclass(frozen=True)
class SSAOSettings:
    """``radius`` is in eye-space (scene) units; ``enabled`` is the `s` key's toggle.
    ``technique`` names the AO technique (gl/techniques.py, which checks the name); the
    ray fields are the hemisphere technique's."""

    enabled: bool = True
    technique: str = "hemisphere"
    radius: float = 0.1
    ray_count: int = DEFAULT_RAY_COUNT
    # on the accuracy-per-millisecond Pareto front at the default 64 rays (README, bench)
    distribution: str = "fibonacci"
    seed: int = 0
    cosine: bool = True
    interpolate: bool = False
    silhouette: bool = True
    interleave: bool = False  # 4x4 per-pixel ray rotation plus a depth-aware blur

    def __post_init__(self) -> None:
        if isinstance(self.ray_count, bool) or not isinstance(self.ray_count, int):
            raise ValueError(f"ray count must be an integer, got {self.ray_count!r}")
        if not 1 <= self.ray_count <= MAX_RAYS:
            raise ValueError(f"ray count must be between 1 and {MAX_RAYS}, got {self.ray_count}")
        if not (isinstance(self.radius, (int, float)) and math.isfinite(self.radius)):
            raise ValueError(f"radius must be a finite number, got {self.radius!r}")
        if self.radius <= 0:
            raise ValueError(f"radius must be positive, got {self.radius!r}")
        if not isinstance(self.technique, str):
            raise ValueError(f"technique must be a name, got {self.technique!r}")
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(
                f"unknown ray distribution {self.distribution!r} "
                f"(expected one of {', '.join(DISTRIBUTIONS)})"
            )

    @property
    def tag(self) -> str:
        """File-name tag as the assignment names its screenshots: radius0_05_rays50."""
        return f"radius{self.radius:g}_rays{self.ray_count}".replace(".", "_").replace("-", "m")
