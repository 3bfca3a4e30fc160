"""`flocke export RUN --pynn F.py`: the spiking network as a PyNN model (a script and its arrays, F.npz).

The script is plain PyNN (``python F.py --simulator nest`` prints the population rates; ``import``
it and call ``run()`` or ``build(sim, load())`` to use the network in one's own model):

- **neurons**: PyNN's ``Izhikevich`` — Izhikevich 2003, the form flocke integrates — with flocke's
  a, b, c, d per kind and each neuron's v and u at the exported step;
- **synapses**: PyNN's Izhikevich on NEST (NEST's ``izhikevich``) has voltage-jump synapses: a
  spike moves v by its weight in mV at once. flocke's synaptic current jumps by gain·w and
  decays with τ_syn (5 ms), delivering a charge of gain·w·τ_syn (mV with C = 1); the PyNN weight
  is that charge, so the two agree in charge and differ in its timing (at once against spread
  over ~τ_syn). `euler_reference` measures what this costs: the same network and currents with
  either synapse in one plain Euler integrator at NEST's 0.1 ms;
- **delay**: one flocke sub-step (0.5 ms), after which a spike acts in flocke;
- **inputs**: one ``StepCurrentSource`` per neuron with the external current flocke recorded at
  each 5 ms control step (`flocke.analysis.network_snapshot`; pA in flocke's units, nA in PyNN's);
- the synaptic current standing at the exported step is not carried over (a delta synapse holds
  none); it fades within ~τ_syn in flocke.
"""

from __future__ import annotations

import importlib.util
import json
import os
import sys
from pathlib import Path

import numpy as np

from flocke import __version__
from flocke.analysis.network_snapshot import NetworkSnapshot, rates_hz

SCRIPT = '''"""A PyNN model of a flocke spiking network (written by `flocke export --pynn`).

{what}

Neurons: PyNN's Izhikevich (Izhikevich 2003, the form flocke integrates), flocke's a, b, c, d,
each neuron's v and u at the step. Synapses: voltage jumps (PyNN's Izhikevich on NEST); each
weight is the charge of flocke's exponentially decaying synaptic current, gain * w * tau_syn (mV),
after one flocke sub-step of delay. Inputs: a StepCurrentSource per neuron with the current flocke
recorded at each control step. The arrays are in {data_name} beside this file.

    python {script_name} [--simulator nest] [--timestep 0.1]   # prints the population rates (Hz) as JSON
"""

import argparse
import importlib
import json
from pathlib import Path

import numpy as np

DATA = Path(__file__).with_name("{data_name}")


def load(path=DATA):
    """The network's arrays (populations, projections, initial state, input currents)."""
    with np.load(path, allow_pickle=False) as f:
        return {{k: f[k] for k in f.files}}


def build(sim, data):
    """Creates the populations, projections and current sources in PyNN simulator module ``sim``."""
    pops = {{}}
    for name, start, stop, kind in zip(data["pop_name"], data["pop_start"], data["pop_stop"], data["pop_kind"]):
        a, b, c, d = (float(x) for x in data["kind_params"][int(kind == "I")])
        p = sim.Population(int(stop - start), sim.Izhikevich(a=a, b=b, c=c, d=d, i_offset=0.0), label=str(name))
        p.initialize(v=data["v"][start:stop], u=data["u"][start:stop])
        pops[str(name)] = p
    kind_of = dict(zip(data["pop_name"], data["pop_kind"]))
    for k, (pre, post) in enumerate(zip(data["proj_pre"], data["proj_post"])):
        conn = np.column_stack([data[f"proj{{k}}_pre"], data[f"proj{{k}}_post"], data[f"proj{{k}}_weight"],
                                np.full(data[f"proj{{k}}_pre"].size, float(data["delay_ms"]))])
        if not conn.size:
            continue
        receptor = "excitatory" if kind_of[pre] == "E" else "inhibitory"
        sim.Projection(pops[str(pre)], pops[str(post)], sim.FromListConnector(conn, column_names=["weight", "delay"]),
                       sim.StaticSynapse(), receptor_type=receptor)
    dt = float(data["dt_ms"])
    times = np.arange(data["inputs_na"].shape[0]) * dt + float(data["input_shift_ms"])
    for name, start, stop in zip(data["pop_name"], data["pop_start"], data["pop_stop"]):
        for i in range(int(stop - start)):
            source = sim.StepCurrentSource(times=times, amplitudes=data["inputs_na"][:, start + i])
            source.inject_into(pops[str(name)][i : i + 1])
    return pops


def run(simulator="nest", timestep=0.1, data=None):
    """Simulates the recorded input's duration; returns each population's rate (Hz) and the spike counts."""
    sim = importlib.import_module(f"pyNN.{{simulator}}")
    data = load() if data is None else data
    sim.setup(timestep=timestep, min_delay=min(timestep, float(data["delay_ms"])))
    pops = build(sim, data)
    for p in pops.values():
        p.record("spikes")
    duration = data["inputs_na"].shape[0] * float(data["dt_ms"])
    sim.run(duration)
    counts = {{}}
    for name, p in pops.items():
        c = p.get_spike_counts()
        counts[name] = np.array([c.get(cell, 0) for cell in p.all_cells])
    sim.end()
    rates = {{name: float(c.sum()) / (c.size * duration / 1000.0) for name, c in counts.items()}}
    return rates, counts


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description="Simulate the flocke network with PyNN; print population rates (Hz).")
    ap.add_argument("--simulator", default="nest", help="PyNN backend module (default nest)")
    ap.add_argument("--timestep", type=float, default=0.1, help="integration step in ms (default 0.1)")
    args = ap.parse_args()
    print(json.dumps(run(args.simulator, args.timestep)[0], indent=2))
'''


