"""Learning curves, recovery after a perturbation, and the actor's credit (paper-external instruments).

* Learning curve: mean forward speed per block of ``BLOCK`` steps, reported per stats window.
* Block noise: the standard deviation of those block means over the run's last
  ``recovery_after`` steps — the stride-to-stride noise (a block is one 2 Hz walk stride)
  that any learner judging its changes by their speed has to see through.
* Recovery: mean forward speed over the run's last ``recovery_after`` steps ÷ mean forward
  speed over the ``recovery_before`` steps before the first perturbation's onset.
* Actor credit: two evaluations from the run's final state, every plastic element frozen,
  ``credit_steps`` steps each — the actor as it is, and the actor replaced by its relay of the
  CPG (its residual cut, `flocke.attribution`). The speed the residual adds,
  Δv = v_full − v_relay, credits the actor only for what it adds beyond relaying the CPG;
  actor-credit competence = actor competence × clip(Δv / v_full, 0, 1) sits beside the
  paper's literal competence (which credits v_forward × the actor's share of the command,
  relay included). The run itself is restored exactly afterwards (`flocke.train.credit_evaluation`).
"""

from __future__ import annotations

import numpy as np

BLOCK = 100  # steps per block of the stored speed curve


class LearningCurve:
    """Forward speed summed per block of `BLOCK` steps."""

    def __init__(self, window: int):
        """Args:
        window: steps per reported point (the stats window).
        """
        self.window = window
        self.blocks: list[float] = []
        self._sum = 0.0
        self._n = 0

    def add(self, v_forward: float) -> None:
        """Adds one step's forward velocity (m/s)."""
        self._sum += v_forward
        self._n += 1
        if self._n == BLOCK:
            self.blocks.append(self._sum)
            self._sum, self._n = 0.0, 0

    def mean_speed(self, start: int, stop: int) -> float | None:
        """Mean forward speed over steps [start, stop) rounded to whole blocks (None if empty)."""
        a, b = max(0, start // BLOCK), min(len(self.blocks), stop // BLOCK)
        if b <= a:
            return None
        return float(np.sum(self.blocks[a:b]) / ((b - a) * BLOCK))

    def block_sd(self, start: int, stop: int) -> float | None:
        """Sample standard deviation of the block mean speeds in steps [start, stop) (None under two blocks)."""
        a, b = max(0, start // BLOCK), min(len(self.blocks), stop // BLOCK)
        if b - a < 2:
            return None
        return float(np.std(np.asarray(self.blocks[a:b]) / BLOCK, ddof=1))

    def noise(self, steps: int, after: int) -> dict:
        """``speed_block_sd``: `block_sd` over the last ``after`` of ``steps`` steps, rounded for the summary."""
        sd = self.block_sd(steps - after, steps)
        return {"speed_block_sd": None if sd is None else round(sd, 5)}

    def mean_of_all(self) -> float:
        """Mean forward speed over every step added so far (0 if none)."""
        n = len(self.blocks) * BLOCK + self._n
        return (float(np.sum(self.blocks)) + self._sum) / n if n else 0.0

    def curve(self) -> list[float]:
        """Mean forward speed per complete stats window (m/s)."""
        per = max(1, self.window // BLOCK)
        n = len(self.blocks) // per
        return [round(float(np.sum(self.blocks[i * per : (i + 1) * per]) / (per * BLOCK)), 5) for i in range(n)]

    def recovery(self, steps: int, onset: int | None, before: int, after: int) -> dict:
        """Speed before the perturbation, over the last ``after`` steps, and their ratio."""
        if onset is None:
            return {"speed_before": None, "speed_after": None, "recovery": None}
        pre = self.mean_speed(onset - before, onset) if before else None
        post = self.mean_speed(steps - after, steps) if after and steps - after >= onset else None
        ratio = post / pre if pre is not None and post is not None and abs(pre) > 1e-9 else None
        return {
            "speed_before": None if pre is None else round(pre, 5),
            "speed_after": None if post is None else round(post, 5),
            "recovery": None if ratio is None else round(ratio, 5),
        }

    def state_dict(self) -> dict:
        """Blocks so far and the open block (for checkpoints)."""
        return {"blocks": list(self.blocks), "sum": self._sum, "n": self._n}

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        self.blocks = [float(x) for x in s["blocks"]]
        self._sum, self._n = float(s["sum"]), int(s["n"])
