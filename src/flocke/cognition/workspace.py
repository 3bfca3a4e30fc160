"""Step 7 GLOBAL WORKSPACE (paper §2.4, §3.7, [13, 14]): modules compete; the winner is broadcast.

Five modules each offer a content vector of 8 channels and a raw salience r_k:

    module      content (8 channels)                          raw salience
    sensory     s(t)[0:8]                                     Σ|s_c − s̄_c| (+1 per sound onset or scent found)
    motor       thigh and knee commands of the 4 legs         Σ|a(t−1) − a(t−2)| (+1 on a behavior switch)
    predictive  ŝ(t+1)[0:8], the world model's expectation    Σ|ŝ(t+1) − s(t)|, the change it expects
    error       (s − ŝ)[0:8] / rms per channel, clipped       Σ|s − ŝ| + body-schema anomaly
    memory      the recalled context (step 5)                 familiarity·|V_expected − valence|

(s̄: running mean of the senses over ``novelty_tau``.) Salience is relative to the module's
own statistics: z_k = (ℓ_k − μ_k)/σ_k of its log-salience ℓ_k = ln(r_k + 10⁻³) (running mean
and standard deviation over ``baseline_tau``; the logarithm makes the skewed, positive raw
signals roughly symmetric), so the module whose signal is most unusual competes best,
whatever its units, and a steady signal, however large, does not. It is modulated by emotion and drives:

    score_k = z_k · (1 + Σ_j M_kj·m_j) · attention_k + h·[k is the incumbent]
    m = (arousal, max(0, −valence), max(0, valence), survival drive, exploration drive)

with M the ``mod_*`` rows of `WorkspaceConfig`; attention: sensory and error × ACh/ACh₀
(acetylcholine, step 15), predictive × confidence and error × (2 − confidence)
(metacognition, step 8); h (``hysteresis``, in σ) keeps the incumbent from flickering. The
winner takes the workspace; when its score reaches the ``ignition`` level (σ above usual) its
content is broadcast as input current to 8·2·``broadcast_pool``
hidden excitatory neurons of the SNN (push-pull: a channel's positive part drives one pool,
its negative part the other; `gain` per unit), so every learner downstream of the hidden
layer (actor, critic, R-STDP) receives it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from flocke.cognition.pipeline import Step, StepContext
from flocke.cognition.state import MODULES, N_CONTENT, N_STATE, CognitiveState
from flocke.config import WorkspaceConfig
from flocke.neural.encoding import push_pull

SENSORY, MOTOR, PREDICTIVE, ERROR, MEMORY = range(len(MODULES))
LEG_THIGH_KNEE = np.array([1, 2, 4, 5, 7, 8, 10, 11])  # motor content: thigh and knee of FL, FR, RL, RR


@numba.njit(cache=True)
def _raw_salience(s, s_mean, a_novelty, action, action_prev, predicted, error, err_ms, a_err, out):
    """Fills the raw saliences of the sensory, motor, predictive and error modules (without bonuses);
    updates the running sense mean and the error power per content channel."""
    r_s = 0.0
    for c in range(8):
        r_s += abs(s[c] - s_mean[c])
        s_mean[c] += a_novelty * (s[c] - s_mean[c])
    r_m = 0.0
    for j in range(action.shape[0]):
        r_m += abs(action[j] - action_prev[j])
    r_p = 0.0
    r_e = 0.0
    for c in range(s.shape[0]):
        r_p += abs(predicted[c] - s[c])
        r_e += abs(error[c])
    for c in range(8):
        err_ms[c] += a_err * (error[c] * error[c] - err_ms[c])
    out[0] = r_s
    out[1] = r_m
    out[2] = r_p
    out[3] = r_e


@numba.njit(cache=True)
def _gains(modulation, mods, attention, confidence, out):
    """1 + M·m per module, with attention (ACh) on sensory and error and confidence on predictive and error."""
    for k in range(modulation.shape[0]):
        acc = 1.0
        for j in range(modulation.shape[1]):
            acc += modulation[k, j] * mods[j]
        out[k] = acc
    out[0] *= attention
    out[2] *= confidence
    out[3] *= attention * (2.0 - confidence)


@numba.njit(cache=True)
def _compete(raw, mean, var, a_base, started, gains, incumbent, hysteresis, score):
    """z-scored, modulated log-saliences into ``score``; updates the running statistics; returns the winner."""
    best, best_score = 0, -1e300
    for k in range(raw.shape[0]):
        lv = math.log(raw[k] + 1e-3)
        if not started:
            mean[k] = lv
            var[k] = 1.0
        d = lv - mean[k]
        z = d / math.sqrt(var[k] + 1e-18)
        mean[k] += a_base * d
        var[k] += a_base * (d * d - var[k])
        v = z * gains[k]
        if k == incumbent:
            v += hysteresis
        score[k] = v
        if v > best_score:
            best, best_score = k, v
    return best


@numba.njit(cache=True)
def _content(winner, s, action, motor_index, predicted, error, err_ms, recalled, out):
    """The winner's 8 content channels, clipped to [−1, 1]."""
    for c in range(out.shape[0]):
        if winner == 0:
            v = s[c]
        elif winner == 1:
            v = action[motor_index[c]]
        elif winner == 2:
            v = predicted[c]
        elif winner == 3:
            v = error[c] / math.sqrt(err_ms[c])
        else:
            v = recalled[c]
        out[c] = -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)


