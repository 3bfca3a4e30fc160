"""``flocke claims DIR …``: the claims register decided on result directories, as ``report.md``.

One row per claim of `flocke.experiments.register`: the paper's figure, flocke's, the Δ [CI]
it rests on, the verdict, and for an undecidable claim the sweep that would decide it; then
how each claim is decided, the sources, and where flocke's defaults differ from the paper's
(`flocke.config.departures`). ``claims.json`` holds the same verdicts as data.
"""

from __future__ import annotations

import json
import shlex
from pathlib import Path

from flocke.body import registry
from flocke.config.departures import departures, departures_markdown
from flocke.experiments.evidence import Evidence
from flocke.experiments.register import REGISTER, UNDECIDABLE, decide_all

REPORT_FILE = "report.md"
JSON_FILE = "claims.json"


def _cell(text: str) -> str:
    return (text or "—").replace("|", "\\|").replace("\n", " ")


def claims_markdown(ev: Evidence, command: str = "") -> str:
    """The report's Markdown (see the module docstring)."""
    decided = decide_all(ev)
    counts: dict[str, int] = {}
    for _, v in decided:
        counts[v.verdict] = counts.get(v.verdict, 0) + 1
    md = ["# The paper's claims, decided on flocke's results", ""]
    md.append(
        f"{len(REGISTER)} claims: " + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())) + ". "
        "Each rule is fixed in `flocke/experiments/register.py`: the five claims of the sweep report keep the "
        "rules fixed before the Go2 ablation ran (`flocke/experiments/claims.py`); the others were written with "
        "the committed results in view and decide the sweeps of `examples/claims/` before those run. A claim is "
        "decided within one result directory, the first given that holds all its conditions."
    )
    if command:
        md += ["", f"Made by `{command}`."]
    tables_only = [s for s in ev.sources() if all(c.summaries is None for c in ev.conds if c.source == s)]
    if tables_only:
        md += [
            "",
            "Sources without per-seed records (" + ", ".join(f"`{s}`" for s in tables_only) + ") give "
            "each condition's mean, sample std and n only: their Δ is unpaired, s.e. = √(s_a²/n_a + s_b²/n_b), "
            "CI = Δ ± 1.96 s.e. A sweep directory or a report with `runs.jsonl` gives the paired Δ over seeds "
            "with its bootstrap 95 % CI (`flocke.experiments.paired`).",
        ]
    md += ["", "## Verdicts", ""]
    md += [
        "| Claim | Paper | flocke | Δ [95 % CI] | Verdict | Decided from / would be decided by |",
        "|---|---|---|---|---|---|",
    ]
    for c, v in decided:
        where = f"needs {c.sweep}" if v.verdict == UNDECIDABLE else f"`{v.source}`"
        flocke = v.flocke if v.verdict != UNDECIDABLE or not v.why else f"{v.flocke} ({v.why})"
        md.append(
            f"| **{c.id}**: {_cell(c.wording)} | {_cell(c.where)}: {_cell(c.paper)} | {_cell(flocke)} | "
            f"{_cell(v.delta)} | **{v.verdict}** | {_cell(where)} |"
        )
    md += ["", "## How each claim is decided", ""]
    md += ["| Claim | Metric | Test and verdict rule | Control it needs | Sweep |", "|---|---|---|---|---|"]
    for c in REGISTER:
        md.append(f"| {c.id} | {_cell(c.metric)} | {_cell(c.test)} | {_cell(c.control)} | {_cell(c.sweep)} |")
    md += ["", "## Sources", ""]
    for s in ev.sources():
        conds = [c for c in ev.conds if c.source == s]
        kind = "per-seed summaries" if all(c.summaries is not None for c in conds) else "tables only"
        md.append(f"- `{s}` ({kind}): " + ", ".join(f"{c.label} ({c.body}, n={c.n})" for c in conds))
    md += [
        "",
        "## Where flocke differs from the paper",
        "",
        "Every setting whose default, body default or value in configuration A, B or C is not the value the "
        "paper states (`flocke config differs`, from the schema's `paper=` values).",
        "",
        departures_markdown(departures(registry.CONFIG_DEFAULTS, registry.CONFIG_DEPARTURES)),
    ]
    return "\n".join(md) + "\n"


def claims_records(ev: Evidence) -> list[dict]:
    """The verdicts as data (one dict per claim)."""
    return [
        {
            "id": c.id,
            "where": c.where,
            "wording": c.wording,
            "paper": c.paper,
            "metric": c.metric,
            "test": c.test,
            "control": c.control,
            "sweep": c.sweep,
            "verdict": v.verdict,
            "flocke": v.flocke,
            "delta": v.delta,
            "why": v.why,
            "source": v.source,
        }
        for c, v in decide_all(ev)
    ]


def write_claims_report(dirs: list[Path], out: Path, argv: list[str] | None = None) -> Path:
    """Decides the register on ``dirs`` and writes ``report.md`` and ``claims.json`` under ``out``.

    Both are computed before either is written, so a bad source leaves nothing half-written.
    """
    ev = Evidence.load(dirs)
    command = "flocke claims " + " ".join(shlex.quote(a) for a in argv) if argv is not None else ""
    text = claims_markdown(ev, command)
    data = json.dumps({"claims": claims_records(ev), "sources": ev.sources()}, indent=2, ensure_ascii=False) + "\n"
    out.mkdir(parents=True, exist_ok=True)
    (out / JSON_FILE).write_text(data)
    path = out / REPORT_FILE
    path.write_text(text)
    return path
