"""The visibility bitmask (Therrien, Levesque, Gilet 2023): its parameters and sector
tables (params.py), its pass and fetch baseline (passes.py, shaders/bitmask/), its CPU twin
(twin.py) and its registry entry (technique.py), on the slices family it shares with GTAO
(gl/techniques/slices)."""

from .technique import BITMASK

__all__ = ["BITMASK"]
