"""Scored encounter suites and parameter sweeps.

A suite file (config/suites/*.yaml) lists scenarios, or generators of them, with the service
config to use. `papf-companion suite run` runs each in lockstep (sitl-boat + the service) on a
process pool or on Ray and scores it from the simulator's truth; `papf-companion sweep` does the
same over a grid of parameter values. See docs/suites.md.
"""
