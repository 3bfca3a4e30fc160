"""Configuration A's loop against bare physics of the same scene, in one process.

Prints JSON: steps/s of bare `mj_step` on the same compiled model — replaying the torques
a configuration-A run applied (the same walking, so the same contacts), and holding the
standing pose with a fixed torque — of the environment alone, and of the full
configuration-A tick (env + brain + metrics + FLOG log), with cost ratios over bare
physics and the peak RSS. The headline ratio is against the replay: it is what the loop
costs on top of the physics it drives.
The three are measured interleaved, ``--repeats`` times, in CPU time of this process
(robust to other load on the machine); each figure is the best of its repeats.

    python benchmarks/bench_env.py [--body go2] [--terrain flat] [--steps 20000]
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from flocke import flog
from flocke.configure import resolve
from flocke.run_contract import make_env
from flocke.train import Run


def bare_physics(cfg, steps: int) -> float:
    """mj_step of the same compiled model, ctrl = the torques that hold the standing pose, fixed."""
    env = make_env(cfg)
    env.reset(seed=0)
    m, d = env.model, env.data
    qj, vj = env.world.qpos_joints, env.world.qvel_joints
    stand = env.morphology.standing_pose
    kp, kd = 0.4 * env.morphology.kp, 0.4 * env.morphology.kd
    for _ in range(200):  # settle
        d.ctrl[:] = kp * (stand - d.qpos[qj]) - kd * d.qvel[vj]
        mujoco.mj_step(m, d)
    ctrl = d.ctrl.copy()
    t0 = time.process_time()
    for _ in range(steps):
        d.ctrl[:] = ctrl
        mujoco.mj_step(m, d)
    return steps / (time.process_time() - t0)


def bare_replay(cfg, steps: int) -> float:
    """mj_step replaying the torques of a configuration-A run, from the same initial state."""
    env = make_env(cfg)
    run = Run(cfg, None)
    obs, info = run.env.reset(seed=0)
    reward = 0.0
    torques = np.empty((steps, run.env.model.nu))
    for k in range(steps):
        obs, reward, _, _, info = run.env.step(run.brain.step(obs, info, reward))
        torques[k] = run.env.data.ctrl
    env.reset(seed=0)
    m, d = env.model, env.data
    t0 = time.process_time()
    for k in range(steps):
        d.ctrl[:] = torques[k]
        mujoco.mj_step(m, d)
    return steps / (time.process_time() - t0)


def env_only(cfg, steps: int) -> float:
    env = make_env(cfg)
    env.reset(seed=0)
    a = np.zeros(12)
    t0 = time.process_time()
    for _ in range(steps):
        env.step(a)
    return steps / (time.process_time() - t0)


def full_tick(cfg, steps: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        run = Run(cfg, Path(tmp))
        log = flog.FlogWriter(Path(tmp) / "log.flog", {"bench": True})
        run.advance(500, log)  # warm-up (JIT compilation, caches)
        t0 = time.process_time()
        run.advance(500 + steps, log)
        rate = steps / (time.process_time() - t0)
        log.close()
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--body", default="go2")
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--steps", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=5, help="interleaved repeats; best of N is reported")
    args = ap.parse_args()
    cfg = resolve("A", None, **{"body.name": args.body, "terrain.name": args.terrain, "steps": 10**9})
    bare = replay = envr = tick = 0.0
    for _ in range(args.repeats):
        bare = max(bare, bare_physics(cfg, args.steps))
        replay = max(replay, bare_replay(cfg, args.steps))
        envr = max(envr, env_only(cfg, args.steps))
        tick = max(tick, full_tick(cfg, args.steps))
    print(
        json.dumps(
            {
                "benchmark": "config A tick vs bare physics",
                "body": args.body,
                "terrain": args.terrain,
                "steps": args.steps,
                "repeats": args.repeats,
                "clock": "process CPU time",
                "bare_mj_step_replay_steps_per_s": round(replay, 1),
                "bare_mj_step_standing_steps_per_s": round(bare, 1),
                "env_steps_per_s": round(envr, 1),
                "config_A_steps_per_s": round(tick, 1),
                "config_A_cost_ratio": round(replay / tick, 3),
                "config_A_cost_ratio_vs_standing": round(bare / tick, 3),
                "env_cost_ratio_vs_standing": round(bare / envr, 3),
                "peak_rss_mb": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
                "machine": f"{platform.machine()} {platform.processor() or ''}".strip(),
                "python": platform.python_version(),
                "mujoco": mujoco.__version__,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
