"""Gaits as phase relations between a body's legs, for any number of left/right pairs.

A gait is two numbers (fractions of a cycle): the phase lag from one row of legs to the
next one back (ipsilateral), and the offset of a right leg from its left partner
(contralateral). Leg k in row r on side s then has the target phase

    ψ_k = (r · lag + [s is right] · offset) mod 1

and the CPG's Kuramoto coupling pulls the oscillators to these relations. The rows' count
fixes the lag of the metachronal wave: its legs step one after another, 1/(2·rows) of a cycle
apart. With two rows, ``walk`` = ``wave`` (lag ¾, offset ½: FL 0, FR ½, RL ¾, RR ¼) and ``trot``
= ``tripod`` (lag ½, offset ½: the diagonals in antiphase); with three rows ``tripod`` moves
L1 + R2 + L3 against R1 + L2 + R3, ``tetrapod`` (lag ⅔, offset ⅓) the pairs L1 + R2, L2 + R3,
L3 + R1 a third of a cycle apart, and ``wave`` one leg at a time, a sixth apart.

Each gait has a tempo, the CPG settings (``frequency_*``, ``stance_fraction_*``) it uses:
the slow gaits (walk, wave, tetrapod) those of the walk, the alternating ones (trot, tripod)
those of the trot.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flocke.body.legs import LegLayout


@dataclass(frozen=True)
class Gait:
    """A phase relation between legs.

    Attributes:
        name: the gait's name.
        lag: phase lag from a row to the next row back (cycles); None = the metachronal wave's
            1 − 1/(2·rows).
        offset: phase of a right leg after its left partner (cycles).
        tempo: ``walk`` or ``trot``, whose frequency and duty factor the gait uses.
    """

    name: str
    lag: float | None
    offset: float
    tempo: str

    def row_lag(self, n_rows: int) -> float:
        """The ipsilateral lag (cycles) on a body with ``n_rows`` rows of legs."""
        return 1.0 - 1.0 / (2 * n_rows) if self.lag is None else self.lag

    def phases(self, legs: LegLayout) -> np.ndarray:
        """Target phase of every leg (fractions of a cycle in [0, 1))."""
        lag = self.row_lag(legs.n_rows)
        return np.asarray(
            [(r * lag + (0.5 - 0.5 * s) * self.offset) % 1.0 for r, s in zip(legs.rows, legs.sides, strict=True)]
        )


GAITS: dict[str, Gait] = {
    g.name: g
    for g in (
        Gait("walk", None, 0.5, "walk"),
        Gait("trot", 0.5, 0.5, "trot"),
        Gait("wave", None, 0.5, "walk"),
        Gait("tripod", 0.5, 0.5, "trot"),
        Gait("tetrapod", 2.0 / 3.0, 1.0 / 3.0, "walk"),
    )
}
GAIT_NAMES = tuple(GAITS)
