"""The assignment's rules (the CS5625 PA4 text) against the inspector's: where the
inspector departs from the text, the settings that follow it (--as-assignment, the
Controls' "As the assignment"), and what a comparison with the course's examples asks of
the hemisphere technique (their random rays, the ray count their names give)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace

from ...settings import SHARED
from .params import PARAMETERS
from .technique import HEMISPHERE


@dataclass(frozen=True)
class Departure:
    """One place where the inspector departs from the assignment's text: what the inspector
    does, what the text asks, and the settings that follow the text (``shared``: the
    shared parameters; ``values``: the hemisphere's own)."""

    name: str
    inspector: str
    assignment: str
    shared: Mapping[str, object] = field(default_factory=dict)
    values: Mapping[str, object] = field(default_factory=dict)
    short: str = ""  # the inspector's way in a few words (a table's row)

    def follow(self, settings):
        """``settings`` with this rule as the assignment states it."""
        out = replace(settings, **self.shared)
        return out.with_values(PARAMETERS, **self.values) if self.values else out

    def inspector_way(self, settings):
        """``settings`` with this rule as the inspector has it (its parameters' defaults)."""
        out = replace(settings, **{k: SHARED[k].default for k in self.shared})
        return out.with_values(PARAMETERS, **{k: PARAMETERS[k].default for k in self.values})

    def followed(self, settings) -> bool:
        v = settings.of(PARAMETERS)
        return all(getattr(settings, k) == x for k, x in self.shared.items()) and \
            all(getattr(v, k) == x for k, x in self.values.items())


# The CS5625 PA4 assignment's text (its section 2 and 3, as ../shared/pa4/README.md
# summarises the framework) against what the inspector does by default; --as-assignment
# (the window's "As the assignment") follows the text in all of them, on the hemisphere
# technique with cosine weighting, nearest reads and no interleaving (its sections 3.2, 3.3
# and the appendix).
DEPARTURES = (
    Departure("rays", "64 Fibonacci rays: a low-discrepancy set, least error per millisecond",
              "random unit rays uniform over the hemisphere, as createNewSSAORays asks",
              values={"distribution": "uniform"}, short="Fibonacci rays"),
    Departure("own_texel", "a sample in the pixel's own texel is never blocked on a surface "
              "facing the camera (no acne at tiny radii)",
              "blocked wherever the stored z is negative and in front of the sample",
              values={"own_texel": False}, short="the own-texel rule"),
    Departure("gbuffer", "float32 positions and normals",
              "the framework's g-buffer: RGBA16F targets, the normal in two channels of its "
              "encoding (each value rounded toward zero, as its examples' GPU did)",
              shared={"gbuffer": "framework"}, short="a float32 g-buffer"),
)
# what the assignment's sections fix besides the departures
_ASSIGNMENT_SHARED = {"technique": PARAMETERS.key, "cosine": True, "interpolate": False,
                      "interleave": False}


def as_assignment(settings):
    """``settings`` following the assignment's text alone: its technique (the hemisphere
    rays), its weighting and reads, and every one of DEPARTURES the text's way."""
    out = replace(settings, **_ASSIGNMENT_SHARED)
    for departure in DEPARTURES:
        out = departure.follow(out)
    return out


def inspector_rules(settings):
    """``settings`` with the inspector's own way of each of DEPARTURES (their defaults)."""
    for departure in DEPARTURES:
        settings = departure.inspector_way(settings)
    return settings


def follows_assignment(settings) -> bool:
    """Whether ``settings`` follow the assignment's text alone (``as_assignment``)."""
    return all(getattr(settings, k) == v for k, v in _ASSIGNMENT_SHARED.items()) and \
        all(d.followed(settings) for d in DEPARTURES)


def random_draw(settings) -> bool:
    """Are the settings' samples a random draw of the assignment's rays (its technique, rays
    uniform over the hemisphere), as the course's examples were made?"""
    return settings.technique == PARAMETERS.key and \
        settings.of(PARAMETERS).distribution == "uniform"


def random_sets(settings, count: int) -> list:
    """``count`` draws of the assignment's random rays at the settings' ray count (the
    hemisphere's), radius and rules, a seed each; the settings' own first where its rays
    are such a draw: the sets the noise floor of a comparison with an example is taken
    over."""
    base = settings if settings.technique == PARAMETERS.key else HEMISPHERE.configure(settings)
    values = base.of(PARAMETERS)
    start = values.seed if values.distribution == "uniform" else 0
    return [base.with_values(PARAMETERS, distribution="uniform", seed=start + i)
            for i in range(count)]


def with_example_rays(settings, count: int):
    """``settings`` with the ray count an example's name gives (``radius0_1-rays50``): the
    count of the assignment's technique, where it is the settings'; ValueError naming the
    flag when it is not one the technique takes."""
    if settings.technique != PARAMETERS.key:
        return settings
    return settings.with_values(PARAMETERS, ray_count=count)


# What an example's name gives: its radius and its ray count (the hemisphere's).
NAMED_BY_EXAMPLES = ("radius", "ray_count")
EXAMPLE_RAYS_FLAG = PARAMETERS["ray_count"].flag
