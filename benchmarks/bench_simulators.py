"""The same spiking network in flocke's kernel, in NEST and in Brian2: wall time and spike agreement.

One B run (Go2, flat) is recorded for ``--bio-seconds`` of biological time after a warm-up:
per 5 ms control step the input current of every neuron (the brain's drive plus its
background noise, so the replay needs no generator) and the reward R(t) handed to R-STDP,
with the weights and the membrane state at the start of the window. That network —
populations, projections, weights, neuron parameters — is then replayed from that state on
the recorded current, one core each:

* **flocke** — `SpikingNetwork.step` + `apply_reward`, its default scheme (0.5 ms Euler,
  refined near threshold) and plain 0.5 ms Euler (``flocke-euler``, the scheme of the other two);
* **NEST** — ``izhikevich`` neurons (0.5 ms, standard Euler), ``static_synapse`` and, for the
  plastic projections, ``stdp_dopamine_synapse`` with a volume transmitter; driven in closed
  loop (``I_e`` set before every 5 ms ``nest.Run``, as a body loop needs; plasticity off only,
  since setting the currents costs the same per step either way) and open loop (all current as
  ``step_current_generator`` s, one ``Simulate``);
* **Brian2** — the same equations as flocke's (exponential current synapses, Euler at 0.5 ms),
  the input as a ``TimedArray``; ``cpp_standalone`` where a compiler is present (the build
  and compile time is reported apart), else runtime code generation.

The simulators do not share one synapse model: NEST's ``izhikevich`` takes delta synapses
(a spike moves V at once), so each weight is given the charge of flocke's exponential current,
J = g·w·h/(exp(h/τ_syn) − 1). R-STDP maps onto NEST's dopamine rule with the same A±, τ±
and eligibility time constant; the TD signal R(t) becomes dopamine spikes, one burst per
control step of ``DOPA_BASE + round(DOPA_QUANTUM·R)`` spikes against a baseline ``b`` of
``DOPA_BASE`` per step, so ∫(n − b)dt over a step is ``DOPA_QUANTUM·R``. Brian2's R-STDP
applies η·R·e once per control step to every plastic synapse (a dense pass; flocke's kernel
defers it, `flocke.neural.kernels`).

Reported per simulator, plasticity off and on: wall time of the simulation proper (set-up
apart), its real-time factor, 5 ms steps per second, spikes per neuron, and its agreement
with flocke's run of the same scheme (total-count ratio, Pearson r of the per-neuron counts,
share of neurons within max(2 spikes, 10 %)).

    python benchmarks/bench_simulators.py [--bio-seconds 10] [--warmup 10000] [--seed 42]
        [--simulators flocke,nest,brian2] [--brian2-device auto|cpp_standalone|cython|numpy]
        [--set key=value ...]
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core each, set before numpy/numba load

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from dataclasses import dataclass, replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

DOPA_BASE = 1000  # dopamine spikes per control step at R = 0
DOPA_QUANTUM = 100  # dopamine spikes per unit of R(t)


@dataclass
class Trace:
    """A recorded stretch of a B run's network: wiring, start state, input and reward per step."""

    wiring: object  # flocke.neural.wiring.Wiring with the weights at the window's start
    snn: object  # SNNConfig of the run
    rstdp: object  # RSTDPConfig of the run
    v0: np.ndarray
    u0: np.ndarray
    current: np.ndarray  # (steps, n): drive + background noise of every control step
    reward: np.ndarray  # (steps,): R(t)·η-scale handed to apply_reward after each step
    dt_ms: float

    @property
    def steps(self) -> int:
        """Control steps in the window."""
        return self.current.shape[0]

    @property
    def n(self) -> int:
        """Neurons."""
        return self.current.shape[1]


