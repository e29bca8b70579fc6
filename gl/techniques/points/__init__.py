"""The family of the techniques that sample a point set about the normal (the hemisphere's
rays, the kernel's offsets): what both share, below both: the fetch baseline (passes.py,
shaders/points/offset_floor.glsl; their passes share shaders/points/sample_basis.glsl) and
the CPU twin's inspection of one pixel (twin.py). No technique's module is imported
here."""
