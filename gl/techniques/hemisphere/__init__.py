"""The hemisphere technique, the assignment's SSAO: its parameters (params.py), its pass and
fetch baseline (passes.py, shaders/hemisphere/), its CPU twin (twin.py), its registry entry
(technique.py), and the assignment's rules against the inspector's (assignment.py)."""

from .assignment import (
    DEPARTURES,
    EXAMPLE_RAYS_FLAG,
    NAMED_BY_EXAMPLES,
    Departure,
    as_assignment,
    follows_assignment,
    inspector_rules,
    random_draw,
    random_sets,
    with_example_rays,
)
from .technique import HEMISPHERE

__all__ = ["DEPARTURES", "EXAMPLE_RAYS_FLAG", "HEMISPHERE", "NAMED_BY_EXAMPLES", "Departure",
           "as_assignment", "follows_assignment", "inspector_rules", "random_draw",
           "random_sets", "with_example_rays"]
