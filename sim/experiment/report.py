"""The report of a run: figures (PNG and SVG) and one Markdown page (and HTML).

The figures are ``groundsim.experiment.figures``'s (the paper's Figs 14.2 and 14.6 to 14.10
in kind, and learning curves); the HTML page shows their SVG, with each caption as its
alt text. A replay page of every recorded trial is written beside it and linked. The
page ``report.md`` (and ``report.html``) holds the tables, the CIs and the paper's
claims (the digest's "result shape") marked held, not held, inconclusive or not tested
by this run (``claims.py`` says how), and each robot variant's cells beside their base
cells (the figures and claims use the base cells only).
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path
from typing import Any

from .analysis import Analysis, analyse
from .claims import ABOUT_EQUAL, Claim, claims
from .claims import fmt_interval as _iv
from .figures import CAPTIONS, maps_figure, paper_figures
from .figures import NAMES as _NAMES
from .spec import Cell
from .store import ResultStore

__all__ = [
    "ABOUT_EQUAL",
    "CAPTIONS",
    "Claim",
    "claims",
    "paper_figures",
    "variant_rows",
    "write_report",
]


def _cost(data: Analysis) -> str:
    """What the stored trials cost: wall time, and CPU time where it was measured."""
    trials = list(data.trials.values())
    wall = sum(t.wall_seconds for t in trials)
    cpu = [t.cpu_seconds for t in trials if t.cpu_seconds is not None]
    text = f"Wall time of the stored trials: {wall:.0f} core-seconds"
    if not cpu:
        return text + " (their CPU time was not measured)."
    text += f"; CPU time: {sum(cpu):.0f} core-seconds"
    if len(cpu) < len(trials):
        text += f" (measured on {len(cpu)} of the {len(trials)} trials)"
    return text + "."


def write_report(run_dir: str | Path, out_dir: str | Path | None = None) -> Path:
    """Write every figure and the report page of the run in ``run_dir`` into
    ``out_dir`` (default ``run_dir/report``); returns the path of ``report.md``."""
    run = Path(run_dir)
    with ResultStore(run / "results.sqlite") as store:
        data = analyse(store)
        out = Path(out_dir) if out_dir is not None else run / "report"
        out.mkdir(parents=True, exist_ok=True)
        figures = _figures(data, store, out)
        replays = _replays(store, out)
    blocks = _page(data, figures) + _replay_blocks(replays)
    page = out / "report.md"
    page.write_text(_markdown(blocks), encoding="utf-8")
    (out / "report.html").write_text(_html(blocks, data.meta.get("name", "run")), encoding="utf-8")
    return page


# ------------------------------------------------------------------- figures


def _figures(data: Analysis, store: ResultStore, out: Path) -> dict[str, str]:
    figs = paper_figures(data, out)
    maps = maps_figure(data, store, out)
    if maps:
        figs["maps"] = maps
    return figs


# ------------------------------------------------------------------- replays


def _replays(store: ResultStore, out: Path) -> list[tuple[str, str]]:
    """Write the replay page of every recorded trial into ``out/replays``; returns
    (trial id, page path relative to ``out``) in trial order."""
    from .replay import load_replay, replay_file_name, write_replay_page

    pages = []
    for trial_id in store.recorded_trials():
        name = f"replays/{replay_file_name(trial_id)}"
        write_replay_page(load_replay(store, trial_id), out / name)
        pages.append((trial_id, name))
    return pages


def _replay_blocks(replays: list[tuple[str, str]]) -> list[Block]:
    if not replays:
        return []
    return [
        ("h2", "Replays"),
        ("p", "Each recorded trial as a page to watch in a browser (it needs no network): "
              "the robots in the objective view, each robot's groundings, the conversations, "
              "and a timeline of the messages and of the goal told, found and given up. "
              "The experiment file's [replay] table chooses the trials; "
              "python -m groundsim.experiment replay RUN_DIR TRIAL --gif FILE draws one iteration "
              "as an animation."),
        ("links", replays),
    ]  # fmt: skip


# ------------------------------------------------------------------- the page

Block = tuple[str, Any]

def _page(data: Analysis, figures: dict[str, str]) -> list[Block]:
    meta = data.meta
    grid = json.loads(meta.get("grid", "{}"))
    n_cells = len(grid.get("cells", []))
    total = n_cells * len(grid.get("seeds", []))
    blocks: list[Block] = [
        ("h1", f"Experiment report: {meta.get('name', '')}"),
        ("p", meta.get("description", "") or "(no description)"),
        ("p", f"Trials stored: {len(data.trials)} of {total} ({n_cells} cells x "
              f"{len(grid.get('seeds', []))} seeds), {grid.get('iterations')} iterations each; "
              f"robot overrides {json.dumps(grid.get('robot', {}))}; world overrides "
              f"{json.dumps(grid.get('world', {}))}; grid hash {meta.get('grid_hash', '')}. "
              f"{_cost(data)}"),
        ("p", "Improvement = 100 x (control mean time to goal - treated mean) / control "
              "mean, a robot that gave up counting the give-up time, paired by seed (the "
              "control arm runs the same start poses and goals). Intervals are 95 % "
              "Student-t intervals over seeds. Consistency: every robot's final groundings "
              "pooled in world coordinates, places merged within 80 cm, the label most "
              "robots hold kept per place; a robot's score is the share of that global "
              "set it holds, averaged over the team. Density: the number of distinct "
              "grounded places in that pool."),
    ]  # fmt: skip
    codes = sorted(v for k, v in meta.items() if k.startswith("code:"))
    note = "" if len(codes) <= 1 else " WARNING: the run was resumed on changed sources."
    blocks.append(("p", f"Source fingerprint(s) of refagent/, sim/ and spec/: "
                        f"{', '.join(codes) or 'none'}.{note}"))  # fmt: skip
    blocks.append(("h2", "The paper's claims (digest, result shape)"))
    blocks.append(("p", "Each verdict rests on a 95 % interval over seeds of a paired "
                        "quantity (arms of one seed share start poses and goals): held when "
                        "the interval lies on the claim's side, not held when it lies on the "
                        "other, inconclusive when it spans the boundary or one seed is all "
                        "there is. Base robot cells only."))  # fmt: skip
    blocks.append(("table", (["claim", "this run", "evidence"], [list(c) for c in claims(data)])))
    variants = variant_rows(data)
    if variants:
        blocks.append(("h2", "Robot variants"))
        blocks.append(("p", "Each variant's cell beside its base cell, on the same seeds "
                            "(so the same start poses and goals) and against the same "
                            "control arm; the difference is paired by seed. Robot overrides "
                            f"of each variant: {json.dumps(grid.get('variants', {}))}."))
        blocks.append(("table", (["cell", "variant", "improvement (%)",
                                  "base improvement (%)", "variant minus base (pp)",
                                  "told & reached", "base told & reached"], variants)))
    blocks.append(("h2", "Cells"))
    header = ["strategy", "variant", "reference", "robots", "arena", "layout", "seeds",
              "time (s)",
              "control (s)", "improvement (%)", "consistency", "density", "made",
              "told & reached", "msgs/it", "meetings/it", "demos/it", "conflicts/it"]  # fmt: skip
    rows = []
    for cell, summary in data.cells.items():
        trials = summary.trials
        n = len(trials)

        def avg(values: list[float]) -> float:
            return sum(values) / len(values) if values else math.nan

        per_it = [t.per_iteration for t in trials]
        conflicts = avg([sum(v for k, v in p.items() if k.startswith("case_")) for p in per_it])
        rows.append([
            _NAMES[cell.strategy], cell.variant or "base",
            "-" if cell.is_control else cell.reference,
            str(cell.team_size), f"{cell.arena}x{cell.arena}", cell.layout, str(n),
            _iv(summary.mean_time), "-" if cell.is_control else _iv(summary.control_time),
            "-" if cell.is_control else _iv(summary.improvement),
            "-" if cell.is_control else _iv(summary.consistency, ""),
            _iv(summary.density), f"{avg([float(t.made) for t in trials]):.1f}",
            f"{avg([t.learnt.get('told_and_reached', 0.0) for t in trials]):.2f}",
            f"{avg([p.get('messages', 0.0) for p in per_it]):.1f}",
            f"{avg([p.get('meetings', 0.0) for p in per_it]):.2f}",
            f"{avg([p.get('demonstrations', 0.0) for p in per_it]):.2f}",
            f"{conflicts:.2f}",
        ])  # fmt: skip
    blocks.append(("table", (header, rows)))
    blocks.append(("p", "time: mean time to goal per robot and iteration; made: groundings "
                        "made over the trial (all robots); told & reached: share of robot-"
                        "iterations where a peer's reference came first and the robot then "
                        "reached the goal; per-iteration columns are means over iterations."))
    blocks.append(("h2", "How robots learnt the goal"))
    learn_rows = []
    for cell, summary in data.cells.items():
        shares = {k: sum(t.learnt.get(k, 0.0) for t in summary.trials) / len(summary.trials)
                  for k in ("found_itself", "told_and_reached", "told_not_reached",
                            "not_learnt")}  # fmt: skip
        learn_rows.append([cell.key] + [f"{v:.2f}" for v in shares.values()])
    blocks.append(("table", (["cell", "found itself", "told and reached", "told, gave up",
                              "gave up untold"], learn_rows)))  # fmt: skip
    blocks.append(("h2", "Figures"))
    for key, file in figures.items():
        caption = figure_caption(key)
        blocks.append(("h3", caption))
        blocks.append(("img", (file, caption)))
    return blocks


def figure_caption(key: str) -> str:
    """The caption of a figure by its key (``CAPTIONS``, with the arena size if any)."""
    base, _, size = key.rpartition("_") if key[-1].isdigit() else (key, "", "")
    return CAPTIONS.get(base, key) + (f", {size}x{size} m arena" if size else "")


def variant_rows(data: Analysis) -> list[list[str]]:
    """One row per variant cell: its improvement, its base cell's, and the paired
    difference, with how often a told robot reached the goal in each."""

    def told(cell: Cell) -> str:
        summary = data.cells.get(cell)
        if summary is None:
            return "n/a"
        shares = [t.learnt.get("told_and_reached", 0.0) for t in summary.trials]
        return f"{sum(shares) / len(shares):.2f}"

    rows = []
    for cell in data.variant_cells():
        base = cell.base()
        rows.append([
            base.key, cell.variant, _iv(data.group("improvement", [cell])),
            _iv(data.group("improvement", [base])),
            _iv(data.difference("improvement", [cell], [base])), told(cell), told(base),
        ])  # fmt: skip
    return rows


def _markdown(blocks: list[Block]) -> str:
    lines: list[str] = []
    for kind, value in blocks:
        if kind in ("h1", "h2", "h3"):
            lines += ["#" * int(kind[1]) + " " + value, ""]
        elif kind == "p":
            lines += [value, ""]
        elif kind == "img":
            file, caption = value
            lines += [f"![{caption}]({file})", ""]
        elif kind == "links":
            lines += [f"- [{text}]({href})" for text, href in value] + [""]
        elif kind == "table":
            header, rows = value
            lines.append("| " + " | ".join(header) + " |")
            lines.append("|" + " --- |" * len(header))
            lines += ["| " + " | ".join(str(c).replace("|", "/") for c in r) + " |" for r in rows]
            lines.append("")
    return "\n".join(lines)


def _html(blocks: list[Block], title: str) -> str:
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<title>{html.escape(title)}</title><style>body{{font-family:sans-serif;"
        "max-width:1200px;margin:auto}table{border-collapse:collapse;font-size:13px}"
        "td,th{border:1px solid #ccc;padding:2px 6px}img{max-width:100%}"
        "figure{margin:1em 0}</style></head><body>",
    ]
    for kind, value in blocks:
        if kind in ("h1", "h2", "h3", "p"):
            parts.append(f"<{kind}>{html.escape(value)}</{kind}>")
        elif kind == "img":
            file, caption = value
            svg = html.escape(file.removesuffix(".png") + ".svg")
            # the heading above says the caption; the alt text says it to a screen reader
            parts.append(f"<figure><img src='{svg}' alt='{html.escape(caption)}'></figure>")
        elif kind == "links":
            parts.append("<ul>" + "".join(f"<li><a href='{html.escape(href)}'>"
                                          f"{html.escape(text)}</a></li>" for text, href in value)
                         + "</ul>")  # fmt: skip
        elif kind == "table":
            header, rows = value
            parts.append("<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header)
                         + "</tr>")  # fmt: skip
            for r in rows:
                parts.append("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r)
                             + "</tr>")  # fmt: skip
            parts.append("</table>")
    parts.append("</body></html>")
    return "\n".join(parts)



