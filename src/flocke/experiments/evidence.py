"""Result directories read back as conditions with per-seed values where they were kept.

A *source* is one result directory:

- a sweep directory (``results.sqlite``, written by ``flocke ablate``): every run's summary;
- a report directory with ``runs.jsonl`` (written by ``flocke report``): every run's summary;
- a report directory with only ``tables/table3.csv`` and ``tables/table4.csv``: each condition's
  mean, sample std and seed count, no per-seed values.

A metric is a summary field (``distance_m``, ``falls`` …), ``behavior.<name>`` (% of the run's
steps in that behaviour), ``non_locomotion`` (100 − the walk's %, the paper's Table 4 arithmetic)
or ``scents_per_m`` (scents found per metre, the paper's cognitive efficiency, §5.2), or any
`flocke.experiments.paired.metric_value` path (``speed@0-50000``) where summaries were kept.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field, replace
from pathlib import Path

from flocke.config import ConfigError
from flocke.experiments import committed
from flocke.experiments.paired import metric_value
from flocke.experiments.sweep import condition_label
from flocke.experiments.tables import Stat

TABLE3 = Path("tables") / "table3.csv"
TABLE4 = Path("tables") / "table4.csv"
STORE = "results.sqlite"


@dataclass
class CondData:
    """One condition of one source.

    Attributes:
        source: the result directory's name.
        body, config, terrain, ablation, steps: what was run.
        n: its number of seeds.
        seeds: the seeds.
        stats: metric → mean, std, n (from the tables, or computed from ``summaries``).
        summaries: the runs' summaries (None: the source kept only the tables).
    """

    source: str
    body: str
    config: str
    terrain: str
    ablation: str
    steps: int
    n: int
    seeds: tuple[int, ...]
    stats: dict[str, Stat] = field(default_factory=dict)
    summaries: list[dict] | None = None

    @property
    def label(self) -> str:
        """The paper's label (A1, PPO flat …), the ablation after a slash."""
        return condition_label(self.config, self.terrain, self.ablation, None)

    def per_seed(self, metric: str) -> dict[int, float] | None:
        """{seed: value} of ``metric``, or None where the source kept no per-seed values."""
        if self.summaries is None:
            return None
        out = {}
        for s in self.summaries:
            v = summary_metric(s, metric)
            if v is not None:
                out[int(s["seed"])] = v
        return out

    def stat(self, metric: str) -> Stat:
        """Mean, sample std and n of ``metric`` (n = 0 where not measured)."""
        if self.summaries is not None:
            return Stat.of((self.per_seed(metric) or {}).values())
        if metric == "non_locomotion":
            walk = self.stats.get("behavior.walk")
            return Stat(100.0 - walk.mean, walk.std, walk.n) if walk and walk.mean is not None else Stat(None, None, 0)
        if metric == "scents_per_m":  # ratio of the means: the tables keep no per-seed values
            sc, d = self.stats.get("scents_found"), self.stats.get("distance_m")
            if sc and d and sc.mean is not None and d.mean:
                return Stat(sc.mean / d.mean, None, min(sc.n, d.n))
            return Stat(None, None, 0)
        if metric.startswith("behavior.") and "behavior.walk" in self.stats and metric not in self.stats:
            return Stat(0.0, 0.0, self.n)  # a behaviour no seed showed
        return self.stats.get(metric, Stat(None, None, 0))


def summary_metric(summary: dict, metric: str) -> float | None:
    """One run's value of a metric (see the module docstring)."""
    if metric.startswith("behavior."):
        bt = summary.get("behavior_time")
        return None if not bt else 100.0 * float(bt.get(metric.split(".", 1)[1], 0.0))
    if metric == "non_locomotion":
        bt = summary.get("behavior_time")
        return None if not bt else 100.0 * (1.0 - float(bt.get("walk", 0.0)))
    if metric == "scents_per_m":
        d, sc = summary.get("distance_m"), summary.get("scents_found")
        return None if not d or sc is None else float(sc) / float(d)
    return metric_value(summary, metric)


def _num(text: str) -> float | None:
    return None if text in ("", None) else float(text)


def _from_tables(d: Path) -> list[CondData]:
    conds: dict[str, CondData] = {}
    with open(d / TABLE3, newline="") as f:
        for row in csv.DictReader(f):
            c = CondData(
                d.name,
                row["body"],
                row["config"],
                row["terrain"],
                row["ablation"],
                int(row["steps"]),
                int(row["n"]),
                tuple(int(s) for s in row["seeds"].split()),
            )
            for k in row:
                if k.endswith("_mean") and not k.startswith("paper_"):
                    m = k[: -len("_mean")]
                    mean, std = _num(row[k]), _num(row.get(f"{m}_std", ""))
                    if mean is not None:
                        c.stats[m] = Stat(mean, std, c.n)
            conds[row["condition"]] = c
    if (d / TABLE4).is_file():
        with open(d / TABLE4, newline="") as f:
            for row in csv.DictReader(f):
                c = conds.get(row["condition"])
                if c is not None and row["mean_pct"] != "":
                    c.stats[f"behavior.{row['behavior']}"] = Stat(float(row["mean_pct"]), _num(row["std_pct"]), c.n)
    return list(conds.values())


def _from_records(name: str, records: list[dict]) -> list[CondData]:
    conds: dict[str, CondData] = {}
    for r in records:
        c = conds.get(r["condition_key"])
        if c is None:
            c = conds[r["condition_key"]] = CondData(
                name, r["body"], r["config"], r["terrain"], r["ablation"], int(r["steps"]), 0, (), summaries=[]
            )
        c.summaries.append(r["summary"])
    for c in conds.values():
        c.seeds = tuple(sorted(int(s["seed"]) for s in c.summaries))
        c.n = len(c.seeds)
    return list(conds.values())