class GlobalWorkspace(Step):
    """Module competition, the winner's content, and its broadcast currents."""

    @classmethod
    def build(cls, ctx: StepContext) -> GlobalWorkspace:
        """Step 7, global workspace, for this brain (`Step.build`)."""
        return cls(ctx.cfg.workspace, ctx.dt, ctx.cfg.neuromodulation.ach_base)

    def __init__(self, cfg: WorkspaceConfig, dt: float, ach_base: float):
        """Args:
        cfg: workspace settings.
        dt: control period (s).
        ach_base: acetylcholine's resting level (attention = ACh / ach_base).
        """
        self.cfg = cfg
        self.a_base = 1.0 - math.exp(-dt / cfg.baseline_tau)
        self.a_novelty = 1.0 - math.exp(-dt / cfg.novelty_tau)
        self.modulation = np.array([cfg.mod_sensory, cfg.mod_motor, cfg.mod_predictive, cfg.mod_error, cfg.mod_memory])
        self.ach_base = ach_base
        self.n_broadcast = 2 * N_CONTENT * cfg.broadcast_pool
        self.s_mean = np.zeros(N_STATE)
        self.err_ms = np.full(N_CONTENT, 1e-4)
        self.mean = np.zeros(len(MODULES))
        self.var = np.zeros(len(MODULES))
        self.raw = np.zeros(len(MODULES))
        self._mods = np.zeros(5)
        self._gains = np.zeros(len(MODULES))
        self.started = False
        self.wins = np.zeros(len(MODULES), dtype=np.int64)
        self.broadcasts = 0

    def run(self, state: CognitiveState) -> None:
        """Competition of this tick; writes the winner, its content, and the broadcast currents."""
        c, raw = self.cfg, self.raw
        err = state.prediction_error
        _raw_salience(
            state.s, self.s_mean, self.a_novelty, state.action, state.action_prev, state.predicted, err, self.err_ms,
            self.a_base, raw,
        )  # fmt: skip
        raw[SENSORY] += (1.0 if state.sound_onset else 0.0) + (1.0 if state.scent_found else 0.0)
        raw[MOTOR] += 1.0 if state.behavior_switched else 0.0
        raw[ERROR] += state.anomaly
        raw[MEMORY] = state.familiarity * abs(state.expected_valence - state.valence)
        m = self._mods
        v = state.valence
        m[0], m[1], m[2] = state.arousal, max(0.0, -v), max(0.0, v)
        m[3], m[4] = state.drive_survival, state.drive_exploration
        _gains(self.modulation, m, state.ach / self.ach_base, state.confidence, self._gains)
        w = _compete(raw, self.mean, self.var, self.a_base, self.started, self._gains, state.winner, c.hysteresis,
                     state.salience)  # fmt: skip
        self.started = True
        state.winner = w
        self.wins[w] += 1
        _content(w, state.s, state.action, LEG_THIGH_KNEE, state.predicted, err, self.err_ms, state.recalled,
                 state.content)  # fmt: skip
        state.broadcasting = state.salience[w] >= c.ignition
        if state.broadcasting:
            b = state.broadcast
            b[:] = 0.0
            push_pull(state.content, c.broadcast_gain, c.broadcast_pool, b)
            self.broadcasts += 1

    def state_dict(self) -> dict:
        """Running means, baselines, counts (for checkpoints)."""
        return {
            "s_mean": self.s_mean.copy(),
            "err_ms": self.err_ms.copy(),
            "mean": self.mean.copy(),
            "var": self.var.copy(),
            "started": self.started,
            "wins": self.wins.copy(),
            "broadcasts": self.broadcasts,
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.s_mean[:], self.err_ms[:], self.wins[:] = s["s_mean"], s["err_ms"], s["wins"]
        self.mean[:], self.var[:] = s["mean"], s["var"]
        self.started, self.broadcasts = bool(s["started"]), int(s["broadcasts"])
