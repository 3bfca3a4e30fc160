"""`flocke export RUN --neuroml F.nml.h5`: the spiking network as NeuroML 2 (libNeuroML; the ``neuroml`` extra).

**The neuron.** flocke integrates Izhikevich's 2003 form (`flocke.neural.izhikevich`, dimensionless,
v in mV, t in ms)::

    dv/dt = 0.04 v² + 5 v + 140 − u + I,    du/dt = a (b v − u),    v ≥ 30 mV: v ← c, u ← u + d

NeuroML's ``izhikevichCell`` is that form, but its inputs and synapses must be dimensionless and
NeuroML has no dimensionless exponential synapse. Its ``izhikevich2007Cell``
(C dv/dt = k (v − vr)(v − vt) − u' + I', du'/dt = a (b (v − vr) − u'), v > vpeak: v ← c, u' ← u' + d)
is the same model, exactly, with

    C = 1 pF, k = 0.04 nS/mV, vr and vt the roots of 0.04 v² + 5 v + 140 (−82.656 and −42.344 mV),
    vpeak = 30 mV, a in 1/ms, b in nS, c in mV, d in pA, u' = u − b·vr, I' = I − b·vr (pA),

since k (v − vr)(v − vt) = 0.04 v² + 5 v + 140 and du'/dt = a (b v − u). flocke's currents are
then pA; the constant −b·vr (+16.53 pA for b = 0.2) is one more input of every cell
(``izh2003_offset_<kind>``). The cell's u' starts at 0 (NeuroML has no per-cell initial state),
where flocke's u − b·vr stands at the exported step; v starts at the kind's resting potential.

**The synapse.** flocke's synaptic current jumps by gain·w at a presynaptic spike and decays with
τ_syn: PyNN's ``expCurrSynapse`` (τ_syn in ms, the jump ``weight`` in nA), so each connection's
weight is gain·w / 1000, its delay one integration sub-step (a spike acts from the next sub-step).

**The inputs.** The recorded external current of each neuron (`flocke.analysis.network_snapshot`),
constant over each 5 ms control step k: a pulse generator ``step_k`` (delay 5k ms, duration 5 ms,
amplitude 1 pA) and per population one input list whose per-input weight is the neuron's current
in pA at that step.

**The file.** NeuroML's HDF5 format, written straight from arrays with PyTables as libNeuroML
writes (projections as (pre, post, weight, delay) tables): 3.2 M connections in one file of
tens of MB, written in seconds, where NeuroML's XML would spend ~90 bytes per connection. The
cells, the synapse and the pulse generators are NeuroML XML inside it (``neuroml_top_level``).
`read` loads it back (`read_libneuroml` with libNeuroML's reader); `validate` checks it with pyNeuroML.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import warnings
from pathlib import Path

import numpy as np

from flocke import __version__
from flocke.analysis.network_snapshot import NetworkSnapshot, Projection
from flocke.extras import require

SUFFIX = ".nml.h5"
SYNAPSE = "flocke_syn"
CELL = {"E": "flocke_rs", "I": "flocke_fs"}
FULL_XML_MAX = 100_000  # table rows up to which the whole document goes to jNeuroML as XML
NAMP_PER_UNIT = 1e-3  # flocke's current unit is 1 pA (with C = 1 pF); NeuroML's synaptic weight is in nA


def require_neuroml():
    """libNeuroML, or `flocke.extras.MissingExtra` naming the ``neuroml`` extra."""
    require("tables", "neuroml", "NeuroML export")
    return require("neuroml", "neuroml", "NeuroML export")


def quadratic_roots() -> tuple[float, float]:
    """vr, vt (mV): the roots of 0.04 v² + 5 v + 140, lower first."""
    disc = math.sqrt(5.0**2 - 4 * 0.04 * 140.0)
    return (-5.0 - disc) / 0.08, (-5.0 + disc) / 0.08


def izhikevich2007(a: float, b: float, c: float, d: float) -> dict[str, float]:
    """The izhikevich2007Cell parameters (C pF, k nS/mV, vr vt vpeak c mV, a 1/ms, b nS, d pA) of flocke's a, b, c, d,
    with ``offset``: the constant current (pA) I' − I = −b·vr."""
    vr, vt = quadratic_roots()
    return {"C": 1.0, "k": 0.04, "vr": vr, "vt": vt, "vpeak": 30.0, "a": a, "b": b, "c": c, "d": d, "offset": -b * vr}


