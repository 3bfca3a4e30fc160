"""One place that maps a body name to its builder (a new body is one file plus one line here)."""

from __future__ import annotations

from collections.abc import Callable

from flocke.body import bommel_constants, go2_constants, hexapod_constants
from flocke.body.bommel import bommel_morphology
from flocke.body.go2 import go2_morphology
from flocke.body.hexapod import hexapod_morphology
from flocke.body.morphology import Morphology

BODIES: dict[str, Callable[[int | None], Morphology]] = {
    "go2": go2_morphology,
    "bommel": bommel_morphology,
    "hexapod": hexapod_morphology,
}

# Run-configuration defaults per body (dotted keys), applied before the A/B/C preset;
# the defaults in flocke.config are the paper's.
CONFIG_DEFAULTS: dict[str, dict] = {
    "go2": go2_constants.CONFIG_DEFAULTS,
    "bommel": bommel_constants.CONFIG_DEFAULTS,
    "hexapod": hexapod_constants.CONFIG_DEFAULTS,
}
# Why a body default differs from the paper's value, by dotted key (flocke.config.departures)
CONFIG_DEPARTURES: dict[str, dict[str, str]] = {
    "go2": go2_constants.CONFIG_DEPARTURES,
    "bommel": bommel_constants.CONFIG_DEPARTURES,
    "hexapod": hexapod_constants.CONFIG_DEPARTURES,
}


def body_names() -> list[str]:
    """Registered body names."""
    return sorted(BODIES)


def make_morphology(name: str, genome_seed: int | None = None) -> Morphology:
    """Builds the registered body ``name``.

    Args:
        name: a key of `BODIES`.
        genome_seed: passed to procedural bodies (ignored by fixed ones).
    """
    try:
        builder = BODIES[name]
    except KeyError:
        raise ValueError(f"unknown body {name!r} (known: {', '.join(body_names())})") from None
    return builder(genome_seed)
