"""The PPO baseline (paper §4.3): Stable-Baselines3 PPO living the same life as the brain.

Read top to bottom:

1. The environment is `flocke.run_contract.make_env(cfg)` — the very body, terrain, observation
   (35 numbers), action (12 normalised joint targets) and reward R_ext the brain gets.
   There is no curriculum, no domain randomisation, no observation normalisation and no
   reward shaping.
2. `LoggedLife` wraps it: every step goes through the run loop the brain's run drives too
   (`flocke.life.Life`): `flocke.metrics.RunMetrics` (the one definition of distance, falls,
   upright steps and streak), the learning curve, the FLOG log (physics frames every
   ``log.physics_every`` steps, training frames every ``log.stats_every``), the perturbations
   the environment switches on at their onsets as events, and progress.
3. The life never terminates or truncates (one continuous life, auto-reset after 500
   fallen steps inside the env), so SB3 never resets it and bootstraps every rollout from
   the value of its last observation.
4. The step budget is exact: the run lives ``cfg.steps`` environment steps. PPO updates
   after every ``ppo.n_steps`` steps; when ``cfg.steps`` is not a multiple of it, the
   last partial rollout is lived (and measured) under the latest policy, and learning
   stops there instead of being rounded up to a further update (50,000 steps = 24 updates
   on 49,152 steps + 848 steps under the 24th policy).
5. Seeding: SB3 seeds Python, NumPy and torch from ``cfg.seed`` and resets the
   environment with it (the same starting pose and terrain as the brain at that seed);
   torch runs on the CPU with one thread, so a seed gives the same run on any backend.
6. The run directory holds ``config.json``, ``log.flog``, ``summary.json`` (the brain's
   fields, the learning curve, recovery and events among them; actor competence, PCI, scents
   and neuron counts are null, behaviour time is empty) and ``checkpoint.msgpack`` with the
   final policy's weights.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

from flocke import __version__, checkpoint, flog
from flocke.body.env import LeggedEnv
from flocke.config import ConfigError, RunConfig
from flocke.experiments import ppo_determinism as determinism
from flocke.extras import require
from flocke.life import Life
from flocke.metrics import RunMetrics
from flocke.run_contract import (
    CHECKPOINT_FILE,
    LOG_FILE,
    ProgressFn,
    log_meta,
    make_env,
    summary_head,
    write_run_config,
    write_summary,
)

CHECKPOINT_KIND = "ppo"  # marks a PPO checkpoint (policy weights; not resumable)


def check_available() -> None:
    """Raises `flocke.extras.MissingExtra` unless Stable-Baselines3 and torch are installed."""
    require("torch", "ppo", "the PPO baseline")
    require("stable_baselines3", "ppo", "the PPO baseline")


class LoggedLife(gym.Wrapper):
    """One measured, logged life: every step goes through the run loop (`flocke.life.Life`) like the brain's."""

    behavior = None  # PPO has no behavior layer

    def __init__(self, env: LeggedEnv, cfg: RunConfig, log: flog.FlogWriter):
        """Args:
        env: the run's environment (`flocke.run_contract.make_env`).
        cfg: the run's configuration (log intervals).
        log: the open FLOG writer of the run directory.
        """
        super().__init__(env)
        self.quadruped = env
        self.life = Life(env, cfg, log, self)
        self.reset_seed: int | None = None
        self.frame_extras: Callable[[int], dict] = lambda step: {}

    @property
    def steps(self) -> int:
        """Environment steps lived."""
        return self.life.steps

    @property
    def metrics(self) -> RunMetrics:
        """The life's metrics so far."""
        return self.life.metrics

    def frames(self, step: int) -> tuple:
        """PPO writes no frames of its own."""
        return ()

    def window_stats(self, step: int) -> dict:
        """PPO's fields of the training frame (its updates, the policy's spread)."""
        return self.frame_extras(step)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Starts the life; a second reset would start another life, which the protocol forbids."""
        if self.steps:
            raise RuntimeError(f"one continuous life: the environment was reset after {self.steps} steps")
        self.reset_seed = seed
        return self.env.reset(seed=seed, options=options)

    def step(self, action):
        """One environment step, measured and logged."""
        return self.life.step(action)


def make_model(cfg: RunConfig, env: gym.Env):
    """The SB3 PPO learner of the paper's settings (`flocke.config.PPOConfig`) on ``env``."""
    from stable_baselines3 import PPO

    p = cfg.ppo
    hidden = [p.net_width] * p.net_depth
    return PPO(
        "MlpPolicy",
        env,
        learning_rate=p.learning_rate,
        n_steps=p.n_steps,
        batch_size=p.batch_size,
        n_epochs=p.n_epochs,
        gamma=p.gamma,
        gae_lambda=p.gae_lambda,
        clip_range=p.clip_range,
        ent_coef=p.ent_coef,
        vf_coef=p.vf_coef,
        max_grad_norm=p.max_grad_norm,
        policy_kwargs={"net_arch": {"pi": hidden, "vf": hidden}, "log_std_init": p.log_std_init},
        seed=cfg.seed,
        device="cpu",
        verbose=0,
    )


