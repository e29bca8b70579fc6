"""How far a correct shader may differ from another by its choice of frame about the
normal: the assignment's algorithm (shaders/user/assignment_reference.fp, the project's)
run with its frame turned to several angles and mirrored, each against itself unturned, on
the same g-buffer, rays and radius. A user's shader that differs from the reference by no
more than this differs by its frame alone; a bias beyond the floor's is systematic."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..capture import Capture
from ..resources import shader_dir
from .shader import UserRun, read_user_shader

REFERENCE_FILE = "user/assignment_reference.fp"
FLOOR_TURNS = (45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0)  # degrees, then mirrored at 0


@dataclass(frozen=True)
class Floor:
    """RMSE and bias of each turn (and the mirror) against the unturned reference."""

    turns: tuple[str, ...]
    rmse: tuple[float, ...]
    bias: tuple[float, ...]

    def text(self) -> str:
        return (f"the reference against itself with its frame turned ({len(self.turns) - 1} "
                f"turns and a mirror): RMSE {min(self.rmse):.4f} to {max(self.rmse):.4f}, "
                f"bias within ±{max(abs(b) for b in self.bias):.4f}")

    def judge(self, rmse: float, bias: float) -> str:
        """The user's figures set against the floor, in words."""
        within_rmse = rmse <= max(self.rmse) * 1.1
        within_bias = abs(bias) <= 2.0 * max(max(abs(b) for b in self.bias), 1e-4)
        if within_rmse and within_bias:
            return "within the floor: it differs from the reference by its frame alone"
        if within_rmse:
            return (f"an RMSE within the floor but a bias of {bias:+.4f}, beyond the floor's: "
                    "a systematic difference (run `check`)")
        return "beyond the floor: more than a choice of frame (run `check`)"


def reference_floor(ctx, capture: Capture, rays: np.ndarray, radius: float) -> Floor:
    """The floor on ``capture`` (its covered pixels) at these rays and radius."""
    run = UserRun(ctx, read_user_shader(shader_dir() / REFERENCE_FILE))
    try:
        covered = capture.position[..., 2] != 0
        base = run.run(capture, rays, radius, extra={"Turn": 0.0, "Mirror": 0.0})[covered]
        names, rmse, bias = [], [], []
        for turn, mirror in [*((t, 0.0) for t in FLOOR_TURNS), (0.0, 1.0)]:
            other = run.run(capture, rays, radius,
                            extra={"Turn": math.radians(turn), "Mirror": mirror})[covered]
            diff = other.astype(np.float64) - base
            names.append(f"{turn:g}°" + (" mirrored" if mirror else ""))
            rmse.append(float(np.sqrt(np.mean(diff ** 2))) if diff.size else 0.0)
            bias.append(float(np.mean(diff)) if diff.size else 0.0)
    finally:
        run.release()
    return Floor(tuple(names), tuple(rmse), tuple(bias))


__all__ = ["FLOOR_TURNS", "REFERENCE_FILE", "Floor", "reference_floor"]