def _g(x: float) -> str:
    return f"{x:.12g}"


def top_level(snap: NetworkSnapshot, doc_id: str):
    """The NeuroML document without its network: the two cells, the synapse, the pulse generators."""
    nml = require_neuroml()
    doc = nml.NeuroMLDocument(id=doc_id, notes=_notes(snap))
    steps = snap.inputs.shape[0]
    for kind, (a, b, c, d) in snap.kinds.items():
        p = izhikevich2007(a, b, c, d)
        v0 = (-(5 - b) - math.sqrt((5 - b) ** 2 - 22.4)) / 0.08  # the kind's resting potential (2003 form)
        doc.izhikevich2007_cells.append(
            nml.Izhikevich2007Cell(
                id=CELL[kind], C=f"{_g(p['C'])}pF", v0=f"{_g(v0)}mV", k=f"{_g(p['k'])}nS_per_mV",
                vr=f"{_g(p['vr'])}mV", vt=f"{_g(p['vt'])}mV", vpeak=f"{_g(p['vpeak'])}mV", a=f"{_g(a)}per_ms",
                b=f"{_g(b)}nS", c=f"{_g(c)}mV", d=f"{_g(d)}pA",
            )
        )  # fmt: skip
        doc.pulse_generators.append(
            nml.PulseGenerator(
                id=f"izh2003_offset_{kind}", delay="0ms", duration=f"{_g(steps * snap.dt_ms)}ms",
                amplitude=f"{_g(p['offset'])}pA",
            )
        )  # fmt: skip
    doc.exp_curr_synapses.append(nml.ExpCurrSynapse(id=SYNAPSE, tau_syn=snap.tau_syn))
    for k in range(steps):
        doc.pulse_generators.append(
            nml.PulseGenerator(id=f"step_{k}", delay=f"{_g(k * snap.dt_ms)}ms", duration=f"{_g(snap.dt_ms)}ms",
                               amplitude="1pA")
        )  # fmt: skip
    return doc


def _notes(snap: NetworkSnapshot) -> str:
    return (
        f"flocke {__version__}: the spiking network of run {snap.run} ({snap.body}, configuration {snap.config}, "
        f"seed {snap.seed}) at step {snap.step}, {snap.n} Izhikevich neurons, {snap.n_synapses} synapses, and the "
        f"external currents of the {snap.inputs.shape[0]} control steps of {_g(snap.dt_ms)} ms after it. "
        "Izhikevich 2003 (flocke) as izhikevich2007Cell: C = 1 pF, k = 0.04 nS/mV, vr and vt the roots of "
        "0.04 v^2 + 5 v + 140, plus a constant input of -b*vr pA (izh2003_offset_*)."
    )


def _xml(doc) -> str:
    from neuroml.writers import NeuroMLWriter

    buf = io.StringIO()
    NeuroMLWriter.write(doc, buf, close=False)
    return buf.getvalue()


