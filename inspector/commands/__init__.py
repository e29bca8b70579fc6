"""The headless commands, ``render`` and ``bench``: no window and no Qt, only the engine
(gl/) through an EGL context, and the files of inspector/results."""