def record_trace(seed: int, warmup: int, steps: int, overrides: dict) -> Trace:
    """Runs configuration B for ``warmup`` ticks, then records ``steps`` network steps."""
    from flocke import flog
    from flocke.configure import resolve
    from flocke.neural.wiring import Wiring
    from flocke.train import Run

    cfg = resolve("B", None, **{"seed": seed, "steps": 10**9, **overrides})
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(cfg, Path(tmp))
        log = flog.FlogWriter(Path(tmp) / "log.flog", {"bench": True})
        run.advance(warmup, log)
        net = run.brain.neural.net
        sp, ss = net.synapses(True), net.synapses(False)
        plastic_proj = np.zeros(len(net.projection_names), dtype=bool)
        plastic_proj[np.unique(sp["proj"])] = True
        wiring = Wiring(
            list(net.populations.values()),
            list(net.projection_names),
            net.gain.copy(),
            net.w_lo.copy(),
            net.w_hi.copy(),
            plastic_proj,
            np.concatenate([sp["pre"], ss["pre"]]).astype(np.int64),
            np.concatenate([sp["post"], ss["post"]]).astype(np.int64),
            np.concatenate([net.plastic_weights(), net.static_weights()]).astype(np.float64),
            np.concatenate([sp["proj"], ss["proj"]]),
        )
        v0, u0, dt_ms = net.v.copy(), net.u.copy(), net.dt_ms
        currents: list[np.ndarray] = []
        rewards: list[float] = []
        step, apply_reward = net.step, net.apply_reward

        def recording_step(drive):
            counts = step(drive)
            currents.append(drive + net.noise_std * net._noise_buf)
            rewards.append(0.0)
            return counts

        def recording_reward(r):
            if rewards:
                rewards[-1] += r
            apply_reward(r)

        net.step, net.apply_reward = recording_step, recording_reward
        tick = warmup
        while len(currents) < steps:
            tick += 1
            run.advance(tick, log)
        log.close()
    return Trace(
        wiring,
        cfg.brain.snn,
        cfg.brain.rstdp,
        v0,
        u0,
        np.asarray(currents[:steps]),
        np.asarray(rewards[:steps]),
        dt_ms,
    )


def flocke_euler(snn):
    """The SNN settings with refinement off: plain Euler at the coarse sub-step."""
    return replace(snn, refine_steps=1, v_refine=math.inf, dv_refine=math.inf)


# ----------------------------------------------------------------------------- flocke
def run_flocke(trace: Trace, plastic: bool, euler: bool) -> dict:
    """Replays the trace on flocke's kernel (noise off: it is in the recorded current)."""
    from flocke.neural.network import SpikingNetwork

    snn = replace(trace.snn, noise_exc=0.0, noise_inh=0.0)
    if euler:
        snn = flocke_euler(snn)
    rstdp = replace(trace.rstdp, enabled=plastic)

    def fresh() -> SpikingNetwork:
        net = SpikingNetwork(snn, rstdp, trace.wiring, np.random.default_rng(0), dt_ms=trace.dt_ms)
        net.v[:], net.u[:] = trace.v0, trace.u0
        return net

    t_setup = time.perf_counter()
    warm = fresh()  # compiles the kernels (JIT) outside the timing
    warm.step(trace.current[0])
    warm.apply_reward(0.0)
    net = fresh()
    setup = time.perf_counter() - t_setup
    counts = np.zeros(trace.n, dtype=np.int64)
    t0 = time.perf_counter()
    for k in range(trace.steps):
        counts += net.step(trace.current[k])
        net.apply_reward(trace.reward[k])
    wall = time.perf_counter() - t0
    return {"wall_s": wall, "counts": counts, "setup_s": setup}


# ------------------------------------------------------------------------------- NEST
def _charge_factor(snn, h: float) -> float:
    """Total charge into dv of one unit of flocke's exponential current: h / (exp(h/τ) − 1)."""
    return h / math.expm1(h / snn.tau_syn)