def write(snap: NetworkSnapshot, path: str | Path) -> Path:
    """Writes ``snap`` as a NeuroML HDF5 file (``.nml.h5``; a temporary file beside it, moved into place)."""
    require_neuroml()
    import tables

    path = Path(path)
    doc_id = "flocke_" + "".join(ch if ch.isalnum() else "_" for ch in Path(snap.run).name)
    xml = _xml(top_level(snap, doc_id))
    tmp = path.with_name(f".{path.name}.partial")
    filters = tables.Filters(complib="zlib", complevel=1, shuffle=True)  # zlib: every HDF5 reader has it
    try:
        with warnings.catch_warnings(), tables.open_file(str(tmp), mode="w", title=doc_id, filters=filters) as h5:
            warnings.simplefilter("ignore", tables.NaturalNameWarning)  # NeuroML's "property:<tag>" attributes
            root = h5.create_group("/", "neuroml", "Root NeuroML group")
            root._f_setattr("id", doc_id)
            root._f_setattr("notes", _notes(snap))
            root._f_setattr("GENERATED_BY", f"flocke {__version__} (flocke export --neuroml)")
            root._f_setattr("neuroml_top_level", xml)
            net = h5.create_group(root, "network")
            net._f_setattr("id", "network")
            net._f_setattr("notes", f"{len(snap.populations)} populations, {len(snap.projections)} projections")
            for p in snap.populations:
                g = h5.create_group(net, f"population_{p['name']}")
                g._f_setattr("id", p["name"])
                g._f_setattr("component", CELL[p["kind"]])
                g._f_setattr("size", int(p["stop"] - p["start"]))
                g._f_setattr("property:flocke_first_neuron", str(p["start"]))  # its place in flocke's numbering
            for pr in snap.projections:
                g = h5.create_group(net, f"projection_{pr.name}")
                for k, v in (("id", pr.name), ("type", "projection"), ("presynapticPopulation", pr.pre),
                             ("postsynapticPopulation", pr.post), ("synapse", SYNAPSE)):  # fmt: skip
                    g._f_setattr(k, v)
                a = np.empty((pr.w.size, 4), dtype=np.float32)
                a[:, 0], a[:, 1] = pr.pre_idx, pr.post_idx
                a[:, 2] = pr.current * NAMP_PER_UNIT
                a[:, 3] = snap.h_ms
                arr = h5.create_carray(g, pr.name, obj=a, title=f"Connections of cells in {pr.name}")
                for k, v in enumerate(("pre_cell_id", "post_cell_id", "weight", "delay")):
                    arr._f_setattr(f"column_{k}", v)
            for p in snap.populations:
                size = p["stop"] - p["start"]
                _input_list(h5, net, f"offset_{p['name']}", f"izh2003_offset_{p['kind']}", p["name"], np.ones(size))
                for k in range(snap.inputs.shape[0]):
                    cur = snap.inputs[k, p["start"] : p["stop"]]
                    _input_list(h5, net, f"input_{p['name']}_step_{k}", f"step_{k}", p["name"], cur)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def _input_list(h5, net, list_id: str, component: str, population: str, weights: np.ndarray) -> None:
    g = h5.create_group(net, f"inputList_{list_id}")
    g._f_setattr("id", list_id)
    g._f_setattr("component", component)
    g._f_setattr("population", population)
    a = np.zeros((weights.size, 5), dtype=np.float32)
    a[:, 0] = a[:, 1] = np.arange(weights.size)
    a[:, 3] = 0.5
    a[:, 4] = weights
    arr = h5.create_array(g, list_id, obj=a, title=f"Locations of inputs in {list_id}")  # small: contiguous, fast
    for k, v in enumerate(("id", "target_cell_id", "segment_id", "fraction_along", "weight")):
        arr._f_setattr(f"column_{k}", v)


def read(path: str | Path) -> dict:
    """The file read back: cells, populations, synapse, projections and inputs as arrays.

    Reads the NeuroML HDF5 layout directly with PyTables (libNeuroML's own reader, `read_libneuroml`,
    walks every row in Python: minutes for millions of connections) and the top-level XML with libNeuroML.

    Returns:
        ``{"cells": {id: {param: text}}, "populations": {id: (component, size)}, "synapse": id,
        "projections": {id: {"pre", "post", "synapse", "pre_idx", "post_idx", "weight", "delay"}},
        "inputs": {id: {"component", "population", "target", "weight"}}, "pulse_generators": {id: (delay,
        duration, amplitude)}}``
    """
    require_neuroml()
    import tables
    from neuroml.loaders import read_neuroml2_string

    out: dict = {"populations": {}, "projections": {}, "inputs": {}}
    with tables.open_file(str(path), mode="r") as h5:
        root = h5.root.neuroml
        xml = root._v_attrs["neuroml_top_level"]
        doc = _quietly(read_neuroml2_string, xml.decode() if isinstance(xml, bytes) else str(xml), verbose=False)
        for g in root.network._f_iter_nodes("Group"):
            a = g._v_attrs
            name = g._v_name
            if name.startswith("population_"):
                out["populations"][str(a["id"])] = (str(a["component"]), int(a["size"]))
                if "property:flocke_first_neuron" in a._v_attrnames:
                    out.setdefault("first_neuron", {})[str(a["id"])] = int(a["property:flocke_first_neuron"])
                continue
            (arr_node,) = list(g._f_iter_nodes("Array"))
            arr = arr_node.read()
            col = {
                str(arr_node._v_attrs[k]): int(k.split("_")[1])
                for k in arr_node._v_attrs._f_list()
                if k.startswith("column_")
            }
            if name.startswith("projection_"):
                out["projections"][str(a["id"])] = {
                    "pre": str(a["presynapticPopulation"]), "post": str(a["postsynapticPopulation"]),
                    "synapse": str(a["synapse"]), "pre_idx": arr[:, col["pre_cell_id"]].astype(np.int64),
                    "post_idx": arr[:, col["post_cell_id"]].astype(np.int64),
                    "weight": arr[:, col["weight"]].astype(np.float32),
                    "delay": arr[:, col["delay"]].astype(np.float32),
                }  # fmt: skip
            elif name.startswith("inputList_"):
                out["inputs"][str(a["id"])] = {
                    "component": str(a["component"]), "population": str(a["population"]),
                    "target": arr[:, col["target_cell_id"]].astype(np.int64), "weight": arr[:, col["weight"]],
                }  # fmt: skip
    out["cells"] = {
        c.id: {k: getattr(c, k) for k in ("C", "v0", "k", "vr", "vt", "vpeak", "a", "b", "c", "d")}
        for c in doc.izhikevich2007_cells
    }
    out["synapse"] = doc.exp_curr_synapses[0].id if doc.exp_curr_synapses else None
    out["tau_syn"] = float(doc.exp_curr_synapses[0].tau_syn) if doc.exp_curr_synapses else None
    out["pulse_generators"] = {g.id: (g.delay, g.duration, g.amplitude) for g in doc.pulse_generators}
    return out


