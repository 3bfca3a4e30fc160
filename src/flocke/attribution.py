"""Who drives the gait: the actor's relay of the CPG, its residual, and the command's gain.

The actor's motor pools receive the CPG's efference copy, so its output may simply relay
the CPG. Per gait joint j (thigh and calf, the joints the CPG drives) a least-squares fit
over a window of ticks

    m_actor,j(t) ≈ β_j·m_CPG,j(t) + α_j                      (the relay)
    r_j(t) = m_actor,j(t) − β_j·m_CPG,j(t) − α_j              (the residual)

gives the relay share R² = 1 − Σ_j SS_res,j / Σ_j SS_tot,j (1 for a pure relay, ≈ 0 for an
output unrelated to the CPG), the residual's RMS, and its share of the descending command
(1 − w̄)·RMS(r)/RMS(m_cmd). The command gain is the pooled slope of the descending command
(after the cerebellum, before the reflexes) on the CPG command: A sends w_max·m_CPG, so a
gain-matched A sets its CPG gain to B's command gain / w_max.

Sums are kept for the current window (reset by `take_window`) and for the whole run; the
relay fit of the last complete window is what `relay` uses when the residual is cut.
"""

from __future__ import annotations

import numpy as np

SUMS = ("n", "c", "a", "cc", "aa", "ac", "mm", "cm", "m")  # per joint: count, Σc, Σa, Σc², Σa², Σac, Σm², Σcm, Σm


def _fit(s: np.ndarray) -> dict:
    """Relay fit and shares from one set of sums (rows: `SUMS`, columns: gait joints)."""
    n = s[0]
    ok = n > 1
    nn = np.where(ok, n, 1.0)
    cbar, abar, mbar = s[1] / nn, s[2] / nn, s[8] / nn
    scc = s[3] - nn * cbar * cbar
    saa = s[4] - nn * abar * abar
    sac = s[5] - nn * cbar * abar
    scm = s[7] - nn * cbar * mbar
    has_c = ok & (scc > 1e-12)
    beta = np.where(has_c, sac / np.where(has_c, scc, 1.0), 0.0)
    alpha = abar - beta * cbar
    explained = np.where(has_c, beta * sac, 0.0)
    ss_res = np.maximum(saa - explained, 0.0)
    tot = float(saa[ok].sum())
    r2 = float(explained[ok].sum() / tot) if tot > 1e-12 else None
    ntot = float(n.sum())
    rms_res = float(np.sqrt(ss_res[ok].sum() / ntot)) if ntot > 0 else None
    rms_cmd = float(np.sqrt(s[6][ok].sum() / ntot)) if ntot > 0 else None
    sc = float(scc[ok].sum())
    gain = float(scm[ok].sum() / sc) if sc > 1e-12 else None
    return {"beta": beta, "alpha": alpha, "r2": r2, "rms_res": rms_res, "rms_cmd": rms_cmd, "gain": gain}


class Attribution:
    """Streaming relay fit of the actor on the CPG and the command's gain over the gait joints."""

    def __init__(self, gait_joints: list[int], n_joints: int):
        """Args:
        gait_joints: controller indices of the joints the CPG drives.
        n_joints: all joints (the relay is defined for every joint; non-gait joints relay their mean).
        """
        self.joints = np.asarray(gait_joints, dtype=np.int64)
        self.n_joints = n_joints
        self.window = np.zeros((len(SUMS), n_joints))
        self.total = np.zeros((len(SUMS), n_joints))
        self.last = np.zeros((len(SUMS), n_joints))  # the last complete window
        self._w_sum = 0.0
        self._w_n = 0
        self._w_total = 0.0
        self._w_total_n = 0
        self._relay_beta: np.ndarray | None = None
        self._relay_alpha: np.ndarray | None = None
        self._relay = np.zeros(n_joints)

    def add(self, m_cpg: np.ndarray, m_actor: np.ndarray, m_cmd: np.ndarray, w: float) -> None:
        """Adds one tick: the CPG command, the actor's output, the descending command and w_CPG."""
        s = self.window
        s[0] += 1.0
        s[1] += m_cpg
        s[2] += m_actor
        s[3] += m_cpg * m_cpg
        s[4] += m_actor * m_actor
        s[5] += m_cpg * m_actor
        s[6] += m_cmd * m_cmd
        s[7] += m_cpg * m_cmd
        s[8] += m_cmd
        self._w_sum += w
        self._w_n += 1

    def _stats(self, s: np.ndarray, w_mean: float) -> dict:
        f = _fit(s[:, self.joints])
        share = None
        if f["rms_res"] is not None and f["rms_cmd"]:
            share = (1.0 - w_mean) * f["rms_res"] / f["rms_cmd"]
        return {
            "relay_r2": None if f["r2"] is None else round(f["r2"], 5),
            "relay_slope": round(float(np.mean(f["beta"])), 5),
            "actor_residual_rms": None if f["rms_res"] is None else round(f["rms_res"], 5),
            "residual_command_share": None if share is None else round(share, 5),
            "command_gain": None if f["gain"] is None else round(f["gain"], 5),
        }

    def take_window(self) -> dict:
        """Stats of the window since the last call (for the training frame); starts a new window."""
        w_mean = self._w_sum / self._w_n if self._w_n else 0.0
        out = self._stats(self.window, w_mean)
        self.total += self.window
        self.last[:] = self.window
        self._w_total += self._w_sum
        self._w_total_n += self._w_n
        self.window[:] = 0.0
        self._w_sum, self._w_n = 0.0, 0
        return out

    def summary(self) -> dict:
        """Stats over the whole run (completed windows and the current one)."""
        s = self.total + self.window
        n = self._w_total_n + self._w_n
        w_mean = (self._w_total + self._w_sum) / n if n else 0.0
        return self._stats(s, w_mean)

    def relay(self, m_cpg: np.ndarray) -> np.ndarray:
        """The relay's prediction β·m_CPG + α for this tick (fit of the last complete window, fixed at first use)."""
        if self._relay_beta is None:
            f = _fit(self.last if self.last[0].max() > 1 else self.total + self.window)
            self._relay_beta, self._relay_alpha = f["beta"], f["alpha"]
        np.multiply(self._relay_beta, m_cpg, out=self._relay)
        self._relay += self._relay_alpha
        return self._relay

    def state_dict(self) -> dict:
        """Sums and the fixed relay fit (for checkpoints)."""
        return {
            "window": self.window.copy(),
            "total": self.total.copy(),
            "last": self.last.copy(),
            "w": [self._w_sum, self._w_n, self._w_total, self._w_total_n],
            "relay": None if self._relay_beta is None else [self._relay_beta.copy(), self._relay_alpha.copy()],  # type: ignore[union-attr]
        }

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.window[:], self.total[:], self.last[:] = s["window"], s["total"], s["last"]
        self._w_sum, self._w_n = float(s["w"][0]), int(s["w"][1])
        self._w_total, self._w_total_n = float(s["w"][2]), int(s["w"][3])
        if s["relay"] is None:
            self._relay_beta = self._relay_alpha = None
        else:
            self._relay_beta, self._relay_alpha = np.asarray(s["relay"][0]).copy(), np.asarray(s["relay"][1]).copy()