def run_nest(trace: Trace, plastic: bool, closed_loop: bool) -> dict:
    """Replays the trace in NEST, one thread, 0.5 ms resolution."""
    import nest

    nest.set_verbosity("M_ERROR")
    nest.ResetKernel()
    snn, pl, W = trace.snn, trace.rstdp, trace.wiring
    h = trace.dt_ms / snn.substeps
    nest.SetKernelStatus({"resolution": h, "local_num_threads": 1, "print_time": False, "rng_seed": 1})
    t_setup = time.perf_counter()
    exc = np.zeros(trace.n, dtype=bool)
    for p in W.populations:
        exc[p.start : p.stop] = p.kind == "E"
    neurons = nest.Create(
        "izhikevich",
        trace.n,
        params={
            "a": np.where(exc, snn.rs_a, snn.fs_a).tolist(),
            "b": np.where(exc, snn.rs_b, snn.fs_b).tolist(),
            "c": np.where(exc, snn.rs_c, snn.fs_c).tolist(),
            "d": np.where(exc, snn.rs_d, snn.fs_d).tolist(),
            "V_m": trace.v0.tolist(),
            "U_m": trace.u0.tolist(),
            "V_th": 30.0,
            "consistent_integration": True,
            "tau_minus": pl.tau_minus,
        },
    )
    ids = np.asarray(neurons.tolist())
    charge = _charge_factor(snn, h)
    J = W.gain[W.proj] * W.w * charge
    syn_plastic = W.plastic[W.proj] & plastic
    static = ~syn_plastic
    nest.Connect(
        ids[W.pre[static]],
        ids[W.post[static]],
        conn_spec="one_to_one",
        syn_spec={"synapse_model": "static_synapse", "weight": J[static], "delay": np.full(static.sum(), h)},
    )
    if plastic:
        # dopamine reaches the plastic synapses once per control step, when R(t) changes
        vt = nest.Create("volume_transmitter", params={"deliver_interval": snn.substeps})
        dopa_times = trace.dt_ms * np.arange(1, trace.steps + 1) - trace.dt_ms / 2
        dopa = np.maximum(0, DOPA_BASE + np.round(DOPA_QUANTUM * trace.reward)).astype(int)
        gen = nest.Create("spike_generator", params={"spike_times": dopa_times, "spike_multiplicities": dopa})
        parrot = nest.Create("parrot_neuron")
        nest.Connect(gen, parrot)
        nest.Connect(parrot, vt)
        for k in np.flatnonzero(W.plastic):
            name = f"rstdp_{k}"
            scale = W.gain[k] * charge  # NEST weight per unit flocke weight
            nest.CopyModel(
                "stdp_dopamine_synapse",
                name,
                {
                    "volume_transmitter": vt,
                    "A_plus": pl.a_plus * pl.eta * scale / DOPA_QUANTUM,
                    "A_minus": pl.a_minus * pl.eta * scale / DOPA_QUANTUM,
                    "tau_plus": pl.tau_plus,
                    "tau_c": pl.tau_e,
                    "tau_n": trace.dt_ms,
                    "b": DOPA_BASE / trace.dt_ms,
                    "Wmin": W.w_lo[k] * scale,
                    "Wmax": W.w_hi[k] * scale,
                },
            )
            sel = syn_plastic & (W.proj == k)
            nest.Connect(
                ids[W.pre[sel]],
                ids[W.post[sel]],
                conn_spec="one_to_one",
                syn_spec={"synapse_model": name, "weight": J[sel], "delay": np.full(sel.sum(), h)},
            )
    rec = nest.Create("spike_recorder")
    nest.Connect(neurons, rec)
    if not closed_loop:
        # the current a neuron feels during control step k, through the generator's one-step delay
        times = trace.dt_ms * np.arange(trace.steps) - h
        times[0] = h
        gens = nest.Create(
            "step_current_generator",
            trace.n,
            params=[{"amplitude_times": times.tolist(), "amplitude_values": trace.current[:, i].tolist()}
                    for i in range(trace.n)],
        )  # fmt: skip
        nest.Connect(gens, neurons, "one_to_one", syn_spec={"delay": h})
    setup = time.perf_counter() - t_setup
    t0 = time.perf_counter()
    if closed_loop:
        nest.Prepare()
        for k in range(trace.steps):
            neurons.I_e = trace.current[k]
            nest.Run(trace.dt_ms)
        nest.Cleanup()
    else:
        nest.Simulate(trace.steps * trace.dt_ms)
    wall = time.perf_counter() - t0
    senders = np.asarray(rec.get("events")["senders"])
    counts = np.bincount(senders - ids[0], minlength=trace.n)[: trace.n]
    return {"wall_s": wall, "counts": counts, "setup_s": setup}


