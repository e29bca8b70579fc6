"""The family of the techniques that march slices and steps (GTAO, the visibility bitmask):
what both share, below both: the pattern and its constants (constants.py), the pass of a
(slices, steps) program and the fetch baseline (passes.py, shaders/slices/), the CPU
twin's march (twin.py) and the views' common part (technique.py). No technique's module
is imported here."""
