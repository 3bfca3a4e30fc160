"""Where flocke's defaults differ from the paper's values, listed from the schema.

A setting declares the paper's value beside its default (``setting(…, paper=…, departure=…)``,
`flocke.config.schema`); a body's run-configuration defaults (`flocke.body.registry.CONFIG_DEFAULTS`)
give their reasons in ``CONFIG_DEPARTURES``. `departures` lists every setting whose default (or a
body's default, or its value in configuration A, B or C) is not the paper's value, with the
reason and where it was measured (``flocke config differs``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from flocke.config import schema
from flocke.config.reference import value_text


@dataclass(frozen=True)
class Departure:
    """One setting whose default is not the paper's value.

    Attributes:
        key: its dotted key.
        scope: ``default`` (every run), ``body <name>`` (that body's default) or
            ``configuration <letter>`` (that preset's value).
        paper: the paper's value.
        flocke: flocke's default.
        reason: why, and where it was measured.
    """

    key: str
    scope: str
    paper: Any
    flocke: Any
    reason: str


def _specs(root: Any) -> dict[str, schema.Setting]:
    return {s.key: s for s in schema.walk(root) if isinstance(s, schema.Setting)}


def departures(
    body_defaults: dict[str, dict[str, Any]],
    body_reasons: dict[str, dict[str, str]],
    root: Any | None = None,
    presets: dict[str, dict[str, Any]] | None = None,
    preset_reasons: dict[str, dict[str, str]] | None = None,
) -> list[Departure]:
    """Every setting whose default differs from the paper's value.

    Args:
        body_defaults: each body's dotted-key defaults (`flocke.body.registry.CONFIG_DEFAULTS`).
        body_reasons: each body's reasons by dotted key (`flocke.body.registry.CONFIG_DEPARTURES`).
        root: a config dataclass instance (default: `flocke.config.RunConfig()`).
        presets: the paper's configurations A, B, C as dotted-key changes (default: `flocke.config.presets`).
        preset_reasons: their reasons by dotted key (default: `flocke.config.presets.PRESET_DEPARTURES`).

    Raises:
        ValueError: a body default or preset departs from the paper's value without a reason.
    """
    from flocke.config import presets as p

    if root is None:
        from flocke.config import RunConfig

        root = RunConfig()
    presets = {k: p.PRESETS[k] for k in ("A", "B", "C")} if presets is None else presets
    preset_reasons = p.PRESET_DEPARTURES if preset_reasons is None else preset_reasons
    specs = _specs(root)
    out = []
    for s in specs.values():
        if s.spec is not None and s.spec.has_paper and s.default != s.spec.paper:
            out.append(Departure(s.key, "default", s.spec.paper, s.default, s.spec.departure))
    layers = [(f"body {b}", c, body_reasons.get(b) or {}) for b, c in body_defaults.items()]
    layers += [(f"configuration {n}", c, preset_reasons.get(n) or {}) for n, c in presets.items()]
    for scope, changes, reasons in layers:
        for key, value in changes.items():
            s = specs.get(key)
            if s is None or s.spec is None or not s.spec.has_paper or value == s.spec.paper:
                continue
            if not reasons.get(key):
                raise ValueError(
                    f"{scope}: {key} = {value!r} departs from the paper's {s.spec.paper!r} without a reason"
                )
            out.append(Departure(key, scope, s.spec.paper, value, reasons[key]))
    return out


def departures_markdown(rows: list[Departure]) -> str:
    """The list as a Markdown table (setting, where, paper, flocke, reason)."""
    lines = [
        "| Setting | Applies to | Paper | flocke | Why, and where it was measured |",
        "|---|---|---|---|---|",
    ]
    for d in rows:
        reason = d.reason.replace("|", "/")
        lines.append(f"| `{d.key}` | {d.scope} | `{value_text(d.paper)}` | `{value_text(d.flocke)}` | {reason} |")
    return "\n".join(lines) + "\n"