# ----------------------------------------------------------------------------- Brian2
def run_brian2(trace: Trace, plastic: bool, device: str, delta: bool = False) -> dict:
    """Replays the trace in Brian2 with flocke's equations (plain Euler, 0.5 ms).

    ``delta``: NEST's synapse model instead (a spike moves v_post by the charge J at once;
    static synapses only), to tell the synapse model from the simulator in NEST's agreement.
    """
    import brian2 as b2

    snn, pl, W = trace.snn, trace.rstdp, trace.wiring
    h = trace.dt_ms / snn.substeps
    workdir = None
    if device == "cpp_standalone":
        workdir = tempfile.mkdtemp(prefix="flocke-brian2-")
        b2.set_device("cpp_standalone", directory=workdir, build_on_run=False)
        b2.prefs.devices.cpp_standalone.openmp_threads = 0
    else:
        b2.prefs.codegen.target = device
    b2.start_scope()
    b2.defaultclock.dt = h * b2.ms
    t_setup = time.perf_counter()
    exc = np.zeros(trace.n, dtype=bool)
    for p in W.populations:
        exc[p.start : p.stop] = p.kind == "E"
    drive = b2.TimedArray(trace.current, dt=trace.dt_ms * b2.ms)  # noqa: F841 (used by name in eqs)
    reward = b2.TimedArray(trace.reward, dt=trace.dt_ms * b2.ms)  # noqa: F841
    eqs = """
    dv/dt = (0.04*v*v + 5*v + 140 - u + drive(t, i) + I_syn)/ms : 1
    du/dt = a*(b*v - u)/ms : 1
    I_syn : 1
    a : 1 (constant)
    b : 1 (constant)
    c : 1 (constant)
    d : 1 (constant)
    """
    g = b2.NeuronGroup(trace.n, eqs, threshold="v >= 30", reset="v = c; u += d", method="euler")
    g.a = np.where(exc, snn.rs_a, snn.fs_a)
    g.b = np.where(exc, snn.rs_b, snn.fs_b)
    g.c = np.where(exc, snn.rs_c, snn.fs_c)
    g.d = np.where(exc, snn.rs_d, snn.fs_d)
    g.v, g.u, g.I_syn = trace.v0, trace.u0, 0.0
    g.run_regularly(f"I_syn = I_syn * {math.exp(-h / snn.tau_syn)!r}", when="start")
    syn_plastic = W.plastic[W.proj] & plastic
    groups = []
    static = ~syn_plastic
    if delta:
        s = b2.Synapses(g, g, "J : 1 (constant)", on_pre="v_post += J", delay=h * b2.ms)
        s.connect(i=W.pre[static], j=W.post[static])
        s.J = W.gain[W.proj[static]] * W.w[static] * _charge_factor(snn, h)
    else:
        s = b2.Synapses(g, g, "current : 1 (constant)", on_pre="I_syn_post += current")
        s.connect(i=W.pre[static], j=W.post[static])
        s.current = W.gain[W.proj[static]] * W.w[static]
    groups.append(s)
    if plastic:
        model = """
        w : 1
        elig : 1
        g_syn : 1 (constant)
        w_lo : 1 (constant)
        w_hi : 1 (constant)
        dapre/dt = -apre / tau_plus : 1 (event-driven)
        dapost/dt = -apost / tau_minus : 1 (event-driven)
        """
        p = b2.Synapses(
            g,
            g,
            model,
            on_pre="I_syn_post += g_syn*w; elig -= a_minus*apost; apre += 1",
            on_post="elig += a_plus*apre; apost += 1",
            namespace={
                "tau_plus": pl.tau_plus * b2.ms,
                "tau_minus": pl.tau_minus * b2.ms,
                "a_plus": pl.a_plus,
                "a_minus": pl.a_minus,
            },
        )
        p.connect(i=W.pre[syn_plastic], j=W.post[syn_plastic])
        p.w = W.w[syn_plastic]
        p.g_syn = W.gain[W.proj[syn_plastic]]
        p.w_lo, p.w_hi = W.w_lo[W.proj[syn_plastic]], W.w_hi[W.proj[syn_plastic]]
        # Eq. 2 once per control step: Δw = η·R·e, then the eligibility decays over the step
        p.run_regularly(
            f"w = clip(w + {pl.eta!r}*reward(t)*elig, w_lo, w_hi); elig = elig*{math.exp(-trace.dt_ms / pl.tau_e)!r}",
            dt=trace.dt_ms * b2.ms,
            when="end",
        )
        groups.append(p)
    mon = b2.SpikeMonitor(g)
    net = b2.Network(g, mon, *groups)
    setup = time.perf_counter() - t_setup
    try:
        if device == "cpp_standalone":
            net.run(trace.steps * trace.dt_ms * b2.ms)
            t_build = time.perf_counter()
            b2.device.build(directory=workdir, compile=True, run=False, debug=False)
            build = time.perf_counter() - t_build
            t0 = time.perf_counter()
            b2.device.run(directory=workdir, with_output=False)
            wall = time.perf_counter() - t0
            wall_internal = float(b2.device._last_run_time)
            counts = np.bincount(np.asarray(mon.i[:]), minlength=trace.n)
            return {"wall_s": wall_internal, "wall_s_process": wall, "counts": counts,
                    "setup_s": setup, "build_s": build}  # fmt: skip
        t0 = time.perf_counter()
        net.run(trace.steps * trace.dt_ms * b2.ms)
        wall = time.perf_counter() - t0
        counts = np.bincount(np.asarray(mon.i[:]), minlength=trace.n)
        return {"wall_s": wall, "counts": counts, "setup_s": setup}
    finally:
        if device == "cpp_standalone":
            b2.device.reinit()
            b2.device.activate()
            b2.set_device("runtime")
            shutil.rmtree(workdir, ignore_errors=True)


