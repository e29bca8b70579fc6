"""GTAO (Jimenez et al. 2016, as XeGTAO ships it): its parameters (params.py), its pass and
fetch baseline (passes.py, shaders/gtao/), its CPU twin (twin.py) and its registry entry
(technique.py), on the slices family it shares with the bitmask (gl/techniques/slices)."""

from .technique import GTAO

__all__ = ["GTAO"]