def read_libneuroml(path: str | Path) -> dict:
    """The file as libNeuroML's loader reads it (``read_neuroml2_file``, optimised): populations, projections
    and inputs as `read` returns them. Slow for large networks (it walks every row in Python)."""
    require_neuroml()
    from neuroml.loaders import read_neuroml2_file

    doc = _quietly(read_neuroml2_file, str(path), include_includes=False, verbose=False, optimized=True)
    net = doc.networks[0]
    pops = {p.id: (p.component, int(p.size)) for p in net.populations}
    projections = {}
    for pr in net.projections:
        arr, col = _table(pr.connections, pr.connection_wds)
        projections[pr.id] = {
            "pre": pr.presynaptic_population, "post": pr.postsynaptic_population, "synapse": pr.synapse,
            "pre_idx": arr[:, col["pre_cell_id"]].astype(np.int64),
            "post_idx": arr[:, col["post_cell_id"]].astype(np.int64),
            "weight": arr[:, col["weight"]].astype(np.float32), "delay": arr[:, col["delay"]].astype(np.float32),
        }  # fmt: skip
    inputs = {}
    for il in net.input_lists:
        arr, col = _table(il.input, il.input_ws)
        inputs[il.id] = {"component": il.component, "population": il.populations,
                         "target": arr[:, col["target_cell_id"]].astype(np.int64),
                         "weight": arr[:, col["weight"]]}  # fmt: skip
    cells = {c.id: {k: getattr(c, k) for k in ("C", "v0", "k", "vr", "vt", "vpeak", "a", "b", "c", "d")}
             for c in doc.izhikevich2007_cells}  # fmt: skip
    return {"cells": cells, "populations": pops, "projections": projections, "inputs": inputs}


def _table(*lists) -> tuple[np.ndarray, dict[str, int]]:
    """The array of libNeuroML's optimised (HDF5-backed) list among ``lists``, with its column index by name."""
    for lst in lists:
        arr = getattr(lst, "array", None)
        if isinstance(arr, np.ndarray) and arr.ndim == 2:
            return arr, {str(k): int(v) for k, v in lst.indices.items()}
    raise ValueError("the NeuroML file's connections or inputs are not an HDF5 table (not written by flocke?)")


def _quietly(fn, *args, **kw):
    """Calls ``fn`` with libNeuroML's logging at warnings and its prints swallowed (it logs and prints the XML)."""
    import logging

    loggers = [logging.getLogger(n) for n in ("NeuroMLHdf5Parser", "neuroml", "NeuroMLXMLParser", "pyneuroml")]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.WARNING)
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            return fn(*args, **kw)
    finally:
        for lg, lv in zip(loggers, levels, strict=True):
            lg.setLevel(lv)


