"""A user's shader as a technique of its own, made at run time and registered beside the
project's (gl/techniques: register), named after the file.

It takes the hemisphere technique's parameters (the rays: count, distribution, seed, or a
ray file) and the shared radius, so that it runs at the same rays, radius and frame as the
assignment's reference; what it cannot have is a CPU twin of the user's code: where a
technique's CPU side is asked for (the converged reference, a pixel's samples), it is the
assignment's reference, the hemisphere pass following the assignment's text, and says so.
"""

from __future__ import annotations

import re
from dataclasses import replace
from typing import ClassVar

import numpy as np

from ..settings import SSAOSettings
from ..techniques import BUILT_IN, as_assignment, register, technique, unregister
from .passes import EngineLayoutPass, FrameworkLayoutPass, user_pass_type
from .shader import ASSIGNMENT, UserShader

LINE_COLOR = (230, 60, 160)  # the user's line on the accuracy plot
DIFFERS_RGBA = (0.95, 0.2, 0.85, 1.0)  # a ray whose verdict differs from the reference's


def technique_name(shader: UserShader) -> str:
    """The file's name without its suffix, as an identifier; a built-in's name gets
    ``_yours`` after it."""
    name = re.sub(r"\W+", "_", shader.path.stem).strip("_") or "shader"
    if name[0].isdigit():
        name = f"shader_{name}"
    return f"{name}_yours" if name in BUILT_IN else name


def user_technique(shader: UserShader):
    """The technique of ``shader`` (not registered)."""
    reference = technique(as_assignment(SSAOSettings()).technique)  # the assignment's
    name = technique_name(shader)
    helpers = (FrameworkLayoutPass,) if shader.contract == ASSIGNMENT else (EngineLayoutPass,)
    file = shader.path.name

    class UserTechnique(type(reference)):
        user: ClassVar[UserShader] = shader
        title = f"your shader: {file} ({shader.contract} contract)"
        short = name
        pass_type = user_pass_type(shader, name)
        helper_types = helpers
        # the user's shader does what it does: the toggles of the project's passes (cosine
        # weighting, bilinear reads, interleaving) are not read
        reads = ()
        labels: ClassVar = {}
        blur = "depth-aware"
        plot_lines: ClassVar = {name: (LINE_COLOR, f"{name} (your shader)")}
        cpu_title = "the assignment's reference"
        gpu_title = f"your {file}"
        twin_of_pass = False
        figure_label = ("At the selected pixel: the assignment's reference's samples (the "
                        "user's shader cannot be seen into)")

        def plot_line(self, values) -> str:
            return name

        def pixel_figure(self, probe):
            """The reference's samples, those where the user's shader (each ray alone)
            says otherwise at the reference's best turn in magenta."""
            figure = super().pixel_figure(probe)
            match = getattr(probe, "user_match", None)
            if match is None:
                return figure
            colors = np.array(figure.point_colors, dtype=np.float32, copy=True)
            bad = match.disagree
            colors[bad] = DIFFERS_RGBA
            text = (f"{figure.pixel_text}; {len(bad)} of {len(match.yours_open)} rays differ "
                    f"in {file} (magenta) at the reference's best turn")
            return replace(figure, point_colors=colors, pixel_text=text)

        def samples_text(self, values) -> str:
            return f"{values.ray_count} {values.distribution} rays into {file}"

        def tag(self, values) -> str:
            return f"{name}_rays{values.ray_count}"

    UserTechnique.name = name
    UserTechnique.__name__ = UserTechnique.__qualname__ = f"UserTechnique_{name}"
    return UserTechnique()


def reference_settings(settings):
    """The assignment's reference of a user's run: the hemisphere pass following the
    assignment's text (its rules: cosine weighting, nearest reads, no own-texel rule), at
    the run's radius and on the run's g-buffer; its rays are the run's (the pipeline's
    pattern)."""
    return replace(as_assignment(settings), gbuffer=settings.gbuffer)


def register_user_shader(shader: UserShader):
    """Make ``shader``'s technique and register it (a pipeline made afterwards has its
    pass); the technique is returned."""
    return register(user_technique(shader))


__all__ = ["reference_settings", "register_user_shader", "technique_name", "unregister",
           "user_technique"]
