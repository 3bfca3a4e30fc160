"""The claims register: every claim of the paper, the test that decides it and its verdict rule.

Each entry names the paper's section, figure or table and its wording, the metric, the test
(a Δ over seeds with s.e. and 95 % CI, `flocke.experiments.evidence.delta`, or a threshold),
the control it needs and the sweep file that runs that control. The rules are fixed here and
never tuned toward the paper's numbers: the five the sweep report decides keep the rules of
`flocke.experiments.claims`, fixed before the Go2 ablation ran; the others were written with the
committed results in view, and decide the runs of ``examples/claims/`` before those are made.
A claim whose conditions no given result directory holds is *undecidable*, with the runs it needs.

Conditions are compared within one result directory (a source) only, the first given that
holds all of them: sources differ in their settings (docs/results/README.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from flocke.config import schema
from flocke.configure import resolve
from flocke.experiments import claims as sweep_claims
from flocke.experiments import paper_figures
from flocke.experiments.evidence import CondData, Delta, Evidence, delta

HOLDS, FAILS, UNDECIDABLE = "holds", "does not hold", "undecidable"
Z95 = 1.96
PAPER_N = paper_figures.PAPER_SEEDS_N
SWEEPS = "examples/claims"  # the sweep files of the controls below


@dataclass(frozen=True)
class Verdict:
    """A claim decided on the evidence.

    Attributes:
        verdict: ``holds``, ``does not hold`` or ``undecidable``.
        flocke: flocke's figure behind it.
        delta: the Δ [CI] it rests on ('' for a threshold rule).
        why: for an undecidable claim, the runs it lacks.
        source: the result directory it was decided from.
    """

    verdict: str
    flocke: str
    delta: str = ""
    why: str = ""
    source: str = ""


@dataclass(frozen=True)
class ClaimSpec:
    """One claim of the paper and how flocke decides it.

    Attributes:
        id: a short stable name.
        where: the paper's section, figure or table.
        wording: the paper's claim, short.
        paper: the paper's figure.
        metric: what is measured.
        test: the test and the verdict rule.
        control: the conditions it needs.
        sweep: the sweep file that runs them.
        decide: the rule, on the evidence.
    """

    id: str
    where: str
    wording: str
    paper: str
    metric: str
    test: str
    control: str
    sweep: str
    decide: Callable[[Evidence], Verdict]


def _undecidable(needs: str) -> Verdict:
    return Verdict(UNDECIDABLE, "—", why=f"not run: {needs}")


def _m(c: CondData, metric: str, decimals: int = 2, unit: str = "") -> str:
    st = c.stat(metric)
    return f"{c.label} {st.cell(decimals)}{unit} (n={st.n})"


def _src(conds: list[CondData]) -> str:
    return conds[0].source if conds else ""


def _direction(d: Delta | None, sign: int) -> str:
    """HOLDS if the whole CI lies on the claimed side of 0 (sign +1: Δ > 0), FAILS otherwise."""
    if d is None or d.ci_low is None:
        return UNDECIDABLE
    return HOLDS if (d.ci_low > 0 if sign > 0 else d.ci_high < 0) else FAILS


# ------------------------------------------------------------------ rule makers
def table3_row(config: str, terrain: str) -> Callable[[Evidence], Verdict]:
    """flocke's mean distance against the paper's: holds if |Δ| ≤ 1.96 · √(s²/n + s_paper²/10)."""
    p = paper_figures.TABLE3[(config, terrain)]

    def decide(ev: Evidence) -> Verdict:
        got = ev.find((config, terrain, ""))
        if not got:
            return _undecidable(f"{_name((config, terrain, ''))} (Go2, 10 seeds, 50k steps); the Go2 ablation")
        st = got[0].stat("distance_m")
        if st.mean is None or st.std is None:
            return Verdict(UNDECIDABLE, _m(got[0], "distance_m"), why="needs ≥ 2 seeds", source=_src(got))
        d = st.mean - p.distance[0]
        se = (st.std**2 / st.n + p.distance[1] ** 2 / PAPER_N) ** 0.5
        verdict = HOLDS if abs(d) <= Z95 * se else FAILS
        dt = f"{d:+.2f} m [{d - Z95 * se:+.2f}, {d + Z95 * se:+.2f}] (flocke − paper, unpaired, n={st.n} vs 10)"
        return Verdict(verdict, _m(got[0], "distance_m", unit=" m"), dt, source=_src(got))

    return decide


def _directional(a: tuple, b: tuple, metric: str, sign: int, unit: str = "", decimals: int = 2, body: str = "go2"):
    """Δ = b − a of ``metric`` on the claimed side of 0 (the whole 95 % CI)."""

    def decide(ev: Evidence) -> Verdict:
        got = ev.find(a, b, body=body)
        if not got:
            return _undecidable(" and ".join(_name(x, body) for x in (a, b)))
        d = delta(got[0], got[1], metric)
        fig = f"{_m(got[1], metric, decimals, unit)} vs {_m(got[0], metric, decimals, unit)}"
        return Verdict(_direction(d, sign), fig, d.text(unit, decimals) if d else "—", source=_src(got))

    return decide


def _name(cond: tuple, body: str = "go2") -> str:
    config, terrain, ablation = cond
    label = {"flat": "1", "hilly": "2"}.get(terrain, terrain)
    base = f"PPO {terrain}" if config == "ppo" else f"{config}{label}"
    return f"{base}{' / ' + ablation if ablation else ''}{'' if body == 'go2' else f' ({body})'}"


BASE = [(c, t, "") for c in ("A", "B", "C", "ppo") for t in ("flat", "hilly")]
BIO = [(c, t, "") for c in ("A", "B", "C") for t in ("flat", "hilly")]


def _zero_falls(conds: list[tuple]) -> Callable[[Evidence], Verdict]:
    def decide(ev: Evidence) -> Verdict:
        got = ev.find(*conds)
        if not got:
            return _undecidable(", ".join(_name(c) for c in conds))
        falls = [c.stat("falls") for c in got]
        # falls are counts ≥ 0: a mean of 0 means no seed fell
        verdict = HOLDS if all(f.mean == 0 for f in falls) else FAILS
        return Verdict(verdict, "; ".join(_m(c, "falls", 1) for c in got), source=_src(got))

    return decide


def b1_lowest_variance(ev: Evidence) -> Verdict:
    """σ(B1) below σ of every other Go2 condition of Table 3."""
    got = ev.find(*BASE)
    if not got:
        return _undecidable("the eight Table 3 conditions")
    sd = {c.label: c.stat("distance_m").std for c in got}
    low = min(sd, key=lambda k: sd[k] if sd[k] is not None else float("inf"))
    verdict = HOLDS if low == "B1" and list(sd.values()).count(sd["B1"]) == 1 else FAILS
    return Verdict(verdict, f"σ(B1) {sd['B1']:.2f} m; lowest: {low} {sd[low]:.2f} m", source=_src(got))


def c1_highest_variance_and_falls(ev: Evidence) -> Verdict:
    """σ(C1) the largest of Table 3 and C1 the only condition with ≥ 1 fall per run on average."""
    got = ev.find(*BASE)
    if not got:
        return _undecidable("the eight Table 3 conditions")
    sd = {c.label: c.stat("distance_m").std or 0.0 for c in got}
    falls = {c.label: c.stat("falls").mean or 0.0 for c in got}
    high = max(sd, key=sd.get)
    substantial = sorted(k for k, f in falls.items() if f >= 1.0)
    verdict = HOLDS if high == "C1" and substantial == ["C1"] else FAILS
    fig = f"largest σ: {high} {sd[high]:.2f} m (C1 {sd['C1']:.2f}); ≥ 1 fall/run: {', '.join(substantial) or 'none'}"
    return Verdict(verdict, fig, source=_src(got))


def c2_steadier_than_c1(ev: Evidence) -> Verdict:
    """σ(C2) < σ(C1) and mean falls C2 < C1."""
    got = ev.find(("C", "flat", ""), ("C", "hilly", ""))
    if not got:
        return _undecidable("C1 and C2")
    c1, c2 = got
    s1, s2 = c1.stat("distance_m").std, c2.stat("distance_m").std
    f1, f2 = c1.stat("falls").mean, c2.stat("falls").mean
    if s1 is None or s2 is None:
        return Verdict(UNDECIDABLE, "—", why="needs ≥ 2 seeds", source=_src(got))
    verdict = HOLDS if s2 < s1 and f2 < f1 else FAILS
    d = delta(c1, c2, "falls")
    return Verdict(
        verdict,
        f"σ C2 {s2:.2f} vs C1 {s1:.2f} m; falls C2 {f2:.1f} vs C1 {f1:.1f}",
        f"falls {d.text('', 1)}" if d else "",
        source=_src(got),
    )


def b1_competence_every_seed(ev: Evidence) -> Verdict:
    """Every seed of B1 at actor competence ≥ 0.995 (1.00 at two decimals)."""
    got = ev.find(("B", "flat", ""))
    if not got:
        return _undecidable("B1")
    c = got[0]
    per = c.per_seed("actor_competence")
    st = c.stat("actor_competence")
    if per:
        verdict = HOLDS if min(per.values()) >= 0.995 else FAILS
        return Verdict(verdict, f"{_m(c, 'actor_competence')}; lowest seed {min(per.values()):.2f}", source=c.source)
    if st.mean is None:
        return Verdict(UNDECIDABLE, "—", why="B1 reports no actor competence", source=c.source)
    if st.mean < 0.995:  # competence ≤ 1: all seeds ≥ 0.995 would make the mean ≥ 0.995
        return Verdict(FAILS, _m(c, "actor_competence"), source=c.source)
    if st.std == 0:
        return Verdict(HOLDS, _m(c, "actor_competence"), source=c.source)
    return Verdict(UNDECIDABLE, _m(c, "actor_competence"), why="needs per-seed values (runs.jsonl)", source=c.source)


def non_locomotion_share(ev: Evidence) -> Verdict:
    """B1, C1 and C2 each spend 28.5–37.5 % of the run outside walking (the paper's 29–37 %)."""
    got = ev.find(("B", "flat", ""), ("C", "flat", ""), ("C", "hilly", ""))
    if not got:
        return _undecidable("B1, C1, C2 with behaviours")
    means = [c.stat("non_locomotion").mean for c in got]
    if any(m is None for m in means):
        return Verdict(UNDECIDABLE, "—", why="no behaviour times recorded", source=_src(got))
    verdict = HOLDS if all(28.5 <= m <= 37.5 for m in means) else FAILS
    return Verdict(verdict, "; ".join(_m(c, "non_locomotion", 1, " %") for c in got), source=_src(got))


def alert_dominates(ev: Evidence) -> Verdict:
    """Alert the largest non-walking behaviour of B1, C1 and C2."""
    got = ev.find(("B", "flat", ""), ("C", "flat", ""), ("C", "hilly", ""))
    if not got:
        return _undecidable("B1, C1, C2 with behaviours")
    tops = []
    for c in got:
        shares = {m[len("behavior.") :]: s.mean for m, s in c.stats.items() if m.startswith("behavior.")}
        if c.summaries is not None:
            names = {b for s in c.summaries for b in (s.get("behavior_time") or {})}
            shares = {b: c.stat(f"behavior.{b}").mean for b in names}
        shares.pop("walk", None)
        if not shares:
            return Verdict(UNDECIDABLE, "—", why="no behaviour times recorded", source=_src(got))
        top = max(shares, key=lambda b: shares[b] or 0.0)
        tops.append((c.label, top, shares[top], shares.get("alert") or 0.0))
    verdict = HOLDS if all(t == "alert" for _, t, _, _ in tops) else FAILS
    fig = "; ".join(f"{lab}: {t} {v:.1f} % (alert {a:.1f} %)" for lab, t, v, a in tops)
    return Verdict(verdict, fig, source=_src(got))


def terrain_asymmetry(ev: Evidence) -> Verdict:
    """B's relative loss flat → hilly exceeds C's by ≥ 20 percentage points (paper: 48 vs 10)."""
    got = ev.find(("B", "flat", ""), ("B", "hilly", ""), ("C", "flat", ""), ("C", "hilly", ""))
    if not got:
        return _undecidable("B1, B2, C1, C2")
    b1, b2, c1, c2 = (c.stat("distance_m").mean for c in got)
    loss_b, loss_c = 100 * (1 - b2 / b1), 100 * (1 - c2 / c1)
    verdict = HOLDS if loss_b - loss_c >= 20.0 else FAILS
    return Verdict(
        verdict, f"B −{loss_b:.0f} %, C −{loss_c:.0f} %", f"{loss_b - loss_c:+.0f} pp (B − C)", source=_src(got)
    )


def sigma_b1_vs_ppo(ev: Evidence) -> Verdict:
    """σ(PPO flat) / σ(B1) ≥ claims.FAR_BELOW."""
    got = ev.find(("B", "flat", ""), ("ppo", "flat", ""))
    if not got:
        return _undecidable("B1 and PPO flat")
    sb, sp = (c.stat("distance_m").std for c in got)
    if sb is None or sp is None:
        return Verdict(UNDECIDABLE, "—", why="needs ≥ 2 seeds", source=_src(got))
    ratio = float("inf") if sb == 0 else sp / sb
    verdict = HOLDS if ratio >= sweep_claims.FAR_BELOW else FAILS
    return Verdict(verdict, f"σ(B1) {sb:.2f} m, σ(PPO) {sp:.2f} m: {ratio:.1f}×", source=_src(got))


def b1_vs_ppo_ratio(ev: Evidence) -> Verdict:
    """Mean distance B1 / PPO flat within 3.5 ± 25 %."""
    got = ev.find(("B", "flat", ""), ("ppo", "flat", ""))
    if not got:
        return _undecidable("B1 and PPO flat")
    mb, mp = (c.stat("distance_m").mean for c in got)
    ratio = float("inf") if not mp else mb / mp
    lo, hi = (
        sweep_claims.RATIO * (1 - sweep_claims.RATIO_TOLERANCE),
        sweep_claims.RATIO * (1 + sweep_claims.RATIO_TOLERANCE),
    )
    d = delta(got[1], got[0], "distance_m")
    return Verdict(HOLDS if lo <= ratio <= hi else FAILS, f"{ratio:.2f}×", d.text(" m") if d else "", source=_src(got))


def b1_beats_a1(ev: Evidence) -> Verdict:
    """Mean distance of B1 at least that of A1 (the rule of `flocke.experiments.claims`, fixed before the runs)."""
    got = ev.find(("A", "flat", ""), ("B", "flat", ""))
    if not got:
        return _undecidable("A1 and B1")
    a, b = (c.stat("distance_m").mean for c in got)
    d = delta(got[0], got[1], "distance_m")
    fig = f"{_m(got[1], 'distance_m', unit=' m')} vs {_m(got[0], 'distance_m', unit=' m')}"
    return Verdict(HOLDS if b >= a else FAILS, fig, d.text(" m") if d else "", source=_src(got))


def c_below_b(ev: Evidence) -> Verdict:
    """Mean distance of C below B on flat and on hilly (the rule of `flocke.experiments.claims`)."""
    got = ev.find(("B", "flat", ""), ("C", "flat", ""), ("B", "hilly", ""), ("C", "hilly", ""))
    if not got:
        return _undecidable("B1, B2, C1, C2")
    d1, d2 = delta(got[0], got[1], "distance_m"), delta(got[2], got[3], "distance_m")
    m = [c.stat("distance_m").mean for c in got]
    verdict = HOLDS if m[1] < m[0] and m[3] < m[2] else FAILS
    fig = f"{_m(got[1], 'distance_m', unit=' m')}; {_m(got[3], 'distance_m', unit=' m')}"
    dt = f"flat {d1.text(' m') if d1 else '—'}; hilly {d2.text(' m') if d2 else '—'}"
    return Verdict(verdict, fig, dt, source=_src(got))


def paper_c_halves_b(ev: Evidence) -> Verdict:
    """The paper's own C (post-cerebellar steering, no couplings): C1 / B1 within 0.5 ± 25 %."""
    got = ev.find(("B", "flat", ""), ("C", "flat", "paper-c"))
    if not got:
        return _undecidable(f"C1 / paper-c beside B1; {SWEEPS}/paper-c.toml")
    mb, mc = (c.stat("distance_m").mean for c in got)
    ratio = mc / mb
    d = delta(got[0], got[1], "distance_m")
    return Verdict(
        HOLDS if 0.375 <= ratio <= 0.625 else FAILS,
        f"C1 / B1 = {ratio:.2f}",
        d.text(" m") if d else "",
        source=_src(got),
    )


def vestibular_eliminates_falls(ev: Evidence) -> Verdict:
    """With the vestibular system no seed of A, B, C falls; without it, more falls (Δ CI > 0) somewhere."""
    wanted = BIO + [(c, t, "vestibular-off") for c, t, _ in BIO]
    got = ev.find(*wanted)
    if not got:
        return _undecidable(f"A, B, C × flat, hilly with and without the vestibular system; {SWEEPS}/vestibular.toml")
    on, off = got[:6], got[6:]
    none_on = all(c.stat("falls").mean == 0 for c in on)
    ds = [delta(a, b, "falls") for a, b in zip(on, off, strict=True)]
    more = any(_direction(d, +1) == HOLDS for d in ds)
    fig = "falls with: " + ", ".join(f"{c.label} {c.stat('falls').mean:.1f}" for c in on)
    fig += "; without: " + ", ".join(f"{c.label} {c.stat('falls').mean:.1f}" for c in off)
    best = max((d for d in ds if d), key=lambda d: d.delta, default=None)
    return Verdict(HOLDS if none_on and more else FAILS, fig, best.text("", 1) if best else "", source=_src(got))


def babbling_gain(ev: Evidence) -> Verdict:
    """Babbling on Bommel C1: Δ distance (on − off) CI > 0 and the gain within 763 % ± 25 %."""
    got = ev.find(("C", "flat", "babbling-off"), ("C", "flat", ""), body="bommel")
    if not got:
        return _undecidable(f"C1 (bommel) with and without motor babbling; {SWEEPS}/babbling.toml")
    d = delta(got[0], got[1], "distance_m")
    off = got[0].stat("distance_m").mean
    gain = float("inf") if not off else 100 * (got[1].stat("distance_m").mean / off - 1)
    verdict = HOLDS if _direction(d, +1) == HOLDS and 0.75 * 763 <= gain <= 1.25 * 763 else FAILS
    return Verdict(verdict, f"{gain:+.0f} %", d.text(" m") if d else "", source=_src(got))


def steering_harms_c(ev: Evidence) -> Verdict:
    """Post-cerebellar steering against pre-cerebellar (both without couplings), Bommel C: Δ < 0 on both
    terrains (whole CI) and the relative loss larger on hilly ground."""
    wanted = [(t_c, t, a) for t in ("flat", "hilly") for t_c, a in (("C", "no-couplings"), ("C", "paper-c"))]
    got = ev.find(*wanted, body="bommel")
    if not got:
        return _undecidable(f"C (bommel) × flat, hilly, no-couplings and paper-c; {SWEEPS}/paper-c.toml")
    d1, d2 = delta(got[0], got[1], "distance_m"), delta(got[2], got[3], "distance_m")
    rel = [100 * d.delta / d.mean_a if d and d.mean_a else 0.0 for d in (d1, d2)]
    ok = _direction(d1, -1) == HOLDS and _direction(d2, -1) == HOLDS and rel[1] < rel[0]
    return Verdict(
        HOLDS if ok else FAILS,
        f"flat {rel[0]:+.0f} %, hilly {rel[1]:+.0f} %",
        f"flat {d1.text(' m') if d1 else '—'}; hilly {d2.text(' m') if d2 else '—'}",
        source=_src(got),
    )


def k_sensitivity(ev: Evidence) -> Verdict:
    """B1's mean actor competence at k = 20 and 100 within ± 0.05 of k = 50."""
    got = ev.find(("B", "flat", ""), ("B", "flat", "k20"), ("B", "flat", "k100"))
    if not got:
        return _undecidable(f"B1 at k = 20, 50, 100; {SWEEPS}/k-sensitivity.toml")
    ds = [delta(got[0], c, "actor_competence") for c in got[1:]]
    ok = all(d is not None and abs(d.delta) <= 0.05 for d in ds)
    return Verdict(
        HOLDS if ok else FAILS,
        "; ".join(_m(c, "actor_competence") for c in got),
        "; ".join(f"{c.ablation} {d.text()}" for c, d in zip(got[1:], ds, strict=True) if d),
        source=_src(got),
    )


def long_run(ev: Evidence) -> Verdict:
    """C1 over 200,000 steps: no seed falls, and the mean forward speed over the last 50k steps below a third
    of that over the first 50k (paper: 0.4 vs 2.8 m per 10k steps)."""
    got = ev.find(("C", "flat", ""), steps=200_000)
    if not got:
        return _undecidable(f"C1 over 200,000 steps; {SWEEPS}/long-run.toml")
    c = got[0]
    first, last = c.stat("speed@0-50000").mean, c.stat("speed@150000-200000").mean
    if first is None or last is None:
        return Verdict(
            UNDECIDABLE, _m(c, "distance_m"), why="needs per-seed learning curves (runs.jsonl)", source=c.source
        )
    ok = c.stat("falls").mean == 0 and last < first / 3
    fig = f"{_m(c, 'distance_m', unit=' m')}; speed {first:.3f} → {last:.3f} m/s; falls {c.stat('falls').mean:.1f}"
    return Verdict(HOLDS if ok else FAILS, fig, source=c.source)


AMPLITUDE_GAINS = ("gain-0.8", "gain-1.2", "gain-1.5", "gain-2.0")


def snn_necessary(ev: Evidence) -> Verdict:
    """Along the CPG amplitude dose–response: at every gain where A falls, B (same gain, seeds) falls less
    (Δ falls B − A, whole CI < 0), and A falls at one gain at least. The gains and, where it holds them, the
    default gain come from one directory."""
    terrains = ("flat", "hilly")
    got = ev.find(*[(cfg, t, g) for g in AMPLITUDE_GAINS for t in terrains for cfg in ("A", "B")])
    if not got:
        return _undecidable(f"A and B along the CPG gain; {SWEEPS}/cpg-amplitude.toml")
    same = Evidence([c for c in ev.conds if c.source == got[0].source])
    base = same.find(*[(cfg, t, "") for t in terrains for cfg in ("A", "B")]) or []
    fell, held = [], []
    conds = base + got
    for a, b in zip(conds[0::2], conds[1::2], strict=True):
        if a.stat("falls").mean:
            fell.append(a.label)
            held.append(_direction(delta(a, b, "falls"), -1) == HOLDS)
    ok = bool(fell) and all(held)
    return Verdict(HOLDS if ok else FAILS, f"A falls at: {', '.join(fell) or 'no gain'}", source=_src(got))


def efference_competence(ev: Evidence) -> Verdict:
    """B1's actor competence without the CPG efference copy into the actor (efference_gain 0): Δ's CI above −0.1."""
    got = ev.find(("B", "flat", ""), ("B", "flat", "no-efference"))
    if not got:
        return _undecidable(f"B1 with brain.actor.efference_gain = 0; {SWEEPS}/efference.toml")
    d = delta(got[0], got[1], "actor_competence")
    ok = d is not None and d.ci_low is not None and d.ci_low > -0.1
    return Verdict(HOLDS if ok else FAILS, _m(got[1], "actor_competence"), d.text() if d else "", source=_src(got))


def b1_highest_efficiency(ev: Evidence) -> Verdict:
    """Bommel: B1's scents per metre above those of B2, C1 and C2."""
    got = ev.find(("B", "flat", ""), ("B", "hilly", ""), ("C", "flat", ""), ("C", "hilly", ""), body="bommel")
    if not got:
        return _undecidable(f"B, C × flat, hilly on Bommel; {SWEEPS}/bommel.toml")
    e = [c.stat("scents_per_m").mean for c in got]
    if any(x is None for x in e):
        return Verdict(UNDECIDABLE, "—", why="no scents recorded", source=_src(got))
    ok = all(e[0] > x for x in e[1:])
    return Verdict(
        HOLDS if ok else FAILS, ", ".join(f"{c.label} {x:.2f}" for c, x in zip(got, e, strict=True)), source=_src(got)
    )


def stimulus_driven(ev: Evidence) -> Verdict:
    """B1 finds more scents per metre than its blind control (smell and sound cut at the brain's input)."""
    got = ev.find(("B", "flat", "blind"), ("B", "flat", ""))
    if not got:
        return _undecidable("B1 and its blind control; examples/controls.toml")
    d = delta(got[0], got[1], "scents_per_m")
    if d is None:
        return Verdict(UNDECIDABLE, "—", why="no scents recorded", source=_src(got))
    verdict = _direction(d, +1) if d.ci_low is not None else (HOLDS if d.delta > 0 else FAILS)
    fig = f"{_m(got[1], 'scents_per_m', 2, '/m')} vs {_m(got[0], 'scents_per_m', 2, '/m')}"
    return Verdict(verdict, fig, d.text("/m"), source=_src(got))


def _switches(body: str, config: str) -> dict[str, Any]:
    """The boolean and choice settings (modules, steps, modes) of a body's resolved configuration."""
    cfg = resolve(config, **{"body.name": body})
    return {
        s.key: s.default
        for s in schema.walk(cfg)
        if isinstance(s, schema.Setting)
        and not s.key.startswith("body.")
        and (s.type is bool or (s.spec is not None and s.spec.choices is not None))
    }


def architecture_differences(a: str, b: str, configs: tuple[str, ...] = ("A", "B", "C")) -> dict[str, tuple[Any, Any]]:
    """The boolean and choice settings whose values differ between two bodies' resolved configurations
    ``configs``: key → (value on ``a``, value on ``b``)."""
    out: dict[str, tuple[Any, Any]] = {}
    for config in configs:
        sa, sb = _switches(a, config), _switches(b, config)
        for key in sorted(sa):
            if sa[key] != sb.get(key):
                out.setdefault(key, (sa[key], sb.get(key)))
    return out


def sensory_rescues_b(ev: Evidence) -> Verdict:
    """Bommel B1 with the sensory world walks farther than without it: Δ's whole CI > 0."""
    return _directional(("B", "flat", "sensory-off"), ("B", "flat", ""), "distance_m", +1, " m", body="bommel")(ev)


def forward_model_error(ev: Evidence) -> Verdict:
    """Every seed of B1 and C1 has a mean forward-model prediction error e_FM above 0."""
    got = ev.find(("B", "flat", ""), ("C", "flat", ""), per_seed=True) or ev.find(("B", "flat", ""), ("C", "flat", ""))
    if not got:
        return _undecidable("B1 and C1")
    per = [c.per_seed("pred_error_mean") for c in got]
    if any(p is None or not p for p in per):
        return Verdict(
            UNDECIDABLE, "—", why="needs per-seed summaries (runs.jsonl or the sweep directory)", source=_src(got)
        )
    ok = all(min(p.values()) > 0 for p in per)
    fig = "; ".join(
        f"{_m(c, 'pred_error_mean', 4)}, lowest seed {min(p.values()):.4f}" for c, p in zip(got, per, strict=True)
    )
    return Verdict(HOLDS if ok else FAILS, fig, source=_src(got))


def c_cost_per_step(ev: Evidence) -> Verdict:
    """C1's training loop 5–10× slower per step than B1's (steps/s of B1 over C1's, the same sweep and machine)."""
    got = ev.find(("B", "flat", ""), ("C", "flat", ""))
    if not got:
        return _undecidable("B1 and C1")
    b, c = (x.stat("steps_per_s").mean for x in got)
    if not b or not c:
        return Verdict(UNDECIDABLE, "—", why="no steps/s recorded", source=_src(got))
    ratio = b / c
    fig = f"B1 {b:.0f}, C1 {c:.0f} steps/s: C1 {ratio:.2f}× slower"
    return Verdict(HOLDS if 5.0 <= ratio <= 10.0 else FAILS, fig, source=_src(got))


def no_architectural_changes(ev: Evidence) -> Verdict:
    """Decided from the code: the Go2's and Bommel's resolved configurations of A, B and C switch the same
    modules (every boolean and choice setting equal)."""
    diffs = architecture_differences("go2", "bommel")
    fig = "; ".join(f"{k}: go2 {a!r}, bommel {b!r}" for k, (a, b) in diffs.items()) or "the same switches"
    return Verdict(FAILS if diffs else HOLDS, fig, source="the configuration (no runs)")


# ------------------------------------------------------------------ the register
def _t3(config: str, terrain: str) -> ClaimSpec:
    p = paper_figures.TABLE3[(config, terrain)]
    name = _name((config, terrain, ""))
    return ClaimSpec(
        f"table3-{name.lower().replace(' ', '-')}",
        "Table 3",
        f"{name} distance",
        f"{p.distance[0]:.2f} ± {p.distance[1]:.2f} m",
        "distance_m",
        "flocke − paper mean; holds if |Δ| ≤ 1.96 · √(s²/n + s_paper²/10)",
        f"{name}, 10 seeds, 50k steps",
        "the Go2 ablation (`flocke ablate --body go2`)",
        table3_row(config, terrain),
    )


REGISTER: tuple[ClaimSpec, ...] = (
    *(_t3(c, t) for c, t, _ in BASE),
    ClaimSpec(
        "b1-beats-a1",
        "§5.6, Table 3",
        "B1 walks farthest (B1 > A1)",
        "45.15 vs 40.73 m",
        "distance_m",
        "mean B1 ≥ mean A1 (the sweep report's rule, flocke.experiments.claims)",
        "A1, B1",
        "the Go2 ablation",
        b1_beats_a1,
    ),
    ClaimSpec(
        "a1-beats-c1",
        "§5.6 (second), §6.1",
        "A1 outperforms C1 on distance",
        "40.73 vs 22.35 m",
        "distance_m",
        "Δ (A1 − C1), whole 95 % CI > 0",
        "A1, C1",
        "the Go2 ablation",
        _directional(("C", "flat", ""), ("A", "flat", ""), "distance_m", +1, " m"),
    ),
    ClaimSpec(
        "b1-ppo-ratio",
        "Abstract, §6.5",
        "B1 walks 3.5× as far as PPO",
        "45.15 / 12.83 = 3.5×",
        "distance_m",
        "mean B1 / PPO flat within 3.5 ± 25 %",
        "B1, PPO flat",
        "the Go2 ablation",
        b1_vs_ppo_ratio,
    ),
    ClaimSpec(
        "b1-ppo-variance",
        "Abstract, §5.6 (fifth), §6.5",
        "PPO's σ 11.6× B1's",
        "σ 7.78 vs 0.67 m",
        "std of distance over seeds",
        f"σ(PPO flat) / σ(B1) ≥ {sweep_claims.FAR_BELOW:g}",
        "B1, PPO flat",
        "the Go2 ablation",
        sigma_b1_vs_ppo,
    ),
    ClaimSpec(
        "b1-lowest-variance",
        "Abstract, §5.6 (first)",
        "B1 has the lowest σ of any condition",
        "σ(B1) 0.67 m",
        "std of distance over seeds",
        "σ(B1) strictly below every other Table 3 condition's",
        "the eight Table 3 conditions",
        "the Go2 ablation",
        b1_lowest_variance,
    ),
    ClaimSpec(
        "b-zero-falls",
        "Table 3, §5.6, §5.7",
        "zero falls in B",
        "B1 0.0, B2 0.0",
        "falls",
        "no seed of B1 or B2 falls",
        "B1, B2",
        "the Go2 ablation",
        _zero_falls([("B", "flat", ""), ("B", "hilly", "")]),
    ),
    ClaimSpec(
        "b1-competence",
        "§5.6 (first)",
        "B1: full actor competence on every seed",
        "1.00 on all 10 seeds",
        "actor_competence",
        "every seed ≥ 0.995",
        "B1",
        "the Go2 ablation",
        b1_competence_every_seed,
    ),
    ClaimSpec(
        "c1-variance-falls",
        "§5.6 (third)",
        "C1 has the highest σ and is the only condition with substantial falls",
        "σ 11.50 m, 3.3 ± 2.8 falls",
        "std of distance; mean falls",
        "σ(C1) the largest and C1 the only condition with ≥ 1 fall per run",
        "the eight Table 3 conditions",
        "the Go2 ablation",
        c1_highest_variance_and_falls,
    ),
    ClaimSpec(
        "c2-steadier",
        "§6.6",
        "C2 steadier than C1 (smaller σ, fewer falls)",
        "σ 2.54 vs 11.50 m; 0.7 vs 3.3 falls",
        "std of distance; mean falls",
        "σ(C2) < σ(C1) and falls C2 < C1",
        "C1, C2",
        "the Go2 ablation",
        c2_steadier_than_c1,
    ),
    ClaimSpec(
        "c-below-b",
        "§5.6, §6.6",
        "the cognitive stack lowers distance (C < B)",
        "C1 22.35 vs B1 45.15; C2 20.21 vs B2 23.55 m",
        "distance_m",
        "mean C < mean B on flat and on hilly (the sweep report's rule, flocke.experiments.claims)",
        "B1, B2, C1, C2 (flocke's C: pre-cerebellar steering, couplings on)",
        "the Go2 ablation",
        c_below_b,
    ),
    ClaimSpec(
        "paper-c-halves-b",
        "§6.6",
        "the paper's C halves B1's distance",
        "22.35 / 45.15 = 0.50",
        "distance_m",
        "C1 / B1 within 0.5 ± 25 %",
        "B1; C1 with post-cerebellar steering, no couplings",
        f"{SWEEPS}/paper-c.toml",
        paper_c_halves_b,
    ),
    ClaimSpec(
        "terrain-asymmetry",
        "§5.6 (fourth)",
        "hilly ground costs B more than C",
        "B −48 %, C −10 %",
        "relative distance loss flat → hilly",
        "B's loss exceeds C's by ≥ 20 percentage points",
        "B1, B2, C1, C2",
        "the Go2 ablation",
        terrain_asymmetry,
    ),
    ClaimSpec(
        "ppo-zero-falls",
        "Table 3",
        "PPO never falls",
        "0.0 ± 0.0 flat and hilly",
        "falls",
        "no seed of PPO flat or hilly falls",
        "PPO flat, PPO hilly",
        "the Go2 ablation",
        _zero_falls([("ppo", "flat", ""), ("ppo", "hilly", "")]),
    ),
    ClaimSpec(
        "pci-order",
        "Table 3, §4.4",
        "PCI higher in C than in B",
        "C1 0.256 vs B1 0.231",
        "pci",
        "Δ (C1 − B1), whole 95 % CI > 0",
        "B1, C1",
        "the Go2 ablation",
        _directional(("B", "flat", ""), ("C", "flat", ""), "pci", +1, "", 3),
    ),
    ClaimSpec(
        "non-locomotion",
        "§5.8, Table 4",
        "B and C spend 29–37 % of the time in non-locomotion",
        "B1 36.9, C1 28.8, C2 31.8 % (100 − walk)",
        "100 − walk %",
        "B1, C1 and C2 each within 28.5–37.5 %",
        "B1, C1, C2",
        "the Go2 ablation",
        non_locomotion_share,
    ),
    ClaimSpec(
        "alert-dominates",
        "§5.8",
        "alert dominates non-locomotion time",
        "alert 12–17 %",
        "behaviour time %",
        "alert the largest non-walk behaviour of B1, C1 and C2",
        "B1, C1, C2",
        "the Go2 ablation",
        alert_dominates,
    ),
    ClaimSpec(
        "b1-trots-more",
        "§5.8, Table 4",
        "B1 trots more than C1",
        "8.0 vs 3.5 %",
        "behavior.trot",
        "Δ (B1 − C1), whole 95 % CI > 0",
        "B1, C1",
        "the Go2 ablation",
        _directional(("C", "flat", ""), ("B", "flat", ""), "behavior.trot", +1, " %", 1),
    ),
    ClaimSpec(
        "snn-necessary",
        "§5.7",
        "the SNN is necessary for stability (A falls, B does not)",
        "one A1 seed fell at step 49.5k; B 0 falls",
        "falls",
        "A falls at one CPG gain at least, and at every gain where it does B falls less (Δ B − A, CI < 0)",
        "A, B × flat, hilly along the CPG gain 0.8–2.0",
        f"{SWEEPS}/cpg-amplitude.toml",
        snn_necessary,
    ),
    ClaimSpec(
        "vestibular-falls",
        "Abstract, §3.5, §5.1",
        "vestibular reflexes eliminate all falls",
        "27 → 0 falls",
        "falls",
        "no seed of A, B, C falls with it; without it Δ falls CI > 0 on one condition at least",
        "A, B, C × flat, hilly with and without the vestibular system",
        f"{SWEEPS}/vestibular.toml",
        vestibular_eliminates_falls,
    ),
    ClaimSpec(
        "babbling-gain",
        "Abstract, §3.3, §5.1",
        "motor babbling adds 763 % flat distance",
        "1.50 → 12.95 m (Bommel C1)",
        "distance_m",
        "Δ (on − off) CI > 0 and gain within 763 % ± 25 %",
        "Bommel C1 with and without babbling",
        f"{SWEEPS}/babbling.toml",
        babbling_gain,
    ),
    ClaimSpec(
        "steering-harms-c",
        "§5.2, §6.2",
        "post-cerebellar steering harms C, more on hilly ground",
        "C1 −10 %, C2 −48 %",
        "distance_m",
        "Δ (post − pre-cerebellar), CI < 0 on both terrains, relative loss larger on hilly",
        "Bommel C × flat, hilly, couplings off, steering post_cerebellar vs snn_input",
        f"{SWEEPS}/paper-c.toml",
        steering_harms_c,
    ),
    ClaimSpec(
        "b1-efficiency",
        "§5.2",
        "B1 navigates most efficiently (scents per metre)",
        "B1 1.47 vs B2 0.88, C1 0.91, C2 1.24",
        "scents_found / distance_m",
        "B1's above each of B2, C1, C2 (Bommel)",
        "Bommel B, C × flat, hilly",
        f"{SWEEPS}/bommel.toml",
        b1_highest_efficiency,
    ),
    ClaimSpec(
        "stimulus-driven",
        "Abstract, §3.6",
        "the olfactory world drives behaviour (scents found by smell)",
        "19 scents vs 0 without (Bommel, §5.3)",
        "scents found per metre walked",
        "B1's above its blind control's: Δ's whole CI > 0 (per-seed values), else the ratio of the means",
        "B1 and its blind control",
        "examples/controls.toml",
        stimulus_driven,
    ),
    ClaimSpec(
        "learned-competence",
        "§3.2, §3.9.6",
        "the actor's competence is learned (no structured input)",
        "competence 1.00 from unstructured initial weights",
        "actor_competence",
        "Δ (no efference copy − B1), CI above −0.1",
        "B1 with brain.actor.efference_gain = 0",
        f"{SWEEPS}/efference.toml",
        efference_competence,
    ),
    ClaimSpec(
        "k-sensitivity",
        "§3.9.6",
        "competence insensitive to the gate's k ∈ {20, 50, 100}",
        "± 0.05 over 3 seeds",
        "actor_competence",
        "|Δ competence| ≤ 0.05 at k = 20 and 100 against 50",
        "B1 at k = 20, 50, 100",
        f"{SWEEPS}/k-sensitivity.toml",
        k_sensitivity,
    ),
    ClaimSpec(
        "long-run",
        "§5.5",
        "200k steps: zero falls, distance stagnates",
        "31.03 m, 2.8 → 0.4 m per 10k steps",
        "falls; speed@0-50000, speed@150000-200000",
        "no seed falls and the last 50k's speed < a third of the first 50k's",
        "C1 over 200,000 steps",
        f"{SWEEPS}/long-run.toml",
        long_run,
    ),
    ClaimSpec(
        "sensory-rescues-b",
        "§5.2, §6.3",
        "the sensory world rescues B1 (drives compensate for the cerebellum)",
        "3.43 → 12.91 m (+277 %, Bommel B1)",
        "distance_m",
        "Δ (with − without the sensory world), whole 95 % CI > 0",
        "Bommel B1 with and without the sensory world",
        f"{SWEEPS}/sensory.toml",
        sensory_rescues_b,
    ),
    ClaimSpec(
        "forward-model-error",
        "Abstract, §5.4",
        "the cerebellar forward model produces measurable prediction errors",
        "e_FM = 0.005–0.006",
        "pred_error_mean (the run's mean e_FM)",
        "every seed of B1 and C1 above 0",
        "B1, C1 with per-seed summaries",
        "the Go2 ablation, reported with runs.jsonl",
        forward_model_error,
    ),
    ClaimSpec(
        "c-cost-per-step",
        "§6.4",
        "the full loop costs 5–10× B1's time per step",
        "C1 5–10× slower than B1",
        "steps_per_s",
        "steps/s of B1 over C1's within 5–10 (one sweep, one machine)",
        "B1, C1",
        "the Go2 ablation",
        c_cost_per_step,
    ),
    ClaimSpec(
        "no-architectural-changes",
        "Abstract, §5.6",
        "the Go2 runs without architectural changes",
        "only PD scaling and auto-reset adapted",
        "the resolved configurations",
        "every boolean and choice setting of A, B, C equal on the Go2 and Bommel",
        "none (decided from the configuration)",
        "none",
        no_architectural_changes,
    ),
)


def decide_all(ev: Evidence) -> list[tuple[ClaimSpec, Verdict]]:
    """Every claim of the register with its verdict on ``ev``."""
    return [(c, c.decide(ev)) for c in REGISTER]
