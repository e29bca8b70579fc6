"""The AO techniques, one entry each: the registry the pipeline, the bench, the references,
the command line and the window ask (what an entry declares: gl/techniques/base.py).

Adding a technique: its parameters (gl/params/<name>.py), its pass and fetch baseline
(gl/passes/<name>.py with shaders/<name>.glsl, and shaders/<name>_floor.glsl or another's
baseline, as the kernel shares the hemisphere's offset_floor.glsl), its CPU twin
(gl/twin/<name>.py), its entry (gl/techniques/<name>.py), and one line here.
"""

from __future__ import annotations

from dataclasses import fields, replace

from ..settings import SSAOSettings
from .base import BenchAxis, ConvergedReference, Technique
from .bitmask import BITMASK
from .gtao import GTAO
from .hemisphere import HEMISPHERE
from .kernel import KERNEL

TECHNIQUES: dict[str, Technique] = {t.name: t for t in (HEMISPHERE, GTAO, KERNEL, BITMASK)}
DEFAULT_TECHNIQUE = SSAOSettings().technique  # gl/settings.py's, registered above

__all__ = ["DEFAULT_TECHNIQUE", "TECHNIQUES", "BenchAxis", "ConvergedReference", "Technique",
           "changed", "file_tag", "make_settings", "samples_text", "technique"]


def technique(name: str) -> Technique:
    """The registered technique called ``name``; ValueError naming the known ones."""
    try:
        return TECHNIQUES[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown AO technique {name!r} (expected one of "
                         f"{', '.join(TECHNIQUES)})") from None


def make_settings(technique_name: str = DEFAULT_TECHNIQUE, **changes) -> SSAOSettings:
    """Settings of technique ``technique_name``: the shared fields and toggles (radius,
    cosine, enabled, ...) and its own parameters by name, the rest at their defaults.
    ValueError (naming the flag) on a value that is not allowed or a name it lacks."""
    spec = technique(technique_name)
    toggles = {k: changes.pop(k) for k in ("enabled", "silhouette") if k in changes}
    return spec.configure(SSAOSettings(**toggles), **changes)


_FIELDS = {f.name for f in fields(SSAOSettings)}


def changed(settings: SSAOSettings, **changes) -> SSAOSettings:
    """``settings`` with ``changes``: the toggles, the technique and the shared parameters
    by name, then the (new) technique's own parameters by name. ValueError (naming the
    flag) on a value that is not allowed or a name neither has."""
    own = {k: changes.pop(k) for k in list(changes) if k not in _FIELDS}
    out = replace(settings, **changes)
    spec = technique(out.technique)
    return out.with_values(spec.parameters, **own) if own else out


def samples_text(settings: SSAOSettings) -> str:
    """The current technique's sample setting in words: "64 fibonacci rays", "GTAO 4x8"."""
    spec = technique(settings.technique)
    return spec.samples_text(spec.values(settings))


def file_tag(settings: SSAOSettings) -> str:
    """The file-name tag, as the assignment names its screenshots: radius0_05_rays50
    (GTAO: radius0_05_gtao4x8)."""
    spec = technique(settings.technique)
    count = spec.tag(spec.values(settings))
    return f"radius{settings.radius:g}_{count}".replace(".", "_").replace("-", "m")