def charge_weight(snap: NetworkSnapshot, current: np.ndarray) -> np.ndarray:
    """The voltage jump (mV) carrying the charge of flocke's exponential current jump ``current``: current · τ_syn."""
    return current * snap.tau_syn


def arrays(snap: NetworkSnapshot) -> dict[str, np.ndarray]:
    """What the script loads (F.npz)."""
    out: dict[str, np.ndarray] = {
        "pop_name": np.array([p["name"] for p in snap.populations]),
        "pop_start": np.array([p["start"] for p in snap.populations], dtype=np.int64),
        "pop_stop": np.array([p["stop"] for p in snap.populations], dtype=np.int64),
        "pop_kind": np.array([p["kind"] for p in snap.populations]),
        "kind_params": np.array([snap.kinds["E"], snap.kinds["I"]], dtype=np.float64),
        "v": snap.v.astype(np.float64),
        "u": snap.u.astype(np.float64),
        "proj_name": np.array([p.name for p in snap.projections]),
        "proj_pre": np.array([p.pre for p in snap.projections]),
        "proj_post": np.array([p.post for p in snap.projections]),
        "delay_ms": np.float64(snap.h_ms),
        "dt_ms": np.float64(snap.dt_ms),
        "tau_syn_ms": np.float64(snap.tau_syn),
        "input_shift_ms": np.float64(0.0),
        "inputs_na": snap.inputs / 1000.0,
        "step": np.int64(snap.step),
        "flocke_rates_hz": np.array(
            [rates_hz(snap.replayed, snap.populations, snap.dt_ms)[p["name"]] for p in snap.populations]
        ),
    }
    for k, p in enumerate(snap.projections):
        out[f"proj{k}_pre"] = p.pre_idx.astype(np.int32)
        out[f"proj{k}_post"] = p.post_idx.astype(np.int32)
        out[f"proj{k}_weight"] = charge_weight(snap, p.current)
    return out


def write(snap: NetworkSnapshot, path: str | Path) -> tuple[Path, Path]:
    """Writes the PyNN script ``path`` (.py) and its arrays beside it (.npz); returns both paths."""
    path = Path(path)
    data = path.with_suffix(".npz")
    what = (
        f"The network of run {snap.run} ({snap.body}, configuration {snap.config}, seed {snap.seed}) at step "
        f"{snap.step}: {snap.n} neurons, {snap.n_synapses} synapses, the inputs of the {snap.inputs.shape[0]} "
        f"control steps of {snap.dt_ms:g} ms after it; flocke {__version__}."
    )
    text = SCRIPT.format(what=what, data_name=data.name, script_name=path.name)
    tmp_data, tmp_script = data.with_name(f".{data.name}.partial"), path.with_name(f".{path.name}.partial")
    try:
        with open(tmp_data, "wb") as f:
            np.savez_compressed(f, **arrays(snap))
        tmp_script.write_text(text)
        os.replace(tmp_data, data)
        os.replace(tmp_script, path)
    except BaseException:
        tmp_data.unlink(missing_ok=True)
        tmp_script.unlink(missing_ok=True)
        raise
    return path, data