def train_ppo(cfg: RunConfig, out: str | Path, progress: ProgressFn | None = None, resume: bool = False) -> dict:
    """Trains the PPO baseline for exactly ``cfg.steps`` environment steps into run directory ``out``.

    Args:
        cfg: resolved configuration with ``config == "ppo"``.
        out: run directory (must exist).
        progress: called every few hundred steps with (step, {"distance", "falls"}).
        resume: not supported (PPO's rollout buffer and optimiser state are not checkpointed).

    Returns:
        The run's summary (also written to ``summary.json``).
    """
    if resume:
        raise ConfigError("a PPO run cannot be resumed; start a new run with the total number of steps")
    determinism.prepare(cfg.ppo.deterministic)  # before torch starts
    check_available()
    import torch

    determinism.configure(torch, cfg.ppo.deterministic)
    out = Path(out)
    env = make_env(cfg)
    write_run_config(out, cfg)
    n_steps, budget = cfg.ppo.n_steps, cfg.steps
    with flog.FlogWriter(out / LOG_FILE, log_meta(cfg, env)) as log:
        logged = LoggedLife(env, cfg, log)
        model = make_model(cfg, logged)
        logged.frame_extras = lambda step: {
            "ppo_updates": (step - 1) // n_steps,  # updates finished before this step was taken
            "policy_std": float(model.policy.log_std.detach().exp().mean()),
        }

        logged.life.attach(log, budget, progress)

        def on_step(_locals: dict, _globals: dict) -> bool:
            # Stop exactly at the budget; a rollout that ends on it still gets its update.
            return logged.steps < budget or budget % n_steps == 0

        t0 = time.perf_counter()
        model.learn(total_timesteps=budget, callback=on_step)
        wall = time.perf_counter() - t0
    if logged.steps != budget:
        raise RuntimeError(f"PPO lived {logged.steps} steps instead of {budget}")
    if logged.reset_seed != cfg.seed:
        raise RuntimeError(f"PPO's life started from seed {logged.reset_seed}, not the run's seed {cfg.seed}")
    weights = {k: v.detach().cpu().numpy() for k, v in model.policy.state_dict().items()}
    if cfg.log.checkpoint:
        checkpoint.save(out / CHECKPOINT_FILE, {"kind": CHECKPOINT_KIND, "step": logged.steps, "policy": weights})
    summary = summary_head(cfg, env, logged.steps, wall, logged.steps)
    summary.update(logged.metrics.summary())
    summary.update(
        {
            "actor_competence": None,
            "cpg_weight_final": None,
            "scents_found": None,
            "pci": None,
            "behavior_time": {},
            "neurons": None,
            "synapses": None,
            "policy_parameters": int(sum(np.asarray(w).size for w in weights.values())),
            "ppo_updates": budget // n_steps,
        }
    )
    a = cfg.attribution
    summary.update(logged.life.learning_summary(a.recovery_before, a.recovery_after))
    summary["version"] = __version__
    write_summary(out, summary)
    return summary
