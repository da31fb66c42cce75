"""Shoal: plan and simulate swarms of autonomous underwater vehicles.

The swarm keeps an Olfati-Saber lattice over its changing proximity network, is drawn to a target and
pushed off obstacles by exponential artificial potential fields, online at every control step.
Units are SI throughout; arrays of agents' states have shape (N, D), recorded runs (T, N, D).
"""

from shoal.controller import Controller
from shoal.errors import ScenarioError
from shoal.run import Run, simulate
from shoal.scenario import Scenario, builtin_names
from shoal import sweep  # a callable module: shoal.sweep(...) runs a sweep and returns its results

__all__ = ["Controller", "Run", "Scenario", "ScenarioError", "builtin_names", "simulate", "sweep"]