def sample_document(path: str | Path, per_projection: int | None = 50, per_input_list: int | None = 5):
    """The document as libNeuroML objects for NeuroML XML, with the first ``per_projection`` connections of
    each projection and ``per_input_list`` inputs of each input list (None: all of them)."""
    nml = require_neuroml()
    from neuroml.loaders import read_neuroml2_string

    data = read(path)
    import tables

    with tables.open_file(str(path), mode="r") as h5:
        xml = h5.root.neuroml._v_attrs["neuroml_top_level"]
    doc = _quietly(read_neuroml2_string, xml.decode() if isinstance(xml, bytes) else str(xml), verbose=False)
    net = nml.Network(id="network")
    doc.networks.append(net)
    for pid, (comp, size) in data["populations"].items():
        net.populations.append(nml.Population(id=pid, component=comp, size=size))
    for prid, pr in data["projections"].items():
        proj = nml.Projection(id=prid, presynaptic_population=pr["pre"], postsynaptic_population=pr["post"],
                              synapse=pr["synapse"])  # fmt: skip
        for i in range(pr["weight"].size if per_projection is None else min(per_projection, pr["weight"].size)):
            proj.connection_wds.append(
                nml.ConnectionWD(id=i, pre_cell_id=f"../{pr['pre']}[{pr['pre_idx'][i]}]",
                                 post_cell_id=f"../{pr['post']}[{pr['post_idx'][i]}]", weight=float(pr["weight"][i]),
                                 delay=f"{_g(float(pr['delay'][i]))}ms")
            )  # fmt: skip
        net.projections.append(proj)
    for ilid, il in data["inputs"].items():
        lst = nml.InputList(id=ilid, component=il["component"], populations=il["population"])
        for i in range(il["weight"].size if per_input_list is None else min(per_input_list, il["weight"].size)):
            lst.input_ws.append(nml.InputW(id=i, target=f"../{il['population']}[{il['target'][i]}]",
                                           destination="synapses", weight=float(il["weight"][i])))  # fmt: skip
        net.input_lists.append(lst)
    return doc


def check_tables(path: str | Path) -> list[str]:
    """What is wrong with the file's tables (an empty list when nothing is)."""
    data = read(path)
    sizes = {k: v[1] for k, v in data["populations"].items()}
    out = []
    for pid, pr in data["projections"].items():
        for side, idx in (("pre", pr["pre_idx"]), ("post", pr["post_idx"])):
            n = sizes.get(pr[side])
            if n is None:
                out.append(f"projection {pid}: no population {pr[side]!r}")
            elif idx.size and (idx.min() < 0 or idx.max() >= n):
                out.append(f"projection {pid}: a {side}synaptic cell outside {pr[side]} (size {n})")
        if not np.isfinite(pr["weight"]).all() or (pr["delay"] <= 0).any():
            out.append(f"projection {pid}: a weight that is not finite or a delay that is not positive")
    for iid, il in data["inputs"].items():
        n = sizes.get(il["population"])
        if n is None or (il["target"].size and (il["target"].min() < 0 or il["target"].max() >= n)):
            out.append(f"input list {iid}: a target outside population {il['population']!r}")
        if il["component"] not in data["pulse_generators"]:
            out.append(f"input list {iid}: no pulse generator {il['component']!r}")
    return out


def validate(path: str | Path, full_max: int = FULL_XML_MAX) -> tuple[bool, str]:
    """Checks the file with pyNeuroML (``pynml -validate``: jNeuroML against the NeuroML 2 schema) and `check_tables`.

    jNeuroML reads NeuroML XML only, so the document goes to it as XML (`sample_document`): whole —
    every connection and input — when it has at most ``full_max`` table rows, else with a sample of
    each table (every element type, parameter, unit and reference), while `check_tables` checks
    every row. (libNeuroML's own validator is no help here: in version 0.6 it rejects every HDF5
    file, its own included, for the cell paths its reader leaves empty.)

    Returns:
        (valid, what the validators said).
    """
    require("pyneuroml", "neuroml", "NeuroML validation")
    import tempfile

    from neuroml.writers import NeuroMLWriter
    from pyneuroml.pynml import validate_neuroml2 as jnml_validate

    data = read(path)
    rows = sum(p["weight"].size for p in data["projections"].values()) + sum(
        i["weight"].size for i in data["inputs"].values()
    )
    whole = rows <= full_max
    messages = []
    with tempfile.TemporaryDirectory(prefix="flocke-nml-") as tmp:
        xml = Path(tmp) / "document.net.nml"
        NeuroMLWriter.write(sample_document(path, None if whole else 50, None if whole else 5), str(xml))
        ok, text = _quietly(jnml_validate, str(xml), verbose_validate=False, return_string=True)
    what = f"the whole document, {rows:,} table rows" if whole else f"every element type, a sample of {rows:,} rows"
    messages.append(f"pyNeuroML (jNeuroML, NeuroML 2 schema; {what}): {'valid' if ok else 'INVALID'}")
    if not ok:
        messages.append(text.strip()[-800:])
    problems = check_tables(path)
    verdict = "; ".join(problems) if problems else "consistent"
    messages.append("tables (every connection's cells within its populations, finite weights, positive delays, "
                    f"every input's cell within its population): {verdict}")  # fmt: skip
    return ok and not problems, "\n".join(messages)


