"""The documentation's measured results, generated from the bench's JSON: never by hand.

Run from the checkout's venv::

    .venv/bin/python docs/results.py [--check]

Each ``docs/results/NAME.json`` is a file ``ssao-inspector bench --json`` wrote. For each
one this writes

- the plot of error against milliseconds, ``docs/pages/images/results/NAME.png``, drawn by
  the bench's own plot code (inspector/results/bench_files.py ``plot_panels``,
  inspector/results/plot.py), its caption stamped with the run;
- the block between ``<!-- results:start NAME -->`` and ``<!-- results:end -->`` in a page
  under docs/pages/: the run's stamp (the CPU, its cores and the GL renderer it ran on, the
  commit and the date, from the JSON's ``machine`` and ``run``), the bench's command line,
  its references, the table of every setting and the plot.

The README's ``<!-- results:start summary -->`` block is the front door's one table: each
technique at its defaults, from ``SUMMARY_RUN``. Every JSON file must have its block
somewhere, and every block its JSON file. A file is written only when its text changes, so
a second run changes nothing. ``--check`` writes nothing and exits 1 if anything would
change (the generated files are out of date).
"""

from __future__ import annotations

import argparse
import datetime
import io
import json
import os
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))  # the checkout's own code, whatever is installed

from gl.techniques import technique  # noqa: E402
from inspector.results.bench_files import plot_panels, point_tags  # noqa: E402
from inspector.results.plot import loglog_panels, save_png  # noqa: E402
from inspector.results.records import BenchRecord, mark_pareto  # noqa: E402

RESULTS = ROOT / "docs" / "results"
PAGES = ROOT / "docs" / "pages"
IMAGES = PAGES / "images" / "results"
README = ROOT / "README.md"
SUMMARY_RUN = "four_default_640"  # the README's table: every technique at its defaults

BLOCK = re.compile(r"(<!-- results:start (?P<name>[\w.-]+) -->\n)(?P<body>.*?)"
                   r"(<!-- results:end -->)", re.DOTALL)


class Run:
    """One bench JSON file: its records, and what the run was (machine, commit, date)."""

    def __init__(self, path: Path):
        self.name = path.stem
        self.data = json.loads(path.read_text(encoding="utf-8"))
        self.records = [BenchRecord.from_json(r) for r in self.data["records"]]
        if not all(len(r.pareto) == 2 for r in self.records):
            mark_pareto(self.records)
        self.machine = self.data.get("machine", {})
        self.stamp = self.data.get("run") or {}
        self.config = self.data.get("config", {})

    @property
    def size(self) -> tuple[int, int]:
        w, h = self.data["size"]
        return w, h

    @property
    def scene(self) -> str:
        return self.data.get("scene", {}).get("name", "?")

    def scene_argument(self) -> str:
        """The scene as the command line takes it from the checkout: nothing for the
        default scene, else its path from the checkout's top (scenes/thin.toml)."""
        path = (self.data.get("scene") or {}).get("path") or ""
        at = path.rfind("scenes/")
        relative = path[at:] if at >= 0 else path
        return "" if relative == "scenes/default.toml" else relative

    def date(self) -> str:
        text = self.stamp.get("date")
        if not text:
            return "date unknown"
        when = datetime.datetime.fromisoformat(text).astimezone(datetime.timezone.utc)
        return when.strftime("%Y-%m-%d %H:%M UTC")

    def where(self) -> str:
        """The machine, the commit and the date, in words."""
        m, s = self.machine, self.stamp
        cpu = s.get("cpu") or m.get("cpu") or "CPU unknown"
        cores = s.get("cores") or m.get("cpu_count")
        return (f"{cpu} ({cores} cores), {m.get('gl_renderer', 'GL renderer unknown')}, "
                f"OpenGL {m.get('gl_version', '?')}; commit {s.get('commit', 'unknown')}, "
                f"{self.date()}")

    def command(self) -> str:
        """The bench's command line, as its config says it was run."""
        c = self.config
        w, h = self.size
        interleave = {(False,): "off", (True,): "on"}.get(tuple(c.get("interleave", ())), "both")
        words = ["ssao-inspector bench", self.scene_argument(), f"--size {w}x{h}",
                 f"--radius {c.get('radius', 0.1):g}", f"--repeat {c.get('repeat')}",
                 f"--interleave {interleave}", "--techniques " + ",".join(c.get("techniques", []))]
        words += [f"--{dest.replace('_', '-')} {text}" for dest, text in c.get("grids", {}).items()]
        for name, values in c.get("values", {}).items():
            params = technique(name).parameters
            words += [f"{params[k].flag} {v}" for k, v in values.items()]
        if not c.get("cosine", True):
            words.append("--no-cosine")
        if c.get("interpolate"):
            words.append("--interpolate")
        if c.get("truth_rays", 1024) != 1024:
            words.append(f"--truth-rays {c['truth_rays']}")
        peer = (self.data.get("peer") or {}).get("file")
        if peer:  # beside the checkout, as ../shared/peers/... where it was there
            at = peer.find("/shared/")
            words.append(f"--peer {'..' + peer[at:] if at >= 0 else Path(peer).name}")
        return " ".join(word for word in words if word)

    def references(self) -> str:
        refs = self.data.get("references")
        if not refs:
            return "No references (timed only)."
        parts = [f"{name}: {c['what']}, {c['seconds']:.1f} s"
                 for name, c in refs.get("converged_by_technique", {}).items()]
        rt = refs.get("raytraced", {})
        if "rays" in rt:
            truth = (f"the ray-traced truth: {rt['rays']} cosine rays a pixel, "
                     f"{rt['seconds']:.1f} s ({rt['backend']}, "
                     f"{rt['rays_per_second'] / 1e6:.1f} M rays/s while tracing)")
        else:
            truth = "the truth: the replayed frame's AO pass"
        return (f"Errors over the {self.data.get('covered_pixels', 0):,} covered pixels against "
                f"{truth}, and against each technique's converged result ({'; '.join(parts)}).")


