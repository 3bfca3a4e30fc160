"""The paper's Go2 claims (§5.6, §6.5, §6.6), evaluated on our measurements.

Each claim gets a fixed, stated rule, decided from the data alone — the thresholds are
set here once and never tuned toward the paper's numbers:

1. **B1 ≥ A1** — mean distance of B on flat at least that of A on flat.
2. **σ(B1) far below σ(PPO)** — the seed std of B1's distance at most a third of PPO's
   on flat ("far below"; the paper reports 11.6× lower). Needs ≥ 2 seeds each.
3. **B1 ≈ 3.5× PPO** — mean distance of B1 over PPO flat within 25 % of 3.5 (2.625–4.375).
4. **Zero falls in B** — every seed of B1 and B2 without a fall.
5. **C below B** — mean distance of C under B on each terrain measured (C1 < B1, C2 < B2).

These are the claims one sweep report decides; every claim of the paper, with these five
under the same rules, is the claims register (`flocke.experiments.register`, ``flocke claims``).
Only un-ablated Go2 conditions count. A claim whose conditions were not run is "not
measured"; one measured at another step count than the paper's 50,000 says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from flocke.experiments import paper_figures
from flocke.experiments.tables import Condition

HOLDS, FAILS, NOT_MEASURED = "holds", "does not hold", "not measured"
FAR_BELOW = 3.0  # claim 2: σ(PPO) / σ(B1) at least this
RATIO, RATIO_TOLERANCE = 3.5, 0.25  # claim 3: B1 / PPO within ±25 % of 3.5


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and our verdict.

    Attributes:
        claim: the paper's statement.
        rule: the test applied to our data.
        verdict: ``holds``, ``does not hold`` or ``not measured``.
        evidence: our numbers behind the verdict.
        paper: the paper's numbers.
    """

    claim: str
    rule: str
    verdict: str
    evidence: str
    paper: str


def _pick(conds: list[Condition]) -> tuple[dict[tuple[str, str], Condition], int | None]:
    """The un-ablated Go2 conditions at one step count (the paper's 50,000 if run, else the largest)."""
    base = [c for c in conds if c.body == paper_figures.PAPER_BODY and not c.ablation]
    steps = sorted({c.steps for c in base})
    if not steps:
        return {}, None
    chosen = paper_figures.PAPER_STEPS if paper_figures.PAPER_STEPS in steps else steps[-1]
    return {(c.config, c.terrain): c for c in base if c.steps == chosen}, chosen


def _paired(a: Condition, b: Condition, metric: str = "distance_m") -> str:
    """'; paired Δ (b − a) over shared seeds with s.e. and bootstrap 95 % CI', or '' with < 2 shared seeds."""
    from flocke.experiments.paired import by_seed, paired

    try:
        p = paired(by_seed([r.summary for r in a.runs], metric), by_seed([r.summary for r in b.runs], metric))
    except ValueError:
        return ""
    return (
        f"; paired Δ {b.label} − {a.label} {p.delta:+.2f} m (s.e. {p.se:.2f}, "
        f"95 % CI [{p.ci_low:+.2f}, {p.ci_high:+.2f}], n={p.n})"
    )


def _d(c: Condition) -> str:
    st = c.stat("distance_m")
    return f"{c.label} {st.cell(2)} m (n={st.n})"


