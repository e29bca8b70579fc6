"""The SSAO settings a user changes (keys, controls, command-line flags): the toggles, the
parameters every AO technique shares (``SHARED_PARAMETERS``), the technique, and each
technique's own parameters (declared in gl/techniques/<name>/params.py, one ``ParameterSet``
each)."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from .params import Parameter, ParameterSet

# The technique the inspector opens with: the assignment's (gl/techniques checks that it is
# a registered one). The one technique name written outside its folder and the registry:
# the settings are below the techniques, so cannot ask them.
DEFAULT_TECHNIQUE = "hemisphere"

# How the g-buffer keeps its values: "float32", the inspector's own targets; "framework",
# the CS5625 framework's (RGBA16F, the normal in two channels of Mittring's encoding, each
# value rounded to a half float toward zero, as the examples' GPU wrote them:
# shaders/framework_gbuffer.glsl).
GBUFFER_PRECISIONS = ("float32", "framework")

# What every technique may read besides its own parameters; a technique says which of
# these it reads (gl/techniques: ``Technique.reads``), besides those every one reads
# (EVERY_TECHNIQUE).
SHARED_PARAMETERS = (
    Parameter("radius", float, 0.1, "radius", "radius of the occlusion, in scene units",
              low=0.0, above=True, step=0.01, decimals=4, status="radius {value}",
              length=True),
    Parameter("cosine", bool, True, "cosine weighting",
              "weight each sample by dot(N, d), as the ray-traced truth does; off: every "
              "direction of the hemisphere weighs 1", status=None),
    Parameter("interpolate", bool, False, "linear depth lookup",
              "read the stored depth with bilinear filtering (else nearest)", status=None),
    Parameter("interleave", bool, False, "interleaved",
              "turn the samples per pixel of a 4x4 tile and blur the tile", status=None),
    Parameter("gbuffer", str, "float32", "g-buffer precision",
              "how the g-buffer keeps positions and normals: float32 (the inspector's), or "
              "framework (the CS5625 framework's RGBA16F targets and two-component normal "
              "encoding, rounded toward zero as its examples were)",
              choices=GBUFFER_PRECISIONS, status="{value} g-buffer", quiet_default=True),
)
SHARED = {p.name: p for p in SHARED_PARAMETERS}
# The shared parameters every technique reads: the radius, and the g-buffer every one reads.
EVERY_TECHNIQUE = ("radius", "gbuffer")


@dataclass(frozen=True)
class SSAOSettings:
    """``radius`` is in eye-space (scene) units; ``enabled`` is the `s` key's toggle.
    ``technique`` names the AO technique (gl/techniques checks the name). ``params`` holds
    each technique's own parameter values that differ from its defaults, as (technique,
    values) pairs sorted by name; read them with ``of`` and change them with
    ``with_values``, which keep that form (so equal settings compare equal)."""

    enabled: bool = True
    technique: str = DEFAULT_TECHNIQUE
    radius: float = SHARED["radius"].default
    cosine: bool = SHARED["cosine"].default
    interpolate: bool = SHARED["interpolate"].default
    silhouette: bool = True
    interleave: bool = SHARED["interleave"].default  # 4x4 per-pixel rotation plus a blur
    gbuffer: str = SHARED["gbuffer"].default  # GBUFFER_PRECISIONS
    params: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if not isinstance(self.technique, str):
            raise ValueError(f"technique must be a name, got {self.technique!r}")
        for p in SHARED_PARAMETERS:
            object.__setattr__(self, p.name, p.check(getattr(self, p.name)))
        for name in ("enabled", "silhouette"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False, got {getattr(self, name)!r}")
        keys = [key for key, _ in self.params]
        if keys != sorted(set(keys)):
            raise ValueError("settings params must be (technique, values) pairs sorted by "
                             "technique, each once")

    def of(self, parameters: ParameterSet):
        """The values of ``parameters`` (a technique's), its defaults where none were set."""
        for key, values in self.params:
            if key == parameters.key:
                return values
        return parameters.defaults

    def with_values(self, parameters: ParameterSet, values=None, **changes) -> SSAOSettings:
        """These settings with ``parameters``' values replaced (by ``values``, then
        ``changes``); ValueError (naming the flag) on a value that is not allowed."""
        values = parameters.replace(values if values is not None else self.of(parameters),
                                    **changes)
        kept = [(k, v) for k, v in self.params if k != parameters.key]
        if values != parameters.defaults:
            kept.append((parameters.key, values))
        return replace(self, params=tuple(sorted(kept, key=lambda kv: kv[0])))

    def shared(self) -> dict[str, Any]:
        """The shared parameters' values, by name."""
        return {p.name: getattr(self, p.name) for p in SHARED_PARAMETERS}

    def to_dict(self) -> dict[str, Any]:
        """Plain values (for JSON): the toggles, the shared parameters and the technique's
        own values (those of every technique that differs from its defaults)."""
        out = {"enabled": self.enabled, "technique": self.technique, **self.shared(),
               "silhouette": self.silhouette}
        out["params"] = {key: {f: getattr(values, f) for f in values.__dataclass_fields__}
                         for key, values in self.params}
        return out
