"""``flocke claims DIR …``: the claims register decided on result directories, as ``report.md``.

One row per claim of `flocke.experiments.register`: the paper's figure, flocke's, the Δ [CI]
it rests on, the verdict, and for an undecidable claim the sweep that would decide it; then
how each claim is decided, the sources, and where flocke's defaults differ from the paper's
(`flocke.config.departures`). Given departure runs (result directories run with one of flocke's
departures undone or changed), a sensitivity table: each claim's verdict under flocke's defaults
beside its verdict on each departure's runs, so a reader sees which verdicts are robust.
``claims.json`` holds the same verdicts as data.
"""

from __future__ import annotations

import json
import shlex
from dataclasses import dataclass
from pathlib import Path

from flocke.body import registry
from flocke.config.departures import departures, departures_markdown
from flocke.experiments.evidence import Evidence, departure_source
from flocke.experiments.register import REGISTER, UNDECIDABLE, decide_all

REPORT_FILE = "report.md"
JSON_FILE = "claims.json"


@dataclass(frozen=True)
class Departure:
    """Runs made with one departure from flocke's defaults: the conditions of ``path`` with ``ablation``
    ("" = the directory's baseline conditions), decided as if they were the defaults."""

    name: str
    path: Path
    ablation: str = ""

    def evidence(self) -> Evidence:
        """Its conditions (`ConfigError` where ``path`` holds none with ``ablation``)."""
        return Evidence(departure_source(self.name, self.path, self.ablation))

    @property
    def where(self) -> str:
        """``dir`` or ``dir @ ablation``."""
        return f"`{self.path.name}`" + (f" @ `{self.ablation}`" if self.ablation else "")


def parse_departure(text: str) -> Departure:
    """``NAME=DIR`` or ``NAME=DIR@ABLATION`` (`ValueError` naming the bad text otherwise)."""
    name, sep, rest = text.partition("=")
    path, _, ablation = rest.partition("@")
    if not sep or not name.strip() or not path.strip():
        raise ValueError(f"--departure {text!r}: expected NAME=DIR or NAME=DIR@ABLATION")
    return Departure(name.strip(), Path(path.strip()), ablation.strip())


def sensitivity(ev: Evidence, deps: list[tuple[Departure, Evidence]], base: list | None = None) -> list[dict]:
    """Per claim: its verdict on ``ev`` (``base``: `decide_all` of it, if already made) and on each departure's
    evidence (only the claims some departure's runs decide; a claim decided from the configuration alone is
    left out)."""
    base = decide_all(ev) if base is None else base
    per = [(d, dict((c.id, v) for c, v in decide_all(dev))) for d, dev in deps]
    no_runs = {c.id for c, v in decide_all(Evidence([])) if v.verdict != UNDECIDABLE}  # decided by the schema
    rows = []
    for c, v in base:
        cells = {d.name: verdicts[c.id] for d, verdicts in per}
        if c.id in no_runs or all(x.verdict == UNDECIDABLE for x in cells.values()):
            continue
        rows.append({"id": c.id, "default": v, "departures": cells})
    return rows


def sensitivity_markdown(deps: list[tuple[Departure, Evidence]], rows: list[dict]) -> list[str]:
    """The sensitivity section's lines from `sensitivity`'s ``rows`` (empty without departures)."""
    if not deps:
        return []
    md = [
        "",
        "## How the verdicts depend on flocke's departures",
        "",
        "Each column decides the register on runs made with one departure from flocke's defaults, read as if "
        "they were the defaults (a claim whose conditions those runs lack: —). A verdict that differs from the "
        "defaults' is in bold; the flocke figure it rests on follows it.",
        "",
        "| Departure | Runs |",
        "|---|---|",
    ]
    md += [f"| {_cell(d.name)} | {d.where} |" for d, _ in deps]
    md += ["", "| Claim | flocke's defaults | " + " | ".join(_cell(d.name) for d, _ in deps) + " |"]
    md.append("|---|---|" + "---|" * len(deps))
    for row in rows:
        base = row["default"]
        cells = []
        for d, _ in deps:
            v = row["departures"][d.name]
            if v.verdict == UNDECIDABLE:
                cells.append("—")
                continue
            word = f"**{v.verdict}**" if v.verdict != base.verdict else v.verdict
            cells.append(f"{word}: {_cell(v.flocke)}")
        first = "—" if base.verdict == UNDECIDABLE else f"{base.verdict}: {_cell(base.flocke)}"
        md.append(f"| {row['id']} | {first} | " + " | ".join(cells) + " |")
    return md


def _cell(text: str) -> str:
    return (text or "—").replace("|", "\\|").replace("\n", " ")


def claims_markdown(
    ev: Evidence,
    command: str = "",
    deps: list[tuple[Departure, Evidence]] = (),
    decided: list | None = None,
    rows: list[dict] | None = None,
) -> str:
    """The report's Markdown (see the module docstring); ``decided`` (`decide_all` of ``ev``) and ``rows``
    (`sensitivity`) are computed here unless given."""
    decided = decide_all(ev) if decided is None else decided
    deps = list(deps)
    if rows is None:
        rows = sensitivity(ev, deps, decided) if deps else []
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
    md += sensitivity_markdown(deps, rows)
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


def claims_records(ev: Evidence, decided: list | None = None) -> list[dict]:
    """The verdicts as data (one dict per claim; ``decided``: `decide_all` of ``ev``, if already made)."""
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
        for c, v in (decide_all(ev) if decided is None else decided)
    ]


def write_claims_report(
    dirs: list[Path], out: Path, argv: list[str] | None = None, departures_run: list[Departure] = ()
) -> Path:
    """Decides the register on ``dirs`` (and on each of ``departures_run``) and writes ``report.md`` and
    ``claims.json`` under ``out``.

    Both are computed before either is written, so a bad source leaves nothing half-written.
    """
    ev = Evidence.load(dirs)
    deps = [(d, d.evidence()) for d in departures_run]
    command = "flocke claims " + " ".join(shlex.quote(a) for a in argv) if argv is not None else ""
    decided = decide_all(ev)
    rows = sensitivity(ev, deps, decided) if deps else []
    text = claims_markdown(ev, command, deps, decided, rows)
    doc = {"claims": claims_records(ev, decided), "sources": ev.sources()}
    if deps:
        doc["sensitivity"] = {
            "departures": [{"name": d.name, "path": d.path.name, "ablation": d.ablation} for d, _ in deps],
            "verdicts": {
                row["id"]: {"default": row["default"].verdict}
                | {name: v.verdict for name, v in row["departures"].items()}
                for row in rows
            },
        }
    data = json.dumps(doc, indent=2, ensure_ascii=False) + "\n"
    out.mkdir(parents=True, exist_ok=True)
    (out / JSON_FILE).write_text(data)
    path = out / REPORT_FILE
    path.write_text(text)
    return path