def _default(record: BenchRecord) -> bool:
    """The record is its technique at its defaults (not interleaved)."""
    if record.interleave:
        return False
    params = technique(record.technique).parameters
    return all(record.params.get(p.name, p.default) == p.default for p in params)


def _number(value, spec: str) -> str:
    return "–" if value is None else format(value, spec).replace("-", "−")


def _stat(record: BenchRecord, key: str, reference: str) -> float | None:
    stats = record.errors.get(reference)
    return None if stats is None else getattr(stats, key)


def _varying(records: list[BenchRecord]) -> set[tuple[str, str]]:
    """(technique, parameter) of the model parameters whose values differ between the
    records of one technique (the bitmask's thicknesses): each record names its value."""
    values: dict[tuple[str, str], set] = {}
    for r in records:
        for p in technique(r.technique).parameters:
            if p.role == "model":
                values.setdefault((r.technique, p.name), set()).add(
                    repr(r.params.get(p.name, p.default)))
    return {key for key, seen in values.items() if len(seen) > 1}


def _setting(record: BenchRecord, varying: set[tuple[str, str]]) -> str:
    """The setting in words: its technique's own ("GTAO 4x8", "64 fibonacci rays"), the
    model values that tell it apart ("thickness 0.1"), interleaved or not, default or not."""
    text = record.setting
    if record.technique.lower() not in text.lower():
        text = f"{record.technique}, {text}"
    for p in technique(record.technique).parameters:
        value = record.params.get(p.name, p.default)
        if p.role == "model" and ((record.technique, p.name) in varying or value != p.default):
            text += f", {p.label} {p.text(value)}"
    if record.interleave:
        text += ", interleaved"
    return text + (" (default)" if _default(record) else "")


def table(run: Run) -> str:
    head = ("| setting | samples | AO ms | frame ms | pass / baseline | RMSE vs truth | "
            "bias vs truth | p99 vs truth | RMSE vs its converged | on the front |")
    rows = [head, "|" + "---|" * head.count(" | ") + "---|"]
    varying = _varying(run.records)
    for r in run.records:
        front = [name for name, key in (("truth", "raytraced"), ("converged", "converged"))
                 if r.pareto.get(key)]
        rows.append("| " + " | ".join([
            _setting(r, varying), str(r.rays), _number(r.ssao_ms, ".1f"),
            _number(r.frame_ms, ".1f"),
            _number(r.floor_ratio, ".2f"), _number(r.rmse("raytraced"), ".4f"),
            _number(_stat(r, "bias", "raytraced"), "+.4f"),
            _number(_stat(r, "p99", "raytraced"), ".2f"), _number(r.rmse("converged"), ".4f"),
            ", ".join(front)]) + " |")
    return "\n".join(rows)


def stamp_line(run: Run) -> str:
    return f"*Measured on {run.where()}.*"


def block(run: Run, page: Path) -> str:
    w, h = run.size
    image = Path(os.path.relpath(IMAGES / f"{run.name}.png", page.parent)).as_posix()
    lines = [
        stamp_line(run), "",
        f"Scene {run.scene}, {w}×{h}, radius {run.config.get('radius', 0.1):g}:", "",
        f"```sh\n{run.command()}\n```", "",
        run.references(), "",
        f"Times are wall-clock medians of {run.config.get('repeat')} runs (milliseconds); "
        "they vary from run to run, by more on a busy machine. \"Samples\" "
        "is the depth reads a pixel makes (rays, kernel offsets, or 2 × slices × steps); "
        "\"pass / baseline\" is the AO pass over its fetch baseline (the same texel "
        "fetches and nothing else), timed back to back; \"on the front\": on the Pareto "
        "front of time against error, against the truth (all techniques together) or "
        "against the technique's converged result (each technique alone).", "",
        table(run), "",
    ]
    without = run.data.get("without_ssao") or {}
    if without:
        lines += [f"SSAO off, the final image alone: the forward pass "
                  f"{without['forward_ms']:.1f} ms, the g-buffer and final passes "
                  f"{without['deferred_ms']:.1f} ms "
                  f"({without['ratio']:.2f}×).", ""]
    lines += peer_table(run)
    lines += [f"![{run.scene}, error against milliseconds ({run.name})]({image})", ""]
    return "\n".join(lines)