def _quantity(text: str) -> float:
    """The number of a NeuroML quantity (``"0.02per_ms"`` → 0.02, ``"-65mV"`` → -65)."""
    import re

    m = re.match(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)", str(text))
    if not m:
        raise ValueError(f"not a NeuroML quantity: {text!r}")
    return float(m.group(1))


def to_snapshot(path: str | Path) -> NetworkSnapshot:
    """The network a flocke NeuroML file describes, as a `NetworkSnapshot` (what `flocke.analysis.pynn_export`
    writes PyNN from): the NeuroML → PyNN round trip.

    The file carries no per-cell state: each neuron starts at its kind's resting potential (``v0``)
    with the 2007 form's u' = 0, i.e. u = b·vr; the synaptic currents start at 0. Weights come back
    as float32, the recorded currents too (the HDF5 tables are float32).
    """
    data = read(path)
    cells = {cid: {k: _quantity(v) for k, v in c.items()} for cid, c in data["cells"].items()}
    kind_of_cell = {cid: kind for kind, cid in CELL.items()}
    first = data.get("first_neuron") or {}
    names = sorted(data["populations"], key=lambda k: (first.get(k, 0), k))
    pops, start = [], 0
    for name in names:
        comp, size = data["populations"][name]
        begin = first.get(name, start)
        pops.append({"name": name, "start": begin, "stop": begin + size, "kind": kind_of_cell.get(comp, "E")})
        start = begin + size
    n = max(p["stop"] for p in pops)
    kinds = {}
    v = np.zeros(n)
    u = np.zeros(n)
    for kind, cid in CELL.items():
        c = cells[cid]
        kinds[kind] = (c["a"], c["b"], c["c"], c["d"])
        for p in (p for p in pops if p["kind"] == kind):
            v[p["start"] : p["stop"]] = c["v0"]
            u[p["start"] : p["stop"]] = c["b"] * c["vr"]
    projections = []
    for pid, pr in sorted(data["projections"].items()):
        projections.append(
            Projection(
                name=pid, pre=pr["pre"], post=pr["post"], pre_idx=pr["pre_idx"].astype(np.int32),
                post_idx=pr["post_idx"].astype(np.int32), w=(pr["weight"].astype(np.float64) / NAMP_PER_UNIT).astype(
                    np.float32), gain=1.0, plastic=False,
            )
        )  # fmt: skip
    delays = {float(pr["delay"][0]) for pr in data["projections"].values() if pr["delay"].size}
    steps = sorted(int(k.split("_")[1]) for k in data["pulse_generators"] if k.startswith("step_"))
    dt = _quantity(data["pulse_generators"][f"step_{steps[0]}"][1]) if steps else 5.0
    inputs = np.zeros((len(steps), n))
    start_of = {p["name"]: p["start"] for p in pops}
    for il in data["inputs"].values():
        if il["component"].startswith("step_"):
            k = int(il["component"].split("_")[1])
            inputs[k, start_of[il["population"]] + il["target"]] = il["weight"]
    empty = np.zeros((len(steps), n), dtype=np.int16)
    return NetworkSnapshot(
        run=str(path), body="", config="", seed=0, step=0, dt_ms=dt, h_ms=delays.pop() if len(delays) == 1 else 0.5,
        tau_syn=float(data["tau_syn"]), kinds=kinds, populations=pops, projections=projections, v=v, u=u,
        i_syn=np.zeros(n), inputs=inputs, counts=empty, replayed=empty, notes={"from": "neuroml"},
    )  # fmt: skip