def evaluate(conds: list[Condition]) -> tuple[list[Claim], int | None]:
    """Every claim's verdict, and the step count it was measured at (None if nothing applies)."""
    by, steps = _pick(conds)
    get = by.get
    claims = []

    # 1. B1 >= A1
    a1, b1, ppo1 = get(("A", "flat")), get(("B", "flat")), get(("ppo", "flat"))
    rule = "mean distance of B1 ≥ mean distance of A1"
    paper = "B1 45.15 ± 0.67 m vs A1 40.73 ± 6.14 m"
    if a1 and b1:
        ma, mb = a1.stat("distance_m").mean, b1.stat("distance_m").mean
        ev = f"{_d(b1)} vs {_d(a1)}{_paired(a1, b1)}"
        claims.append(Claim("B1 ≥ A1 (distance)", rule, HOLDS if mb >= ma else FAILS, ev, paper))
    else:
        claims.append(Claim("B1 ≥ A1 (distance)", rule, NOT_MEASURED, _missing(("B1", b1), ("A1", a1)), paper))

    # 2. sigma(B1) far below sigma(PPO)
    rule = f"σ(PPO flat) / σ(B1) ≥ {FAR_BELOW:g} (sample std of distance over seeds)"
    paper = "σ(B1) 0.67 m vs σ(PPO) 7.78 m (11.6× lower)"
    if b1 and ppo1 and b1.stat("distance_m").std is not None and ppo1.stat("distance_m").std is not None:
        sb, sp = b1.stat("distance_m").std, ppo1.stat("distance_m").std
        ratio = math.inf if sb == 0 else sp / sb
        verdict = HOLDS if ratio >= FAR_BELOW else FAILS
        ev = f"σ(B1) {sb:.2f} m vs σ(PPO) {sp:.2f} m: {ratio:.1f}× lower"
        claims.append(Claim("σ(B1) far below σ(PPO)", rule, verdict, ev, paper))
    else:
        why = _missing(("B1", b1), ("PPO flat", ppo1)) or "needs at least 2 seeds of each"
        claims.append(Claim("σ(B1) far below σ(PPO)", rule, NOT_MEASURED, why, paper))

    # 3. B1 ~ 3.5x PPO
    lo, hi = RATIO * (1 - RATIO_TOLERANCE), RATIO * (1 + RATIO_TOLERANCE)
    rule = f"mean distance B1 / PPO flat within {lo:.3f}–{hi:.3f} (3.5 ± 25 %)"
    paper = "45.15 m / 12.83 m = 3.5×"
    if b1 and ppo1:
        mb, mp = b1.stat("distance_m").mean, ppo1.stat("distance_m").mean
        ratio = math.inf if mp == 0 else mb / mp
        verdict = HOLDS if lo <= ratio <= hi else FAILS
        claims.append(Claim("B1 ≈ 3.5× PPO (distance)", rule, verdict, f"{_d(b1)} vs {_d(ppo1)}: {ratio:.2f}×", paper))
    else:
        claims.append(Claim("B1 ≈ 3.5× PPO (distance)", rule, NOT_MEASURED, _missing(("B1", b1), ("PPO", ppo1)), paper))

    # 4. zero falls in B
    bs = [c for c in (b1, get(("B", "hilly"))) if c]
    rule = "no seed of B1 or B2 falls"
    paper = "B1 0.0 ± 0.0, B2 0.0 ± 0.0 falls"
    if bs:
        falls = {c.label: sorted((r.summary["seed"], r.summary["falls"]) for r in c.runs) for c in bs}
        verdict = HOLDS if all(f == 0 for v in falls.values() for _, f in v) else FAILS
        ev = "; ".join(f"{k}: falls per seed {', '.join(f'{s}: {f}' for s, f in v)}" for k, v in falls.items())
        claims.append(Claim("Zero falls in B", rule, verdict, ev, paper))
    else:
        claims.append(Claim("Zero falls in B", rule, NOT_MEASURED, "B was not run", paper))

    # 5. C below B
    pairs = [(get(("C", t)), get(("B", t))) for t in ("flat", "hilly")]
    pairs = [(c, b) for c, b in pairs if c and b]
    rule = "mean distance of C < that of B on every terrain measured (C1 < B1, C2 < B2)"
    paper = "C1 22.35 vs B1 45.15 m; C2 20.21 vs B2 23.55 m"
    if pairs:
        ok = [c.stat("distance_m").mean < b.stat("distance_m").mean for c, b in pairs]
        ev = "; ".join(f"{_d(c)} vs {_d(b)}{_paired(b, c)}" for c, b in pairs)
        claims.append(Claim("C below B (distance)", rule, HOLDS if all(ok) else FAILS, ev, paper))
    else:
        claims.append(Claim("C below B (distance)", rule, NOT_MEASURED, "needs C and B on the same terrain", paper))
    return claims, steps


def _missing(*named: tuple[str, Condition | None]) -> str:
    gone = [n for n, c in named if c is None]
    return f"not run: {', '.join(gone)}" if gone else ""


def claims_markdown(conds: list[Condition]) -> str:
    """The claims section of the report (a table and the rules' source)."""
    claims, steps = evaluate(conds)
    lines = []
    if steps is not None and steps != paper_figures.PAPER_STEPS:
        lines.append(
            f"**Measured at {steps:,} steps per run, not the paper's {paper_figures.PAPER_STEPS:,}:** "
            "the verdicts describe this sweep, not a test of the paper's 50k-step figures.\n"
        )
    lines.append("| Claim | Verdict | Our measurement | Paper | Rule |")
    lines.append("|---|---|---|---|---|")
    for c in claims:
        lines.append(f"| {c.claim} | **{c.verdict}** | {c.evidence} | {c.paper} | {c.rule} |")
    return "\n".join(lines) + "\n"