def load_source(path: str | Path) -> list[CondData]:
    """The conditions of one result directory (see the module docstring).

    Raises:
        ConfigError: it is none of the three kinds (the message says what it lacks).
    """
    d = Path(path)
    if not d.is_dir():
        raise ConfigError(f"{str(d)!r} is not a directory")
    if (d / STORE).is_file():
        from flocke.experiments.report import load

        data = load(d)
        recs = [
            {
                "condition_key": r.condition,
                "body": r.body,
                "config": r.config,
                "terrain": r.terrain,
                "ablation": r.ablation,
                "steps": r.steps,
                "summary": r.summary,
            }
            for r in data.done
        ]
        return _from_records(d.name, recs)
    if (d / committed.RUNS_FILE).is_file():
        recs = [json.loads(ln) for ln in (d / committed.RUNS_FILE).read_text().splitlines() if ln.strip()]
        return _from_records(d.name, recs)
    if (d / TABLE3).is_file():
        return _from_tables(d)
    raise ConfigError(
        f"{str(d)!r} holds no sweep results ({STORE}, {committed.RUNS_FILE} or {TABLE3}); "
        "learning-experiment reports (results.json) are not sweep results"
    )


def departure_source(name: str, path: str | Path, ablation: str = "") -> list[CondData]:
    """The conditions of one departure from flocke's defaults, as if they were the defaults: those of
    ``path`` run with ``ablation`` ("" = the directory's own baseline conditions, where the whole
    directory was run with the departure), relabelled as the baseline and named ``name``.

    Raises:
        ConfigError: ``path`` is no result directory, or holds no condition with ``ablation``.
    """
    conds = [c for c in load_source(path) if c.ablation == ablation]
    if not conds:
        what = f"ablation {ablation!r}" if ablation else "baseline condition (no ablation)"
        raise ConfigError(f"departure {name!r}: {str(path)!r} holds no {what}")
    return [replace(c, source=name, ablation="") for c in conds]


@dataclass(frozen=True)
class Delta:
    """Δ = mean(b) − mean(a) of one metric between two conditions of one source.

    Paired over the shared seeds with a bootstrap 95 % CI (`flocke.experiments.paired`) where the
    source kept per-seed values; otherwise unpaired, s.e. = √(s_a²/n_a + s_b²/n_b), CI = Δ ± 1.96 s.e.
    """

    delta: float
    se: float | None
    ci_low: float | None
    ci_high: float | None
    n: int
    paired: bool
    mean_a: float
    mean_b: float

    def text(self, unit: str = "", decimals: int = 2) -> str:
        """``+1.23 m [−0.4, +2.9] (paired, n=10)``."""
        f = f"{{:+.{decimals}f}}"
        ci = "" if self.ci_low is None else f" [{f.format(self.ci_low)}, {f.format(self.ci_high)}]"
        how = (
            "paired"
            if self.paired
            else "unpaired, normal CI"
            if self.ci_low is not None
            else "no CI: no per-seed values"
        )
        return f"{f.format(self.delta)}{unit}{ci} ({how}, n={self.n})"


def delta(a: CondData, b: CondData, metric: str) -> Delta | None:
    """Δ of ``metric`` from ``a`` to ``b`` (None where either lacks it or, paired, fewer than two seeds)."""
    from flocke.experiments.paired import paired

    pa, pb = a.per_seed(metric), b.per_seed(metric)
    if pa is not None and pb is not None:
        try:
            p = paired(pa, pb, metric)
        except ValueError:
            return None
        return Delta(p.delta, p.se, p.ci_low, p.ci_high, p.n, True, p.mean_a, p.mean_b)
    sa, sb = a.stat(metric), b.stat(metric)
    if sa.mean is None or sb.mean is None:
        return None
    d = sb.mean - sa.mean
    if sa.std is None or sb.std is None:
        return Delta(d, None, None, None, min(sa.n, sb.n), False, sa.mean, sb.mean)
    se = math.sqrt(sa.std**2 / sa.n + sb.std**2 / sb.n)
    return Delta(d, se, d - 1.96 * se, d + 1.96 * se, min(sa.n, sb.n), False, sa.mean, sb.mean)


class Evidence:
    """The conditions of several sources, in the order the sources were given."""

    def __init__(self, conds: list[CondData]):
        self.conds = conds

    @classmethod
    def load(cls, paths: list[str | Path]) -> Evidence:
        """Every source's conditions (a bad directory raises `ConfigError`)."""
        return cls([c for p in paths for c in load_source(p)])

    def _match(self, c: CondData, body: str, config: str, terrain: str, ablation: str, steps: int) -> bool:
        return (c.body, c.config, c.terrain, c.ablation, c.steps) == (body, config, terrain, ablation, steps)

    def find(
        self, *wanted: tuple, body: str = "go2", steps: int = 50_000, per_seed: bool = False
    ) -> list[CondData] | None:
        """The conditions (config, terrain, ablation) from the first source that has all of them (with
        ``per_seed``: the first that has all of them with per-seed summaries).

        Claims compare conditions within one source only: sources differ in their settings.
        """
        for source in dict.fromkeys(c.source for c in self.conds):
            got = []
            for config, terrain, ablation in wanted:
                hit = [
                    c
                    for c in self.conds
                    if c.source == source
                    and self._match(c, body, config, terrain, ablation, steps)
                    and (c.summaries is not None or not per_seed)
                ]
                if not hit:
                    break
                got.append(hit[0])
            else:
                return got
        return None

    def sources(self) -> list[str]:
        """The sources' names in order."""
        return list(dict.fromkeys(c.source for c in self.conds))
