"""The kernel SSAO's parameters: how many offsets, the depth bias, and the seed of the
offsets and the noise (the kernel's pattern: gl/techniques/kernel/pattern.py)."""

from __future__ import annotations

from ...params import Parameter, ParameterSet
from .pattern import DEFAULT_KERNEL_SAMPLES, MAX_KERNEL_SAMPLES

PARAMETERS = ParameterSet("kernel", (
    Parameter("samples", int, DEFAULT_KERNEL_SAMPLES, "samples",
              f"kernel offsets per pixel, 1 to {MAX_KERNEL_SAMPLES}", low=1,
              high=MAX_KERNEL_SAMPLES, flag="--kernel-samples", role="samples", status=None),
    # LearnOpenGL's 0.025: a sample counts as occluded only when the stored surface is at
    # least this far in front of it (eye-space units), against self-occlusion acne
    # a length: it scales with the scene as the radius does, so it has no upper bound of
    # its own (a bound of 1 refused the proportional bias of a scene 100 times larger)
    Parameter("bias", float, 0.025, "bias",
              "depth bias in scene units: occluded only where the stored surface is at "
              "least this far in front of the sample", low=0.0, step=0.005,
              decimals=4, status="bias {value}", length=True),
    Parameter("seed", int, 0, "seed", "seed of the kernel's offsets and noise vectors",
              low=0, high=2**31 - 1, flag="--kernel-seed", role="pattern",
              status="seed {value}"),
))