def brian2_device(choice: str) -> str:
    """cpp_standalone where a C++ compiler is on PATH (or as asked), else runtime code generation."""
    if choice != "auto":
        return choice
    if shutil.which("g++") or shutil.which("c++"):
        return "cpp_standalone"
    try:
        import Cython  # noqa: F401
    except ImportError:
        return "numpy"
    return "cython"


# ---------------------------------------------------------------------- whole loops
def loop_steps_per_s(config: str, steps: int, seed: int) -> float:
    """Steps/s of one ``flocke run`` (its summary's figure) in a fresh one-thread process."""
    from flocke.rundir import SUMMARY_FILE

    env = {**os.environ, "OMP_NUM_THREADS": "1", "NUMBA_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        cmd = [sys.executable, "-m", "flocke", "run", "--config", config, "--steps", str(steps),
               "--seed", str(seed), "--out", str(out)]  # fmt: skip
        subprocess.run(cmd, env=env, check=True, capture_output=True, text=True)
        return float(json.loads((out / SUMMARY_FILE).read_text())["steps_per_s"])


def loops(steps: int, seed: int, repeats: int = 2) -> dict:
    """Configuration B's whole tick against a Stable-Baselines3 PPO step, alternated, best of each."""
    best = {"B": 0.0, "ppo": 0.0}
    for _ in range(repeats):
        for config in best:
            best[config] = max(best[config], loop_steps_per_s(config, steps, seed))
    return {
        "command": f"flocke run --config B|ppo --steps {steps} --seed {seed} (alternated, best of {repeats})",
        "B_steps_per_s": best["B"],
        "ppo_steps_per_s": best["ppo"],
        "B_over_ppo": round(best["B"] / best["ppo"], 3),
        "B_us_per_step": round(1e6 / best["B"], 1),
        "ppo_us_per_step": round(1e6 / best["ppo"], 1),
    }


# ------------------------------------------------------------------------- comparison
def agreement(counts: np.ndarray, reference: np.ndarray) -> dict:
    """How closely per-neuron spike counts match a reference run of the same window."""
    ref_total = max(1, int(reference.sum()))
    both = (counts.std() > 0) and (reference.std() > 0)
    r = float(np.corrcoef(counts, reference)[0, 1]) if both else float("nan")
    tol = np.maximum(2, 0.1 * reference)
    return {
        "total_ratio": float(counts.sum() / ref_total),
        "pearson_r": r,
        "share_within_tolerance": float(np.mean(np.abs(counts - reference) <= tol)),
    }


def summarise(result: dict, trace: Trace, reference: np.ndarray | None) -> dict:
    """Timing and spike statistics of one simulator run (the counts themselves dropped)."""
    bio_s = trace.steps * trace.dt_ms / 1000.0
    counts = result.pop("counts")
    out = {k: round(v, 4) if isinstance(v, float) else v for k, v in result.items()}
    out["realtime_factor"] = round(bio_s / result["wall_s"], 3)
    out["steps_per_s"] = round(trace.steps / result["wall_s"], 1)
    out["spikes_per_neuron"] = round(float(counts.mean()), 3)
    out["rate_hz"] = round(float(counts.mean()) / bio_s, 3)
    if reference is not None:
        out["agreement_with_flocke_euler"] = {k: round(v, 4) for k, v in agreement(counts, reference).items()}
    return out, counts