def load_script(path: str | Path):
    """The written script as a module (its ``run``, ``build`` and ``load``)."""
    path = Path(path)
    spec = importlib.util.spec_from_file_location(f"flocke_pynn_{abs(hash(str(path)))}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def run_nest(script: str | Path, timestep: float = 0.1) -> dict[str, float]:
    """Runs the written script's model on NEST through PyNN in a fresh process; the population rates (Hz)."""
    import subprocess

    res = subprocess.run(
        [sys.executable, str(script), "--simulator", "nest", "--timestep", str(timestep)],
        capture_output=True,
        text=True,
        env={**os.environ, "PYNEST_QUIET": "1", "OMP_NUM_THREADS": "1"},
        check=False,
    )
    if res.returncode != 0:
        lines = [ln for ln in (res.stderr or res.stdout).strip().splitlines() if ln.strip()]
        raise RuntimeError(f"the PyNN script failed on NEST: {lines[-1] if lines else res.returncode}")
    return json.loads(res.stdout[res.stdout.index("{") :])


def euler_reference(snap: NetworkSnapshot, synapse: str, h: float = 0.1) -> np.ndarray:
    """The network on the recorded currents in plain forward Euler at step ``h`` (ms): spike counts per control step.

    ``synapse="exp"``: flocke's synapse (the current jumps by gain·w and decays with τ_syn);
    ``"delta"``: PyNN's Izhikevich on NEST (v jumps by gain·w·τ_syn mV at once). Both deliver a
    spike one flocke sub-step after it, with NEST's order within a step (v and u from the old
    values, the jumps added, then the threshold); the difference of the two is what the
    synapse model alone changes.
    """
    if synapse not in ("exp", "delta"):
        raise ValueError(f"synapse must be 'exp' or 'delta', got {synapse!r}")
    n, steps = snap.n, snap.inputs.shape[0]
    kinds = snap.kind_of()
    a, b, c, d = (np.where(kinds == "E", snap.kinds["E"][i], snap.kinds["I"][i]) for i in range(4))
    start = {p["name"]: p["start"] for p in snap.populations}
    pre = np.concatenate([p.pre_idx.astype(np.int64) + start[p.pre] for p in snap.projections])
    post = np.concatenate([p.post_idx.astype(np.int64) + start[p.post] for p in snap.projections])
    jump = np.concatenate([p.current for p in snap.projections])
    if synapse == "delta":
        jump = jump * snap.tau_syn
    order = np.argsort(pre, kind="stable")
    post, jump = post[order], jump[order]
    ptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(pre, minlength=n), out=ptr[1:])
    sub = round(snap.dt_ms / h)
    lag = max(1, round(snap.h_ms / h))
    ring = np.zeros((lag + 1, n))
    decay = np.exp(-h / snap.tau_syn)
    v, u = snap.v.astype(np.float64).copy(), snap.u.astype(np.float64).copy()
    isyn = snap.i_syn.astype(np.float64).copy() if synapse == "exp" else np.zeros(n)
    counts = np.zeros((steps, n), dtype=np.int16)
    t = 0
    for k in range(steps):
        ext = snap.inputs[k]
        for _ in range(sub):
            arriving = ring[t % (lag + 1)]
            dv = 0.04 * v * v + 5.0 * v + 140.0 - u + ext
            du = a * (b * v - u)
            if synapse == "exp":
                v = v + h * (dv + isyn)
                isyn = isyn * decay + arriving
            else:
                v = v + h * dv + arriving
            u = u + h * du
            ring[t % (lag + 1)] = 0.0
            fired = np.flatnonzero(v >= 30.0)
            if fired.size:
                v[fired] = c[fired]
                u[fired] += d[fired]
                counts[k, fired] += 1
                idx = np.concatenate([np.arange(ptr[i], ptr[i + 1]) for i in fired])
                np.add.at(ring[(t + lag) % (lag + 1)], post[idx], jump[idx])
            t += 1
    return counts
