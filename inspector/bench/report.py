"""The bench's result as the command line prints it: the references, the SSAO-off paths,
the published anchors beside this run's passes, and the peer's table (the settings' table
itself: inspector/results/bench_files.py, ``format_table``)."""

from __future__ import annotations

from gl.peer import AGREES_SKILL, AGREES_WITHIN, FALLOFF_RANGE

from ..results.records import BenchResult


def references_line(result: BenchResult) -> str | None:
    """Each converged reference and what the truth is, or None without references."""
    refs = result.references
    if not refs:
        return None
    rt = refs["raytraced"]
    converged = "; ".join(f"{name} converged: {c['what']} {c['seconds']:.1f} s"
                          for name, c in refs["converged_by_technique"].items())
    if "source" in rt:
        truth = (f"the truth: the file's AO pass (radius {rt['radius']:g})"
                 if rt["present"] else "no truth (the file has no AO pass)")
    else:
        truth = (f"ray-traced {rt['rays']} rays {rt['seconds']:.1f} s ({rt['backend']}, "
                 f"{rt['rays_per_second'] / 1e6:.1f} M rays/s tracing, "
                 f"{rt['rays_per_second_overall'] / 1e6:.1f} M rays/s overall)")
    return f"references: {converged}; {truth}"


def without_ssao_line(result: BenchResult) -> str | None:
    """The final image with SSAO off, both ways (None for a replayed frame)."""
    w = result.without_ssao
    if not w:
        return None
    return (f"SSAO off, the final image alone: forward pass {w['forward_ms']:.1f} ms, "
            f"g-buffer and final passes {w['deferred_ms']:.1f} ms ({w['ratio']:.2f}x; "
            f"medians of {len(w['runs']['forward'])})")


# Published timings of a production SSAO to set a GPU figure beside (XeGTAO's README);
# no anchor publishes error against time.
ANCHORS = (
    {"name": "XeGTAO High (18 samples per pixel)", "size": (1920, 1080), "ms": 0.56,
     "device": "NVIDIA RTX 2060"},
    {"name": "XeGTAO High (18 samples per pixel)", "size": (3840, 2160), "ms": 1.4,
     "device": "NVIDIA RTX 3070"},
    {"name": "XeGTAO High (18 samples per pixel)", "size": (1920, 1080), "ms": 2.39,
     "device": "Intel Iris Xe (i7-1195G7)"},
)


def anchor_lines(result: BenchResult) -> list[str]:
    """The published anchors at this run's size, each beside this run's SSAO pass."""
    lines = []
    for anchor in (a for a in ANCHORS if a["size"] == tuple(result.size)):
        for r in result.records:
            lines.append(
                f"{r.label} {r.tag} ({r.rays} samples a pixel): {r.ssao_ms:.2f} ms on "
                f"{result.machine['gl_renderer']}; "
                f"{anchor['name']}: {anchor['ms']} ms on {anchor['device']}")
    return lines


def _skill(check: dict) -> str:
    return "flat" if check["skill"] is None else f"{check['skill']:.2f}"


def peer_lines(result: BenchResult) -> list[str]:
    """The peer's table: each GTAO setting's pass against it."""
    peer = result.peer
    if not peer:
        return []
    lines = [f"peer {peer['file']} (medians of {peer['repeat']}, alternating on the same "
             "frame; ratio: the project's pass over the peer with the background early-out)"]
    for row in peer["rows"]:
        lines.append(f"  {row['technique']} {row['slices']}x{row['steps']}: pass "
                     f"{row['pass_ms']:.1f} ms, "
                     f"peer {row['peer_ms']:.1f} ms, with the early-out "
                     f"{row['peer_early_out_ms']:.1f} ms: {row['ratio']:.2f}x; raw "
                     f"visibilities within 0.05 at {row['agree_within_0.05']:.0%} of the "
                     f"covered pixels (peer - pass {row['mean_difference']:+.3f}), with "
                     f"the conventions aligned at {row['aligned_within_0.05']:.0%} "
                     f"({row['aligned_mean_difference']:+.3f})")
        for name, check in row.get("checks", {}).items():
            if name.endswith("(the pass)"):
                continue
            text = (f"within 0.05 at {check['within']:.0%}, RMSE {check['rmse']:.4f} "
                    f"(RMSE/spread {_skill(check)})")
            if name == "pass":  # the verdict: against what the peer computes too
                verdict = "agrees" if check["agrees"] else "does NOT agree"
                lines.append(f"    against the pass: {text}: {verdict}")
                continue
            mine = row["checks"].get(f"{name} (the pass)")
            beside = "" if mine is None else \
                f"; the project's pass: RMSE {mine['rmse']:.4f} ({_skill(mine)})"
            lines.append(f"    against the {name}: {text}{beside}")
    if peer["rows"]:
        lines.append("  (aligned: the peer's slice integrals over those of its open slices, "
                     f"the pass at the peer's falloff {FALLOFF_RANGE}; it agrees with the "
                     f"pass within 0.05 at {AGREES_WITHIN:.0%} of the pixels and with an "
                     f"RMSE under {AGREES_SKILL} of the pass's spread, which a constant "
                     "never has; the references are the project's, at its own falloff)")
    if not peer["rows"]:
        lines.append("  no plain setting of its technique in the grid to time it against")
    return lines
