"""The configuration as text: a resolved configuration as TOML (``flocke config show``), every
setting with its default, type, allowed values and doc (``flocke config list``) and the
configuration reference docs/configuration.md, all from the schema (`flocke.config.schema`).
"""

from __future__ import annotations

import dataclasses
import json
import typing
from collections.abc import Mapping, Sequence
from typing import Any

from flocke.config import schema
from flocke.config.defaults import RunConfig
from flocke.config.presets import BASELINES, PRESETS, config_names
from flocke.config.tools import TOOL_SECTIONS

DOC_COMMAND = "flocke config list --markdown > docs/configuration.md"


# --------------------------------------------------------------------------- values
def value_text(value: Any) -> str:
    """``value`` as a TOML value (strings quoted, lists bracketed); None as ``none``."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value).replace("\x7f", "\\u007f")
    if isinstance(value, list | tuple):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def compact_allowed(tp: Any, spec: schema.Spec | None) -> str:
    """What a setting may hold, in a few characters: ``[0, 1]``, ``walk | trot``, ``5 × (-∞, ∞)``."""
    base, optional = schema._optional(tp)
    is_list = typing.get_origin(base) is tuple
    item = typing.get_args(base)[0] if is_list else base
    choices = spec.allowed_values() if spec else None
    if item is bool:
        text = "true | false"
    elif choices is not None:
        text = " | ".join(str(c) for c in choices)
    elif item in (int, float):
        text = (schema.interval(spec) if spec else "") or "(-∞, ∞)"
        if spec is not None and spec.multiple_of:
            text += f", multiple of {spec.multiple_of}"
    else:
        text = "any string"
    if is_list:
        n = spec.length if spec is not None and spec.length is not None else None
        text = f"{n} × {text}" if n is not None else f"list of {text}"
    return f"{text}, or none" if optional else text


# --------------------------------------------------------------------------- config show
def toml_text(cfg: Any) -> str:
    """A config dataclass as TOML that `flocke.configure.resolve` reads back to the same configuration
    (a None value, which TOML cannot hold, is a comment: leaving it out keeps the default)."""
    lines: list[str] = []

    def emit(obj: Any, prefix: str) -> None:
        leaves, nested = [], []
        for f in dataclasses.fields(obj):
            v = getattr(obj, f.name)
            (nested if dataclasses.is_dataclass(v) else leaves).append((f.name, v))
        if leaves:
            if prefix:
                lines.extend(["", f"[{prefix}]"])
            for name, v in leaves:
                lines.append(f"# {name} = none" if v is None else f"{name} = {value_text(v)}")
        for name, v in nested:
            emit(v, f"{prefix}.{name}" if prefix else name)

    emit(cfg, "")
    return "\n".join(lines) + "\n"


def json_text(cfg: Any) -> str:
    """A config dataclass as the JSON of a run's ``config.json``."""
    from flocke.config.resolution import to_dict

    return json.dumps(to_dict(cfg), indent=2) + "\n"


# --------------------------------------------------------------------------- config list
def entries(prefix: str = "") -> list[schema.Setting | schema.Section]:
    """Every section and setting of a run's configuration, then of the tools, whose key starts with ``prefix``."""
    out: list[schema.Setting | schema.Section] = list(schema.walk(RunConfig()))
    for name, cls in TOOL_SECTIONS.items():
        out.append(schema.Section(name, cls))
        out.extend(schema.walk(cls(), name + "."))
    return [e for e in out if _matches(e.key, prefix)]


def _matches(key: str, prefix: str) -> bool:
    return not prefix or key == prefix or key.startswith(prefix.rstrip(".") + ".")


def _spec(s: schema.Setting, registered: Mapping[str, Sequence[str]]) -> schema.Spec | None:
    """The setting's spec, with the names a registry allows: the configuration names (`presets`), and
    those a registry above the configuration gives (``registered``)."""
    registered = {"config": config_names(), **registered}
    if s.key in registered:
        return dataclasses.replace(s.spec or schema.Spec(s.doc), choices=tuple(registered[s.key]))
    return s.spec


def listing(prefix: str = "", registered: Mapping[str, Sequence[str]] | None = None) -> str:
    """One line per setting: key, type, default, allowed values, doc (``flocke config list``).

    Args:
        prefix: only the settings whose key starts with it.
        registered: allowed names of the settings that name a registered thing (`flocke.configure.REGISTERED`).
    """
    registered = registered or {}
    rows = [
        (s.key, schema.type_name(s.type), value_text(s.default), compact_allowed(s.type, _spec(s, registered)), s.doc)
        for s in entries(prefix)
        if isinstance(s, schema.Setting)
    ]
    if not rows:
        return ""
    # columns as wide as their usual cell (a long default or range just pushes its line's doc along)
    widths = [min(max(len(r[i]) for r in rows), cap) for i, cap in enumerate((60, 14, 12, 26))]
    return (
        "\n".join("  ".join(c.ljust(w) for c, w in zip(r[:4], widths, strict=True)) + "  " + r[4] for r in rows) + "\n"
    )


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


