"""The SSAO parameters a user changes (keys, controls, command-line flags)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .rays import DEFAULT_RAY_COUNT, DISTRIBUTIONS, MAX_RAYS
from .slices import DEFAULT_SLICES, DEFAULT_STEPS, MAX_SLICES, MAX_STEPS


@dataclass(frozen=True)
class SSAOSettings:
    """``radius`` is in eye-space (scene) units; ``enabled`` is the `s` key's toggle.
    ``technique`` names the AO technique (gl/techniques.py, which checks the name); the
    ray fields are the hemisphere technique's, ``slices``, ``steps`` and ``falloff`` GTAO's
    (``falloff``: the fraction of the radius over which a sample's weight fades to 0 before
    the cutoff; 0, the default, is a hard cutoff at the radius, the truth's). ``cosine``,
    ``interpolate`` and ``interleave`` apply to both."""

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
    interleave: bool = False  # 4x4 per-pixel ray (slice) rotation plus a depth-aware blur
    slices: int = DEFAULT_SLICES
    steps: int = DEFAULT_STEPS
    falloff: float = 0.0

    def __post_init__(self) -> None:
        if isinstance(self.ray_count, bool) or not isinstance(self.ray_count, int):
            raise ValueError(f"ray count must be an integer, got {self.ray_count!r}")
        if not 1 <= self.ray_count <= MAX_RAYS:
            raise ValueError(f"ray count must be between 1 and {MAX_RAYS}, got {self.ray_count}")
        if not (isinstance(self.radius, (int, float)) and math.isfinite(self.radius)):
            raise ValueError(f"radius must be a finite number, got {self.radius!r}")
        if self.radius <= 0:
            raise ValueError(f"radius must be positive, got {self.radius!r}")
        for name, top in (("slices", MAX_SLICES), ("steps", MAX_STEPS)):
            n = getattr(self, name)
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= top:
                raise ValueError(f"GTAO {name} must be an integer from 1 to {top}, got {n!r}")
        if not (isinstance(self.falloff, (int, float)) and 0 <= self.falloff <= 1):
            raise ValueError(f"GTAO falloff must be a fraction from 0 to 1, got {self.falloff!r}")
        if not isinstance(self.technique, str):
            raise ValueError(f"technique must be a name, got {self.technique!r}")
        if self.distribution not in DISTRIBUTIONS:
            raise ValueError(
                f"unknown ray distribution {self.distribution!r} "
                f"(expected one of {', '.join(DISTRIBUTIONS)})"
            )

    @property
    def samples(self) -> str:
        """The technique's sample count as a user reads it: "64 rays", "GTAO 4x8"."""
        if self.technique == "gtao":
            return f"GTAO {self.slices}x{self.steps}"
        return f"{self.ray_count} rays"

    @property
    def tag(self) -> str:
        """File-name tag as the assignment names its screenshots: radius0_05_rays50 (GTAO:
        radius0_05_gtao4x8)."""
        count = f"gtao{self.slices}x{self.steps}" if self.technique == "gtao" \
            else f"rays{self.ray_count}"
        return f"radius{self.radius:g}_{count}".replace(".", "_").replace("-", "m")
