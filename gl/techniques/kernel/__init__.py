"""The kernel SSAO (Crytek 2007, as LearnOpenGL writes it): its parameters (params.py), its
pattern of offsets and noise (pattern.py), its pass and fetch baseline (passes.py,
shaders/kernel/), its CPU twin (twin.py) and its registry entry (technique.py)."""

from .technique import KERNEL

__all__ = ["KERNEL"]
