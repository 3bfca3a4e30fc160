"""Experiments at scale: ablation sweeps, the PPO baseline, the results store, tables and reports.

- `sweep`: what to run (bodies × configurations × terrains × seeds × ablations).
- `store`: the SQLite results store of a sweep directory.
- `worker`: one run inside a worker process (any backend).
- `backends`: where runs execute (a local process pool, or Ray).
- `runner`: runs a sweep into a directory, crash-safely.
- `ppo`: the Stable-Baselines3 PPO baseline.
- `tables`, `paper_figures`, `claims`, `report`, `report_figures`: the paper's tables, claims and a report.
"""
