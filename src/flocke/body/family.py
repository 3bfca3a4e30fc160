"""A perturbation family: every registered kind with the ranges its members are drawn from (flocke's).

`FAMILY` is one table: per kind of `flocke.body.perturb.REGISTRY`, the range of each of its
parameters (`Uniform` or `OneOf`); a member is one kind with one value per parameter and an
onset step. `draw` samples members from a draw seed, so a development draw (for tuning) and a
held-out draw (reported once) are two seeds of the same family; a member is a set of
``perturb.<kind>.<param>`` settings that any run, branch or learner takes (docs/course.md).

The ranges (docs/course.md says why):

* injury — one leg (all three joints), one joint, or one joint role on every leg, at torque
  × 0.3–0.7;
* payload — 1–4 kg anywhere over the trunk (±0.15 m fore-aft, ±0.12 m lateral, 0–0.1 m up);
* slope — up to ±8° toward any direction relative to the goal (the initial heading, +x);
* friction — every contact's sliding friction 0.3–1.5;
* imu_bias — the reported trunk orientation tilted by up to ±0.1 rad (≈ 6°) of roll and of pitch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flocke.body.perturb import KINDS, kind

LEGS = ("FL", "FR", "RL", "RR")
ROLES = ("hip", "thigh", "calf")


@dataclass(frozen=True)
class Uniform:
    """A value drawn uniformly from [lo, hi] (rounded to ``digits``)."""

    lo: float
    hi: float
    digits: int = 4

    def draw(self, rng: np.random.Generator) -> float:
        """One value."""
        return round(float(rng.uniform(self.lo, self.hi)), self.digits)


@dataclass(frozen=True)
class OneOf:
    """One of ``options``, each as likely."""

    options: tuple

    def draw(self, rng: np.random.Generator):
        """One value."""
        return self.options[int(rng.integers(len(self.options)))]


INJURY_TARGETS = LEGS + tuple(f"{leg}_{role}" for leg in LEGS for role in ROLES) + ROLES
FAMILY: dict[str, dict[str, Uniform | OneOf]] = {
    "injury": {"joints": OneOf(INJURY_TARGETS), "torque_scale": Uniform(0.3, 0.7, 3)},
    "payload": {
        "mass": Uniform(1.0, 4.0, 3),
        "offset_x": Uniform(-0.15, 0.15, 3),
        "offset_y": Uniform(-0.12, 0.12, 3),
        "offset_z": Uniform(0.0, 0.1, 3),
    },
    "slope": {"degrees": Uniform(-8.0, 8.0, 2), "azimuth": Uniform(-math.pi, math.pi, 3)},
    "friction": {"coefficient": Uniform(0.3, 1.5, 3)},
    "imu_bias": {"roll": Uniform(-0.1, 0.1, 4), "pitch": Uniform(-0.1, 0.1, 4)},
}


@dataclass(frozen=True)
class Member:
    """One member of the family: a kind, its parameters and its onset step."""

    kind: str
    params: tuple[tuple[str, object], ...]
    onset: int

    @property
    def name(self) -> str:
        """A short, unique label (kind and values), usable as a directory name."""
        vals = "_".join(f"{v}" for _, v in self.params)
        return f"{self.kind}-{vals}".replace(" ", "")

    def settings(self, onset: int | None = None) -> dict:
        """The ``perturb.<kind>.*`` overrides of this member (its onset, or ``onset`` instead)."""
        out = {f"perturb.{self.kind}.{k}": v for k, v in self.params}
        out[f"perturb.{self.kind}.onset"] = self.onset if onset is None else onset
        return out

    def as_dict(self) -> dict:
        """Plain fields (for the design record and reports)."""
        return {"kind": self.kind, "params": dict(self.params), "onset": self.onset, "name": self.name}


def check_family(family: dict = FAMILY) -> None:
    """Every kind of the registry is in the family with exactly its parameters (raises ValueError)."""
    if set(family) != set(KINDS):
        raise ValueError(f"the family's kinds {sorted(family)} are not the registry's {sorted(KINDS)}")
    for name, ranges in family.items():
        if set(ranges) != set(kind(name).params):
            raise ValueError(f"{name}: the family draws {sorted(ranges)}, the kind takes {sorted(kind(name).params)}")


def draw(n: int, seed: int, onset: tuple[int, int], family: dict = FAMILY) -> list[Member]:
    """``n`` members drawn from ``family`` by draw seed ``seed``; kinds in turn, so every kind appears.

    Args:
        n: members.
        seed: the draw's seed (a development draw and a held-out draw are two seeds).
        onset: the range [first, last] of the onset step, drawn per member.
        family: kind → parameter → range.
    """
    check_family(family)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(0x5EED,)))
    kinds = list(family)
    order = [kinds[i] for i in rng.permutation(len(kinds))]
    out = []
    for i in range(n):
        k = order[i % len(order)]
        params = tuple((p, family[k][p].draw(rng)) for p in kind(k).params)
        out.append(Member(k, params, int(rng.integers(onset[0], onset[1] + 1))))
    return out