def peer_table(run: Run) -> list[str]:
    """``bench --peer``: each GTAO setting's pass against the peer, and how they agree."""
    peer = run.data.get("peer") or {}
    if not peer.get("rows"):
        return []
    rows = [f"Against the peer `{Path(peer['file']).name}` (medians of {peer['repeat']}, "
            "alternating on the same frame; the ratio is the project's pass over the peer "
            "with the project's background early-out; agreement: the share of covered pixels "
            "whose visibilities are within 0.05, and the mean of peer − pass, raw and with "
            "the conventions aligned):", "",
            "| setting | the project's pass ms | peer ms | peer with the early-out ms | "
            "pass / peer with the early-out | raw: within 0.05, mean difference | "
            "aligned: within 0.05, mean difference |",
            "|---|---|---|---|---|---|---|"]
    for r in peer["rows"]:
        rows.append(f"| {r['technique']} {r['slices']}×{r['steps']} | {r['pass_ms']:.1f} | "
                    f"{r['peer_ms']:.1f} | {r['peer_early_out_ms']:.1f} | {r['ratio']:.2f} | "
                    f"{r['agree_within_0.05']:.0%}, {_number(r['mean_difference'], '+.3f')} | "
                    f"{r['aligned_within_0.05']:.0%}, "
                    f"{_number(r['aligned_mean_difference'], '+.3f')} |")
    return [*rows, ""]


def summary(run: Run) -> str:
    """The README's table: each technique at its defaults, from the same JSON."""
    rows = ["| technique, its default | samples | AO pass ms | RMSE vs ray-traced truth | bias |",
            "|---|---|---|---|---|"]
    for r in run.records:
        if _default(r):
            name = _setting(r, set()).removesuffix(" (default)")
            rows.append(f"| {name} | {r.rays} | {_number(r.ssao_ms, '.1f')} | "
                        f"{_number(r.rmse('raytraced'), '.4f')} | "
                        f"{_number(_stat(r, 'bias', 'raytraced'), '+.4f')} |")
    w, h = run.size
    return "\n".join([*rows, "", f"Default scene, {w}×{h}, radius "
                      f"{run.config.get('radius', 0.1):g}, medians of {run.config.get('repeat')} "
                      f"runs (times vary from run to run). {stamp_line(run)}", ""])


def plot_png(run: Run) -> bytes:
    """The bench's plot of the run (``bench --plot``'s panels and figure), its caption
    stamped with the machine, the commit and the date."""
    w, h = run.size
    caption = (f"{run.scene}, {w}x{h}, radius {run.records[0].radius:g}; SSAO pass ms (median "
               f"of {run.config.get('repeat')}) on {run.where()}; "
               f"labels: {point_tags(run.records)}; ringed: Pareto front")
    figure = loglog_panels(plot_panels(run.records),
                           "SSAO [ms]: the pass, plus its blur when interleaved",
                           "RMSE of visibility", caption)
    out = io.BytesIO()
    save_png(figure, out)
    return out.getvalue()


def _update(path: Path, content: bytes, check: bool, changed: list[Path]) -> None:
    if path.exists() and path.read_bytes() == content:
        return
    changed.append(path)
    if not check:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)


def generate(check: bool = False) -> list[Path]:
    """Write (or with ``check``, only find) every generated file that differs; return them."""
    runs = {p.stem: Run(p) for p in sorted(RESULTS.glob("*.json"))}
    if not runs:
        raise SystemExit(f"no bench JSON in {RESULTS}")
    changed: list[Path] = []
    placed: set[str] = set()
    for page in [README, *sorted(PAGES.rglob("*.md"))]:
        text = page.read_text(encoding="utf-8")

        def fill(match: re.Match, page=page) -> str:
            name = match["name"]
            if name == "summary":
                body = summary(runs[SUMMARY_RUN])
            elif name in runs:
                body = block(runs[name], page)
                placed.add(name)
            else:
                raise SystemExit(f"{page.relative_to(ROOT)}: a results block names {name!r}, "
                                 f"which has no docs/results/{name}.json")
            return f"{match[1]}{body}{match[4]}"

        _update(page, BLOCK.sub(fill, text).encode("utf-8"), check, changed)
    missing = sorted(set(runs) - placed)
    if missing:
        raise SystemExit(f"no page has a results block for {', '.join(missing)} "
                         "(<!-- results:start NAME --> ... <!-- results:end -->)")
    for name, run in runs.items():
        _update(IMAGES / f"{name}.png", plot_png(run), check, changed)
    return changed


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true",
                        help="write nothing; exit 1 if a generated file is out of date")
    args = parser.parse_args()
    changed = generate(check=args.check)
    for path in changed:
        print(f"{'out of date' if args.check else 'wrote'} {path.relative_to(ROOT)}")
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main())