PREAMBLE = f"""# Configuration reference

<!-- generated from the schema by `{DOC_COMMAND}`; do not edit by hand (a test compares) -->

Every setting of a run, with its default, type, allowed values and meaning. A run's
configuration is resolved as defaults → the body's defaults → the preset (`--config A|B|C|ppo`)
→ a config file (`--config-file`, TOML or JSON, nested tables or dotted keys) → the command-line
flags, and then validated; the resolved configuration is written to the run directory as
`config.json`.

```sh
flocke config show --config C --body bommel   # the resolved configuration, as TOML (--json: as config.json)
flocke config show --run runs/a1              # the configuration a run used
flocke config list brain.rstdp                # the settings under a key, with default, type, range and doc
```

`flocke config show` prints TOML that `--config-file` reads back to the same configuration.

## Validation

Every value is checked against its setting before anything is written: its type (an integer is
accepted where a number is expected, nothing else is converted), its allowed values (every
number finite; ranges written as intervals, `[0, 1]` inclusive, `(0, 1]` excluding 0) and, for
`none`-able settings, `none` (JSON `null`; in TOML leave the key out). Then the relations between
settings (gate weights, hysteresis thresholds, spawn distances, the cognitive steps'
dependencies) and the size of every structure a run allocates: the spiking network's populations
and expected synapses from its layout (the workspace's broadcast must fit its hidden layer), the
concept nodes of synaptogenesis, the episodic memory with its replay sequences and PPO's networks
and rollout buffer; a configuration whose structures together need more than an estimated 8 GiB
is refused, naming the setting that grew them most, before anything is allocated. Every key path
is checked exactly (`brain.cpg.gain.` is refused), and `config` names the preset wherever it is
given (`--config`, `--set config=…`, a config file's `config`): all must agree. The same checks
serve `flocke run`, `flocke resume`, `flocke ablate` (sweep files and their overrides) and the
Python API (`flocke.configure.resolve`, `from_dict`, `override`, `validate`). A bad value is
reported as one line that names the key, the value and what is allowed, e.g.

    error: brain.rstdp.eta: -0.5 is not a finite number in [0, 1]

and the command exits with status 2 without writing anything.

## The schema, and how to add a setting

Each setting is declared once, in its layer's module of `src/flocke/config/defaults/` (`env`, `spinal`,
`neural`, `behavior`, `cognition`, `controls`; the brain and the run in its `__init__.py`), beside its default:

```python
eta: float = setting(0.001, ge=0.0, le=1.0, doc="η, learning rate of Δw = η · R(t) · e(t)")
```

The annotation gives the type (`int`, `float`, `bool`, `str`, `tuple[X, ...]`, `X | None`);
`ge`/`gt`/`le`/`lt` bound a number (and each item of a list), `choices` lists the allowed values
(or names a function returning them), `length` fixes a list's length, `multiple_of` an integer's
step; `doc` is one line, its unit first ("s, decay of …"). Choose the range from the setting's
meaning (probabilities and shares in `[0, 1]`, time constants `> 0`, counts `≥ 1` where zero
would break a division), not from the values tried so far. The declaration lives in the field's
metadata, so it changes neither the default nor `config.json`. A new section is a frozen
dataclass whose leaf fields are all declared with `setting(…)`, added as a field of its parent
with `field(default_factory=…)`. Relations between settings belong in
`flocke.configure.validate`. The test suite fails for a field without a declaration and
when this page is out of date: regenerate it with `{DOC_COMMAND}`.

The `plot`, `replay` and `dashboard` sections are the defaults of those commands, not part of a
run's configuration: give them to their command (`flocke plot RUN --set plot.dpi=90`; a flag
such as `--dpi` wins over `--set`).
"""


def markdown(body_defaults: dict[str, dict], registered: Mapping[str, Sequence[str]] | None = None) -> str:
    """docs/configuration.md: the preamble, a table per section, the presets and body defaults.

    Args:
        body_defaults: each body's configuration defaults (`flocke.body.registry.CONFIG_DEFAULTS`).
        registered: allowed names of the settings that name a registered thing (`flocke.configure.REGISTERED`).
    """
    registered = registered or {}
    out = [PREAMBLE]
    top = [s for s in schema.walk(RunConfig()) if isinstance(s, schema.Setting) and "." not in s.key]
    out.append(_table("The run", "", top, registered))
    sections: list[tuple[schema.Section, list[schema.Setting]]] = []
    for e in entries():
        if isinstance(e, schema.Section):
            sections.append((e, []))
        elif sections and e.key.rpartition(".")[0] == sections[-1][0].key:
            sections[-1][1].append(e)
    for sec, rows in sections:
        out.append(_table(f"`{sec.key}`", sec.doc, rows, registered))
    out.append("## Presets and body defaults\n")
    out.append("Overrides of the defaults above, by dotted key (paper §4.2; `ppo` is the PPO baseline, §4.3).\n")
    bullets = [_overrides(f"`--config {name}`", changes) for name, changes in [*PRESETS.items(), *BASELINES.items()]]
    bullets += [_overrides(f"`--body {name}`", changes) for name, changes in body_defaults.items()]
    out.append("\n".join(bullets))
    return "\n".join(out).rstrip("\n") + "\n"


def _table(title: str, doc: str, rows: list[schema.Setting], registered: Mapping[str, Sequence[str]]) -> str:
    lines = [f"## {title}\n"]
    if doc:
        lines.append(f"{doc}\n")
    if rows:
        lines.append("| setting | type | default | allowed | meaning |")
        lines.append("|---|---|---|---|---|")
        for s in rows:
            name = s.key.rpartition(".")[2]
            cells = (
                f"`{name}`",
                schema.type_name(s.type),
                f"`{value_text(s.default)}`",
                compact_allowed(s.type, _spec(s, registered)),
                s.doc,
            )
            lines.append("| " + " | ".join(_cell(c) for c in cells) + " |")
        lines.append("")
    return "\n".join(lines)


def _overrides(title: str, changes: dict[str, Any]) -> str:
    if not changes:
        return f"- {title}: the defaults"
    items = ", ".join(f"`{k} = {value_text(v)}`" for k, v in changes.items())
    return f"- {title}: {items}"
