"""The paper's published Go2 figures (Tables 3 and 4, 50k steps, 10 seeds), entered as data.

Shown beside our measurements; never used to compute or tune anything. A value the paper
does not report is None. Keys are (config, terrain) of the Go2.
"""

from __future__ import annotations

from dataclasses import dataclass

PAPER_BODY = "go2"
PAPER_STEPS = 50_000
PAPER_SEEDS_N = 10


@dataclass(frozen=True)
class Table3Row:
    """One row of the paper's Table 3 (mean, std) pairs; the streak and competence are means only."""

    distance: tuple[float, float]
    falls: tuple[float, float]
    upright_streak: float
    actor_competence: float | None
    pci: float | None
    note: str


TABLE3: dict[tuple[str, str], Table3Row] = {
    ("A", "flat"): Table3Row((40.73, 6.14), (0.2, 0.4), 49627, 0.90, None, "Moderate var."),
    ("A", "hilly"): Table3Row((26.96, 9.68), (1.0, 1.2), 47483, 0.87, None, "Terrain –34%"),
    ("B", "flat"): Table3Row((45.15, 0.67), (0.0, 0.0), 50000, 1.00, 0.231, "Best, 0 falls"),
    ("B", "hilly"): Table3Row((23.55, 3.95), (0.0, 0.0), 50000, 0.96, 0.258, "Terrain –48%"),
    ("C", "flat"): Table3Row((22.35, 11.50), (3.3, 2.8), 39677, 0.69, 0.256, "High var., falls"),
    ("C", "hilly"): Table3Row((20.21, 2.54), (0.7, 0.8), 46691, 0.77, 0.258, "Stable"),
    ("ppo", "flat"): Table3Row((12.83, 7.78), (0.0, 0.0), 50000, None, None, "3.5× worse"),
    ("ppo", "hilly"): Table3Row((9.49, 5.29), (0.0, 0.0), 50000, None, None, "Terrain –26%"),
}

# Table 4: behaviour → (mean %, std %) per condition; "A configurations: 100% walk".
TABLE4: dict[tuple[str, str], dict[str, tuple[float, float]]] = {
    ("A", "flat"): {"walk": (100.0, 0.0)},
    ("B", "flat"): {
        "walk": (63.1, 24.4),
        "alert": (12.4, 10.7),
        "trot": (8.0, 8.3),
        "motor_babbling": (6.5, 8.0),
        "look_around": (5.3, 9.7),
        "sniff": (4.7, 14.1),
    },
    ("C", "flat"): {
        "walk": (71.2, 17.9),
        "alert": (12.3, 9.1),
        "trot": (3.5, 4.4),
        "motor_babbling": (6.5, 8.0),
        "look_around": (4.5, 4.0),
        "sniff": (2.0, 6.1),
    },
    ("C", "hilly"): {
        "walk": (68.2, 21.0),
        "alert": (11.4, 8.5),
        "trot": (4.7, 4.9),
        "motor_babbling": (6.5, 8.0),
        "look_around": (5.1, 7.0),
        "sniff": (4.1, 12.2),
    },
}


def table3(body: str, config: str, terrain: str) -> Table3Row | None:
    """The paper's Table 3 row of a condition, or None if the paper has none."""
    return TABLE3.get((config, terrain)) if body == PAPER_BODY else None


def table4(body: str, config: str, terrain: str) -> dict[str, tuple[float, float]] | None:
    """The paper's Table 4 column of a condition, or None if the paper has none."""
    return TABLE4.get((config, terrain)) if body == PAPER_BODY else None
