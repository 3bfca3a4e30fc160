"""The steering map (`flocke.neural.steering_map`) on a kinematic heading plant, without a body.

Does R-STDP learn the map when the only noise is the gait's? The plant: the goal's bearing β
changes as dβ/dt = −(k · Δm_turn + veer) + heading noise, with k the yaw authority of the
steering's hip pattern (rad/s per unit of normalised abduction; measured on the Go2: about 2),
Δm_turn = the map's turn × its gain (+ a proportional hand-wired turn, ``--hand-gain``), and a
constant ``--veer`` (rad/s, − = to the right) from ``--veer-at`` on. The reward is R_ext with the
goal, 0.8·v·cos β / v_max + 0.2, v = 0.45 m/s + a stride oscillation + stride-to-stride noise;
R(t) = clip(R_ext − R̄) with R̄ the average-reward baseline (the critic without its value
readout), as the map gets it from a critic whose value is slow.

Prints JSON: the mean |β| per 5,000 steps and the map's left-minus-right preference per
bearing sector at the end. Used in docs/course.md:

    python examples/steering_map_plant.py --seed 1 --steps 40000
    python examples/steering_map_plant.py --seed 1 --steps 40000 --frozen
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from flocke.body.legs import QUADRUPED
from flocke.config import SNNConfig, SteeringMapConfig
from flocke.neural.steering_map import SteeringMap

DT = 0.005
V0, V_MAX = 0.45, 1.0


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--steps", type=int, default=40_000)
    p.add_argument("--frozen", action="store_true", help="the map's weights stay at their initial values")
    p.add_argument("--veer", type=float, default=0.0, help="rad/s of constant veer (− = right)")
    p.add_argument("--veer-at", type=int, default=2000)
    p.add_argument("--hand-gain", type=float, default=0.0, help="proportional hand-wired turn (0 = off)")
    p.add_argument("--authority", type=float, default=2.0, help="k, rad/s per unit of abduction")
    p.add_argument("--eta", type=float, default=0.05)
    p.add_argument("--a-minus", type=float, default=0.006)
    p.add_argument("--exploration", type=float, default=3.0)
    p.add_argument("--gait-noise", type=float, default=0.1, help="m/s, stride-to-stride speed noise (1 s)")
    p.add_argument("--heading-noise", type=float, default=0.05, help="rad/√s of random heading drift")
    a = p.parse_args()
    rng = np.random.default_rng(a.seed)
    cfg = SteeringMapConfig(enabled=True, eta=a.eta, a_minus=a.a_minus, exploration=a.exploration)
    smap = SteeringMap(cfg, SNNConfig(), not a.frozen, 1000, QUADRUPED, DT, np.random.default_rng(a.seed))
    beta, r_bar, gait = 0.0, 0.0, 0.0
    errs, trace = [], []
    for t in range(a.steps):
        smap.step(beta, 1.0, 1.0)
        turn = cfg.gain * smap.turn + a.hand_gain * max(-1.0, min(1.0, beta / (math.pi / 2)))
        veer = a.veer if t >= a.veer_at else 0.0
        omega = a.authority * turn + veer
        beta = math.remainder(beta - omega * DT + a.heading_noise * math.sqrt(DT) * rng.standard_normal(), 2 * math.pi)
        gait += -gait * DT + a.gait_noise * math.sqrt(2 * DT) * rng.standard_normal()
        v = V0 + gait + 0.25 * math.sin(2 * math.pi * t * DT)
        reward = 0.8 * v * math.cos(beta) / V_MAX + 0.2
        delta = reward - r_bar
        r_bar += 0.002 * delta
        smap.reinforce(max(-1.0, min(1.0, delta)))
        errs.append(abs(beta))
        if (t + 1) % 5000 == 0:
            trace.append([t + 1, round(float(np.mean(errs[-5000:])), 3)])
    print(json.dumps({"args": vars(a), "mean_abs_bearing": trace, "preference": smap.preference()}))


if __name__ == "__main__":
    main()
