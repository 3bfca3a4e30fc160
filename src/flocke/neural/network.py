"""The spiking network at run time: the compiled synapses, stepping, R-STDP state, recording.

`SpikingNetwork` compiles a `flocke.neural.wiring.Wiring` (its populations and drawn
synapses) into sparse run-time arrays and steps them with the kernels of
`flocke.neural.kernels`: Izhikevich neurons, event-driven R-STDP whose reward is applied
lazily through the running sum C(t), spike recording windows and exact state for resuming.
"""

from __future__ import annotations

import math

import numpy as np

from flocke.config import RSTDPConfig, SNNConfig
from flocke.neural import kernels
from flocke.neural.noise import fill_standard_normal, normal_table, seeded_state
from flocke.neural.wiring import PROJECTIONS, Wiring, draw_wiring

# `SpikingNetwork.state_dict`'s weight arrays: fresh copies that `load_state_dict` copies into
# place, so one snapshot of them can be restored any number of times without copying it again
IN_PLACE_STATE = ("p_csr", "p_csc", "w_static")


def index_dtype(n: int) -> type:
    """The integer type of synapse targets and sources in the hot loops for ``n`` neurons: 16 bits
    where they fit (the synapse walks are bound by memory traffic, and 2 bytes less per synapse is
    about a fifth of it), else 32."""
    return np.uint16 if n <= np.iinfo(np.uint16).max + 1 else np.int32