def main(argv: list[str] | None = None) -> int:
    """Records the trace, replays it in each simulator, prints JSON."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bio-seconds", type=float, default=10.0, help="biological time replayed (s)")
    ap.add_argument("--warmup", type=int, default=10_000, help="B ticks before the window")
    ap.add_argument("--seed", type=int, default=42)
    ap.add_argument("--simulators", default="flocke,nest,brian2")
    ap.add_argument("--brian2-device", default="auto", choices=("auto", "cpp_standalone", "cython", "numpy"))
    ap.add_argument("--plasticity", default="off,on", help="off, on or off,on")
    ap.add_argument("--loops", type=int, default=0, metavar="STEPS",
                    help="also time B's whole tick against SB3 PPO over STEPS steps (0: skip)")  # fmt: skip
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="override of the recorded B run")
    args = ap.parse_args(argv)
    sims = [s for s in args.simulators.split(",") if s]
    unknown = set(sims) - {"flocke", "nest", "brian2"}
    if unknown:
        print(f"unknown simulator(s): {', '.join(sorted(unknown))} (known: flocke, nest, brian2)", file=sys.stderr)
        return 2
    modes = [m for m in args.plasticity.split(",") if m]
    if not modes or set(modes) - {"off", "on"}:
        print(f"--plasticity must be off, on or off,on, got {args.plasticity!r}", file=sys.stderr)
        return 2
    if args.bio_seconds <= 0:
        print(f"--bio-seconds must be > 0, got {args.bio_seconds}", file=sys.stderr)
        return 2
    steps = max(1, round(args.bio_seconds * 1000.0 / 5.0))
    t0 = time.perf_counter()
    from flocke.cli._common import parse_sets
    from flocke.config import ConfigError

    try:
        trace = record_trace(args.seed, args.warmup, steps, parse_sets(args.set))
    except (ValueError, ConfigError) as exc:
        print(f"bench_simulators: {exc}", file=sys.stderr)
        return 2
    from flocke.experiments.runner import machine

    out = {
        "machine": machine(),
        "network": {
            "neurons": trace.n,
            "synapses": int(trace.wiring.pre.size),
            "plastic_synapses": int(trace.wiring.plastic[trace.wiring.proj].sum()),
            "bio_seconds": trace.steps * trace.dt_ms / 1000.0,
            "control_step_ms": trace.dt_ms,
            "substep_ms": trace.dt_ms / trace.snn.substeps,
            "recorded_from": f"configuration B, seed {args.seed}, ticks {args.warmup}..{args.warmup + steps}",
            "record_s": round(time.perf_counter() - t0, 2),
        },
        "results": {},
    }
    device = brian2_device(args.brian2_device)
    versions = {}
    for mode in modes:
        plastic = mode == "on"
        res: dict = {}
        ref_raw = run_flocke(trace, plastic, euler=True)
        res["flocke-euler"], reference = summarise(ref_raw, trace, None)
        if "flocke" in sims:
            res["flocke"], _ = summarise(run_flocke(trace, plastic, euler=False), trace, reference)
        if "nest" in sims:
            import nest

            versions["nest"] = nest.__version__
            nest_counts = {}
            # closed loop only without plasticity: setting I_e costs the same per step either way
            loops_nest = (
                (("nest-closed-loop", True), ("nest-open-loop", False)) if not plastic else (("nest-open-loop", False),)
            )
            for key, closed in loops_nest:
                res[key], nest_counts[key] = summarise(run_nest(trace, plastic, closed_loop=closed), trace, reference)
        if "brian2" in sims:
            import brian2

            versions["brian2"] = f"{brian2.__version__} ({device})"
            res[f"brian2-{device}"], _ = summarise(run_brian2(trace, plastic, device), trace, reference)
            if not plastic and "nest" in sims:
                res[f"brian2-{device}-delta"], delta_counts = summarise(
                    run_brian2(trace, False, device, delta=True), trace, reference
                )
                for key in ("nest-closed-loop", "nest-open-loop"):
                    res[key]["agreement_with_brian2_delta"] = {
                        k: round(v, 4) for k, v in agreement(nest_counts[key], delta_counts).items()
                    }
        out["results"][f"plasticity_{mode}"] = res
    out["versions"] = versions
    if args.loops:
        out["loops"] = loops(args.loops, args.seed)
    print(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
