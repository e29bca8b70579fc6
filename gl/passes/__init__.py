"""The render passes. Each is a small class with one shader file in shaders/ (same name),
the buffers it reads (``inputs``) and writes (``outputs``), the effect that calls for it,
the parameters its output depends on (``state_key``) and the uniforms it sets
(``uniforms()``, declared in ``uniforms_set``). The pipeline decides which run.

Adding an effect means adding a pass and its shader, not editing the others; adding an AO
technique means adding its pass, shader, CPU twin and entry (gl/techniques/).
"""
