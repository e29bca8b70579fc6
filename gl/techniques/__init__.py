"""The AO techniques, one entry each: the registry the pipeline, the bench, the references,
the command line and the window ask (what an entry declares: gl/techniques/base.py).

A technique is one folder, gl/techniques/<name>/: its parameters (params.py), its pass and
fetch baseline (passes.py, with its GLSL in shaders/<name>/), its CPU twin (twin.py) and its
entry (technique.py); what two techniques share lives in a family below them
(gl/techniques/points: the hemisphere's and the kernel's point sampling;
gl/techniques/slices: GTAO's and the bitmask's slice march), and no technique imports
another (an import-linter contract). Adding one: its folder, and one line here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields, replace

from ..params import Parameter
from ..settings import SHARED_PARAMETERS, SSAOSettings
from .base import BenchAxis, ConvergedReference, Technique
from .bitmask import BITMASK
from .gtao import GTAO
from .hemisphere import (
    DEPARTURES,
    EXAMPLE_RAYS_FLAG,
    HEMISPHERE,
    NAMED_BY_EXAMPLES,
    Departure,
    as_assignment,
    follows_assignment,
    inspector_rules,
    random_draw,
    random_sets,
    with_example_rays,
)
from .kernel import KERNEL

TECHNIQUES: dict[str, Technique] = {t.name: t for t in (HEMISPHERE, GTAO, KERNEL, BITMASK)}
BUILT_IN = frozenset(TECHNIQUES)  # the project's own; a user's shader is added at run time
DEFAULT_TECHNIQUE = SSAOSettings().technique  # gl/settings.py's, registered above
if DEFAULT_TECHNIQUE not in TECHNIQUES:
    raise ImportError(f"gl/settings.py's default technique {DEFAULT_TECHNIQUE!r} is not "
                      f"registered ({', '.join(TECHNIQUES)})")

__all__ = ["BUILT_IN", "DEFAULT_TECHNIQUE", "DEPARTURES", "EXAMPLE_RAYS_FLAG",
           "NAMED_BY_EXAMPLES", "TECHNIQUES", "BenchAxis", "ConvergedReference", "Departure",
           "Technique", "as_assignment", "changed", "check_most", "file_tag",
           "follows_assignment", "inspector_rules", "make_settings", "random_draw",
           "random_sets", "register", "samples_text", "scene_most", "scene_tables",
           "settings_flags", "technique", "unregister", "with_example_rays", "with_scene"]


def register(entry: Technique) -> Technique:
    """Add ``entry`` (made at run time: a user's shader, gl/user/technique.py) to the
    registry, replacing one of its name that was made so too; ValueError for a name a
    technique of the project's own holds. A pipeline made after this has its pass."""
    if entry.name in BUILT_IN:
        raise ValueError(f"the technique name {entry.name!r} is the project's own")
    TECHNIQUES[entry.name] = entry
    return entry


def unregister(name: str) -> None:
    """Take a technique made at run time out of the registry again."""
    if name in BUILT_IN:
        raise ValueError(f"the technique {name!r} is the project's own")
    TECHNIQUES.pop(name, None)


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


def scene_tables(scene) -> dict[str, tuple[object, dict[str, float]]]:
    """A scene's [ssao] tables checked against the registry: per technique it names, its
    starting values (the technique's values with the table's over its defaults) and the
    upper bounds of its ``most`` table, by parameter name. ValueError naming the scene, the
    key and what is allowed."""
    out = {}
    for name, table in scene.ssao.items():
        where = f"{scene.name}: ssao.{name}"
        try:
            spec = technique(name)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        values = {k: v for k, v in table.items() if k != "most"}
        try:
            checked = spec.parameters.values(**values)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
        most = {}
        for param, bound in table.get("most", {}).items():
            if param not in spec.parameters.by_name or spec.parameters[param].kind not in (int,
                                                                                         float):
                raise ValueError(f"{where}.most.{param}: not a number parameter of {name} "
                                 f"(its parameters: {', '.join(spec.parameters.by_name)})")
            p = spec.parameters[param]
            most[param] = p.check(p.kind(bound)) if p.kind is int else p.check(bound)
            if getattr(checked, param) > most[param]:
                raise ValueError(f"{where}.{param}: {getattr(checked, param)} is above its "
                                 f"most, {most[param]:g}")
        out[name] = (checked, most)
    return out


def scene_most(scene, name: str) -> dict[str, float]:
    """The upper bounds a scene sets on technique ``name``'s parameters (its [ssao] table's
    ``most``: the CS5625 framework's MAX_RAYS), by parameter name."""
    table = scene_tables(scene).get(name)
    return {} if table is None else table[1]


def with_scene(settings: SSAOSettings, scene, given=lambda technique_name, param: False,
               clamp: bool = False) -> SSAOSettings:
    """``settings`` with the scene's own starting values: its AO radius (unless
    ``given(None, "radius")``) and each technique's values from its [ssao] table (those
    ``given(technique, parameter)`` says the user gave stay); a value above the scene's
    most for it is a ValueError naming its flag, or with ``clamp`` brought down to it."""
    out = settings
    if scene.radius is not None and not given(None, "radius"):
        out = replace(out, radius=scene.radius)
    for name, (values, _) in scene_tables(scene).items():
        spec = technique(name)
        own = {p.name: getattr(values, p.name) for p in spec.parameters
               if p.name in scene.ssao[name] and not given(name, p.name)}
        if own:
            out = out.with_values(spec.parameters, **own)
        if clamp:
            values = spec.values(out)
            over = {p: bound for p, bound in scene_most(scene, name).items()
                    if getattr(values, p) > bound}
            out = out.with_values(spec.parameters, **over) if over else out
        check_most(scene, name, spec.parameters.as_dict(spec.values(out)))
    return out


def check_most(scene, name: str, values: Mapping[str, object]) -> None:
    """ValueError (naming the flag) when one of technique ``name``'s ``values`` (by
    parameter name) is above the scene's most for it."""
    spec = technique(name)
    for param, bound in scene_most(scene, name).items():
        if param in values and values[param] > bound:
            p = spec.parameters[param]
            raise ValueError(f"{p.flag} {values[param]}: {scene.name} takes at most "
                             f"{p.text(bound)} ({name}'s {p.label}: its [ssao] table's most)")


def settings_flags(settings: SSAOSettings, leave: tuple[str, ...] = ()) -> list[str]:
    """The flags that give ``settings`` to render, bench, compare and gui (those that
    differ from the defaults, and the technique; each parameter's flag is its declaration's),
    but for the parameters named in ``leave``: what the window passes to a command it runs."""
    spec = technique(settings.technique)
    flags = ["--technique", spec.name]

    def flag(p: Parameter, value) -> list[str]:
        if value == p.default or p.name in leave:
            return []
        if p.kind is bool:
            return [p.flag if value else "--no-" + p.flag[2:]]
        return [p.flag, p.text(value) if p.kind is not float else repr(float(value))]

    for p in SHARED_PARAMETERS:
        flags += flag(p, getattr(settings, p.name))
    values = spec.values(settings)
    for p in spec.parameters:
        flags += flag(p, getattr(values, p.name))
    return flags
