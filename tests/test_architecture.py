"""The package's shape: layers that import only downward, no import circle, a tick that never calls back
up, the configuration a leaf, the run's file names declared once.

The import graph is read from the source: every ``import`` and ``from … import`` of a flocke
module, also inside functions and under ``if TYPE_CHECKING:`` (a circle a type checker sees is
a circle in the design).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "flocke"


def _modules() -> dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = list(p.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def import_graph() -> dict[str, set[str]]:
    """Module → the flocke modules it imports (a package's import counts as its ``__init__``)."""
    mods = _modules()

    def known(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        tree = ast.parse(path.read_text())
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        for node in ast.walk(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[: len(package.split(".")) - node.level + 1]
                    origin = ".".join(base + ([node.module] if node.module else []))
                else:
                    origin = node.module or ""
                # ``from pkg import sub`` imports the submodule; ``from mod import name`` the module
                targets = [f"{origin}.{a.name}" if f"{origin}.{a.name}" in mods else origin for a in node.names]
            for t in targets:
                if t.startswith("flocke"):
                    k = known(t)
                    if k and k != mod:
                        graph[mod].add(k)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in index:
                    index[w] = low[w] = counter
                    counter += 1
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                    break
                if w in on_stack:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on_stack.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return out


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_package_has_no_import_circle():
    graph = import_graph()
    assert len(graph) > 50 and graph["flocke.train"], "the graph was not read"
    assert "flocke.body.perturb" in graph["flocke.body.env"]  # imports under TYPE_CHECKING count too:
    assert "flocke.behavior" in graph["flocke.cognition.pipeline"]  # (this one is only for the type checker)
    assert cycles(graph) == []


# The layers, lowest first: a module imports only from its own layer or below.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("foundation", ("flocke", "flocke.config", "flocke.flog", "flocke.checkpoint", "flocke.rundir", "flocke.extras")),
    ("body", ("flocke.body", "flocke.envs")),
    ("spinal", ("flocke.spinal",)),
    ("neural", ("flocke.neural",)),
    ("behavior", ("flocke.behavior",)),
    ("cognition", ("flocke.cognition",)),
    ("brain", ("flocke.brain", "flocke.attribution")),
    (
        "run",
        (
            "flocke.configure",
            "flocke.metrics",
            "flocke.course_track",
            "flocke.learning_curve",
            "flocke.run_contract",
            "flocke.life",
            "flocke.train",
            "flocke.learners",
            "flocke.experiments.ppo",
            "flocke.experiments.ppo_determinism",
        ),
    ),
    ("tools", ("flocke.experiments", "flocke.analysis", "flocke.viz")),
    ("cli", ("flocke.cli", "flocke.__main__")),
)
# the one import that goes up, and why
UPWARD = {("flocke", "flocke.envs"): "import flocke registers the Gymnasium ids when Gymnasium is in use"}


def layer_of(module: str) -> int:
    """The layer of a module: its longest prefix in `LAYERS` (the PPO learner sits with the run)."""
    best, level = -1, -1
    for k, (_, prefixes) in enumerate(LAYERS):
        for p in prefixes:
            if (module == p or module.startswith(p + ".")) and len(p) > best:
                best, level = len(p), k
    assert level >= 0, f"{module} is in no layer"
    return level


def test_no_module_imports_a_higher_layer():
    up = [
        f"{m} ({LAYERS[layer_of(m)][0]}) imports {d} ({LAYERS[layer_of(d)][0]})"
        for m, deps in sorted(import_graph().items())
        for d in sorted(deps)
        if layer_of(d) > layer_of(m) and (m, d) not in UPWARD
    ]
    assert up == []
    assert layer_of("flocke.cognition.loop") > layer_of("flocke.neural.cerebellum") > layer_of("flocke.body.env")


def _calls_during(fn) -> set[tuple[str, str]]:
    """(caller module, callee module) of every call between flocke modules while ``fn`` runs."""
    import sys

    seen: set[tuple[str, str]] = set()

    def profile(frame, event, arg):
        if event == "call" and frame.f_back is not None:
            callee, caller = frame.f_globals.get("__name__", ""), frame.f_back.f_globals.get("__name__", "")
            if callee.startswith("flocke") and caller.startswith("flocke") and callee != caller:
                seen.add((caller, callee))

    sys.setprofile(profile)
    try:
        fn()
    finally:
        sys.setprofile(None)
    return seen


@pytest.mark.parametrize("letter", ["B", "C"])
def test_a_tick_never_calls_back_up(letter):
    """Every call made inside `Brain.step` goes to the caller's layer or below (no callback into the brain)."""
    from flocke.configure import resolve
    from flocke.train import Run

    changes = {"brain.cognition.dream.interval": 20, "brain.cognition.synaptogenesis.window_ticks": 10}
    run = Run(resolve(letter, None, steps=10**6, seed=1, **(changes if letter == "C" else {})), None)
    obs, info = run.obs, run.info
    brain, env = run.brain, run.env

    def ticks(n: int) -> None:
        o, i, r = obs, info, 0.0
        for _ in range(n):
            o, r, _, _, i = env.step(brain.step(o, i, r))

    ticks(30)  # warm: imports and compilation happen before the calls are watched
    calls = _calls_during(lambda: ticks(30))
    assert ("flocke.brain", "flocke.cognition.loop") in calls and ("flocke.brain", "flocke.neural") in calls
    if letter == "C":
        assert ("flocke.cognition.loop", "flocke.cognition.dream") in calls  # the dream ran and was watched
    up = sorted(f"{a} → {b}" for a, b in calls if layer_of(b) > layer_of(a))
    assert up == []


def test_the_configuration_is_a_leaf():
    graph = import_graph()
    for mod, deps in graph.items():
        if mod == "flocke.config" or mod.startswith("flocke.config."):
            outside = {d for d in deps if not (d == "flocke.config" or d.startswith("flocke.config."))}
            assert outside <= {"flocke"}, (mod, outside)


@pytest.mark.parametrize("name", ["config.json", "log.flog", "summary.json", "checkpoint.msgpack"])
def test_the_run_file_names_are_declared_once(name):
    literal = re.compile(rf"[\"']{re.escape(name)}[\"']")
    hits = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py") if literal.search(p.read_text())]
    assert hits == ["rundir.py"]