def _segments(ptr: np.ndarray, proj: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each CSR row cut into runs of one projection: (row → segment pointers, segment starts with
    the end appended, segment projections). Rows are sorted by target and every projection targets
    one population, so a row holds each projection in one run and the synapses keep their order."""
    rows = np.repeat(np.arange(ptr.size - 1), np.diff(ptr))
    first = np.ones(proj.size, dtype=bool)
    first[1:] = (proj[1:] != proj[:-1]) | (rows[1:] != rows[:-1])
    start = np.flatnonzero(first)
    seg_ptr = np.zeros(ptr.size, dtype=np.int64)
    np.cumsum(np.bincount(rows[start], minlength=ptr.size - 1), out=seg_ptr[1:])
    return seg_ptr, np.append(start, proj.size).astype(np.int64), proj[start].astype(np.int64)


class SpikingNetwork:
    """Izhikevich network with sparse synapses and event-driven R-STDP (see `kernels`)."""

    _STATE_ARRAYS = ("v", "u", "i_syn", "x_pre", "y_post", "c_row", "c_col", "noise_state")

    def __init__(
        self, cfg: SNNConfig, plasticity: RSTDPConfig, wiring: Wiring, rng: np.random.Generator, dt_ms: float = 5.0
    ):
        """Compiles a wiring into run-time arrays.

        Args:
            cfg: network settings (neuron parameters, integration, noise).
            plasticity: R-STDP settings (``enabled=False`` freezes every weight).
            wiring: populations and synapses (`draw_wiring`).
            rng: the network's generator (background noise).
            dt_ms: control step (ms).
        """
        self.cfg, self.plasticity, self.rng = cfg, plasticity, rng
        self.populations = {p.name: p for p in wiring.populations}
        self.n = max(p.stop for p in wiring.populations)
        self.dt_ms = dt_ms
        self.h = dt_ms / cfg.substeps
        exc = np.zeros(self.n, dtype=bool)
        for p in wiring.populations:
            exc[p.slice] = p.kind == "E"
        self.excitatory = exc
        self.a = np.where(exc, cfg.rs_a, cfg.fs_a)
        self.b = np.where(exc, cfg.rs_b, cfg.fs_b)
        self.c = np.where(exc, cfg.rs_c, cfg.fs_c)
        self.d = np.where(exc, cfg.rs_d, cfg.fs_d)
        self.noise_std = np.where(exc, cfg.noise_exc, cfg.noise_inh).astype(np.float32)
        self._index = index_dtype(self.n)
        self.projection_names = list(wiring.projection_names)
        self.gain, self.w_lo, self.w_hi = wiring.gain, wiring.w_lo, wiring.w_hi
        plastic = wiring.plastic[wiring.proj]
        pre, post, w, proj = wiring.pre, wiring.post, wiring.w, wiring.proj
        self._static = self._csr(pre[~plastic], post[~plastic], w[~plastic], proj[~plastic])
        self._static["current"] = (self.gain[self._static["proj"]] * self._static["w"]).astype(np.float32)
        self._plastic = self._csr(pre[plastic], post[plastic], w[plastic], proj[plastic])
        # per plastic synapse, by presynaptic row: (w, ẽ^LTD), ẽ scaled by 1/D(t) …
        P = self._plastic
        P["seg_ptr"], P["seg_start"], P["seg_proj"] = _segments(P["ptr"], P["proj"])
        self.p_csr = np.zeros((P["w"].size, 2), dtype=np.float32)
        self.p_csr[:, 0] = P.pop("w")
        # … and by postsynaptic column: (Δw^LTP, ẽ^LTP)
        order = np.argsort(P["col"], kind="stable")
        self._in_to_csr = order.astype(np.int32)
        self._in_pre = P["row_of"][order].astype(self._index)
        self._in_col = P["col"][order].astype(np.int32)
        self._in_ptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(np.bincount(P["col"], minlength=self.n), out=self._in_ptr[1:])
        self.p_csc = np.zeros((P["col"].size, 2), dtype=np.float32)
        self._normal_table = normal_table()
        self.noise_state = seeded_state(rng)  # the background noise's generator (PCG32), from the run's seed
        self.learning = plasticity.enabled  # False once frozen (`freeze_weights`)
        self.reset_state()

    @classmethod
    def build(
        cls,
        cfg: SNNConfig,
        plasticity: RSTDPConfig,
        n_channels: int,
        n_joints: int,
        rng: np.random.Generator,
        dt_ms: float = 5.0,
    ) -> SpikingNetwork:
        """The network of a body: `draw_wiring` then compile (one generator for both)."""
        return cls(cfg, plasticity, draw_wiring(cfg, plasticity, n_channels, n_joints, rng), rng, dt_ms)

    # ------------------------------------------------------------------ construction
    def _csr(self, pre, post, w, proj) -> dict:
        order = np.lexsort((post, pre))
        pre, post, w, proj = pre[order], post[order], w[order], proj[order]
        ptr = np.zeros(self.n + 1, dtype=np.int64)
        np.cumsum(np.bincount(pre, minlength=self.n), out=ptr[1:])
        return {
            "ptr": ptr,
            "col": post.astype(self._index),
            "w": w.astype(np.float32),
            "proj": proj,
            "row_of": pre.astype(np.int32),
        }

    def reset_state(self) -> None:
        """Neurons at rest, no synaptic current, empty traces (weights are kept)."""
        rest_e = (-(5 - self.cfg.rs_b) - math.sqrt((5 - self.cfg.rs_b) ** 2 - 22.4)) / 0.08
        rest_i = (-(5 - self.cfg.fs_b) - math.sqrt((5 - self.cfg.fs_b) ** 2 - 22.4)) / 0.08
        self.v = np.where(self.excitatory, rest_e, rest_i)
        self.u = self.b * self.v
        self.i_syn = np.zeros(self.n)
        self.x_pre = np.zeros(self.n)  # presynaptic STDP trace (τ+)
        self.y_post = np.zeros(self.n)  # postsynaptic STDP trace (τ−)
        self.c_row = np.zeros(self.n)  # C(t) at each presynaptic row's last visit
        self.c_col = np.zeros(self.n)  # C(t) at each postsynaptic column's last visit
        self.counts = np.zeros(self.n, dtype=np.int64)
        self._spike_idx = np.zeros(self.n, dtype=np.int64)
        n_sub = self.cfg.substeps
        self._ltp_events = kernels.LTPEvents(
            np.zeros((n_sub, self.n)), np.zeros(n_sub), np.zeros((n_sub * self.n, 2), dtype=np.int32),
            np.zeros(n_sub * self.n, dtype=np.int32), np.full(self.n, -1, dtype=np.int32),
            np.zeros(self.n, dtype=np.int32),
        )  # fmt: skip
        self.reward_sum = 0.0  # C(t)
        self.d_now = 1.0  # D(t) since the last rescaling
        self.steps = 0
        self._rec_t = np.zeros(0, dtype=np.int32)
        self._rec_i = np.zeros(0, dtype=np.int32)
        self._rec_n = 0
        self._rec_step0 = 0
        self._rec_steps = 0
        self._noise_buf = np.zeros(self.n, dtype=np.float32)

    # --------------------------------------------------------------------- stepping
    def step(self, drive: np.ndarray) -> np.ndarray:
        """One control step under input current ``drive`` (plus background noise).

        Returns this step's spike count per neuron (the array is reused).
        """
        cfg, pl = self.cfg, self.plasticity
        noise = self._noise()
        self.counts[:] = 0
        P, S = self._plastic, self._static
        recording = self._rec_steps > 0 and self.steps - self._rec_step0 < self._rec_steps
        rec_cap = self._rec_t.size if recording else 0
        n_before = self._rec_n
        self._rec_n = kernels.network_step(
            kernels.Integration(
                cfg.substeps, self.h, cfg.refine_steps, cfg.v_refine, cfg.dv_refine, math.exp(-self.h / cfg.tau_syn)
            ),
            kernels.Neurons(self.v, self.u, self.a, self.b, self.c, self.d, self.i_syn, self.noise_std),
            drive,
            noise,
            kernels.StaticSynapses(S["ptr"], S["col"], S["current"]),
            kernels.PlasticSynapses(
                P["seg_ptr"], P["seg_start"], P["seg_proj"], P["col"], self.p_csr, self.c_row, self._in_ptr,
                self._in_pre, self.p_csc, self.c_col, self.gain, self.w_lo, self.w_hi,
            ),
            kernels.RSTDP(
                self.x_pre, self.y_post, math.exp(-self.h / pl.tau_plus), math.exp(-self.h / pl.tau_minus),
                pl.enabled and self.learning, pl.a_plus, pl.a_minus, pl.eta, self.reward_sum, self.d_now,
                math.exp(-self.h / pl.tau_e),
            ),
            kernels.SpikeRecord(self.counts, self._spike_idx, self._rec_t, self._rec_i, self._rec_n, rec_cap),
            self._ltp_events,
        )  # fmt: skip
        if recording:  # sub-step within this step → sub-step within the window
            self._rec_t[n_before : self._rec_n] += (self.steps - self._rec_step0) * cfg.substeps
        self.d_now *= math.exp(-self.dt_ms / pl.tau_e)
        self.steps += 1
        return self.counts

    def _noise(self) -> np.ndarray:
        """Standard-normal background noise for this step (`noise.fill_standard_normal`)."""
        fill_standard_normal(self.noise_state, self._normal_table, self._noise_buf)
        return self._noise_buf

    def apply_reward(self, reward: float) -> None:
        """Eq. 2: Δw = η·R(t)·e for every plastic synapse, applied lazily through C(t)."""
        pl = self.plasticity
        if not (pl.enabled and self.learning):
            return
        self.reward_sum += reward * self.d_now
        if self.steps % pl.renorm_every == 0:
            self.bring_up_to_date()

    def freeze_weights(self) -> None:
        """Applies every pending change, then keeps all plastic weights fixed (spiking goes on)."""
        if self.learning:
            self.bring_up_to_date()
        self.learning = False

    def thaw_weights(self) -> None:
        """Lets the plastic weights learn again (as the configuration built the network)."""
        self.learning = self.plasticity.enabled

    def bring_up_to_date(self) -> None:
        """Closes the epoch: all pending reward and the epoch's Δw^LTP go into the weights."""
        P = self._plastic
        kernels.close_epoch(P["ptr"], self.p_csr, P["proj"], self.c_row, self._in_ptr, self.p_csc, self.c_col,
                            self._in_to_csr, self.w_lo, self.w_hi, self.plasticity.eta, self.reward_sum,
                            self.d_now)  # fmt: skip
        self.reward_sum = 0.0
        self.d_now = 1.0

    # ------------------------------------------------------------------ inspection
    def eligibility(self) -> np.ndarray:
        """Current eligibility e_ij of every plastic synapse (CSR order)."""
        return kernels.current_eligibility(self.p_csr, self.p_csc, self._in_to_csr, self.d_now)

    def plastic_weights(self) -> np.ndarray:
        """Current plastic weights with all pending changes applied (a copy, CSR order)."""
        P = self._plastic
        return kernels.current_weights(self.p_csr, P["proj"], P["row_of"], self.c_row, self.p_csc, self._in_col,
                                       self.c_col, self._in_to_csr, self.w_lo, self.w_hi, self.plasticity.eta,
                                       self.reward_sum)  # fmt: skip

    def static_weights(self) -> np.ndarray:
        """Static weights (a copy)."""
        return self._static["w"].copy()

    def synapses(self, plastic: bool) -> dict:
        """(pre, post, projection) arrays of the plastic or static synapses."""
        S = self._plastic if plastic else self._static
        return {"pre": S["row_of"], "post": S["col"].astype(np.int32), "proj": S["proj"]}

    @property
    def n_synapses(self) -> int:
        """All synapses, static and plastic."""
        return int(self.p_csr.shape[0] + self._static["w"].size)

    def synapse_table(self) -> dict:
        """Neurons and incoming synapses per population, synapses per projection."""
        post = np.concatenate([self._plastic["col"], self._static["col"]])
        proj = np.concatenate([self._plastic["proj"], self._static["proj"]])
        per_proj = np.bincount(proj, minlength=len(PROJECTIONS))
        incoming = np.bincount(post, minlength=self.n)
        return {
            "neurons": {p.name: p.size for p in self.populations.values()},
            "incoming_synapses": {p.name: int(incoming[p.slice].sum()) for p in self.populations.values()},
            "projections": {name: int(c) for name, c in zip(self.projection_names, per_proj, strict=True)},
            "plastic_synapses": int(self.p_csr.shape[0]),
        }

    # ------------------------------------------------------------------ recording
    def record(self, steps: int) -> None:
        """Starts recording every spike of the next ``steps`` control steps."""
        expected = int(steps * self.n * 0.5) + 1000  # generous: 100 Hz average would be 0.5 per step
        self._rec_t = np.zeros(expected, dtype=np.int32)
        self._rec_i = np.zeros(expected, dtype=np.int32)
        self._rec_n = 0
        self._rec_step0 = self.steps
        self._rec_steps = steps

    @property
    def recording_done(self) -> bool:
        """True once a recording window has been filled (or no recording is running)."""
        return self._rec_steps == 0 or self.steps - self._rec_step0 >= self._rec_steps

    def take_recording(self) -> dict:
        """The recorded window as (sub-step time, neuron) arrays; stops recording."""
        n = self._rec_n
        out = {
            "t_substep": self._rec_t[:n].copy(),
            "i": self._rec_i[:n].copy(),
            "step0": self._rec_step0,
            "steps": self._rec_steps,
            "substeps": self.cfg.substeps,
        }
        self._rec_t = np.zeros(0, dtype=np.int32)
        self._rec_i = np.zeros(0, dtype=np.int32)
        self._rec_n = self._rec_steps = 0
        return out

    # ------------------------------------------------------------------ state
    def state_dict(self) -> dict:
        """Neuron state, traces, weights, eligibility and the generator (exact resume)."""
        return {
            **{k: getattr(self, k).copy() for k in self._STATE_ARRAYS},
            "p_csr": self.p_csr.copy(),
            "p_csc": self.p_csc.copy(),
            "w_static": self._static["w"].copy(),
            "reward_sum": self.reward_sum,
            "d_now": self.d_now,
            "steps": self.steps,
            "rng": self.rng.bit_generator.state,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output onto a network built with the same settings and seed."""
        for k in self._STATE_ARRAYS:
            getattr(self, k)[:] = s[k]
        self.p_csr[:], self.p_csc[:] = s["p_csr"], s["p_csc"]
        self._static["w"][:] = s["w_static"]
        self._static["current"][:] = (self.gain[self._static["proj"]] * self._static["w"]).astype(np.float32)
        self.reward_sum, self.d_now, self.steps = float(s["reward_sum"]), float(s["d_now"]), int(s["steps"])
        self.rng.bit_generator.state = s["rng"]
