"""Watching runs: plots, spike rasters, video replay from the log, and the live web dashboard.

Modules: `series` (signals of a log, downsampling), `figures` (which charts a run has, shared
by the plots and the dashboard), `spikes` (spike windows), `plots` (PNGs, matplotlib),
`gl` / `offscreen` / `scene` / `replay` (video), `dashboard` (web server). matplotlib and
imageio are imported only by the modules that need them (the ``[viz]`` extra).
"""
