"""What a scenario that leaves a value out gets: defaults a short scenario file can rely on.

A scenario needs only a target position and a swarm (``[agents.grid] origin, count``, or positions, or a
ring); everything else has a default:

- the control law (``[controller]`` absent, or its ``terms``): the paper's, parameter set R1, the five
  terms of the built-in ``paper`` (read from its file, with their provenance);
- the vehicle: the paper's double integrator with the hull radius of shoal.spec.vehicles; the integrator:
  semi-implicit Euler at dt = 0.02 s; the name: the file's (``my-survey.toml`` is ``my-survey``);
- values *derived from the scenario itself* (marked ``[default]`` in ``shoal show``, and worked out
  again whenever what they depend on changes, by ``--set``, ``with_changes`` or a sweep):

  - ``dim``: the number of coordinates of ``target.position``;
  - ``agents.grid.spacing``: the formation's lattice spacing d (7 m in R1); ``agents.grid.columns``:
    ⌈√count⌉, a square block;
  - for a target given by its position alone, a target region sized to the swarm (the `swarm` family's
    rule, docs/model.md §3.5): ``target.safe_radius`` 1.2·R_N + 2d and ``target.settle_radius`` 0.8·R_N,
    where R_N = d·√(N·√3/(2π)) is the radius of the disc that N AUVs fill on the formation's hexagonal
    lattice: no AUV is pulled inside the settling region, so the outer ones do not press the inner ones
    into one point, and the safe area leaves room for the swarm's uneven rim;
  - ``integrator.duration``: :data:`DURATION_FACTOR` times the time the AUV farthest from its goal takes,
    at the law's cruise speed, to cover that distance and the approach distance within which the pull
    weakens (the conic attraction's force peak ρ*, 150 m in R1), rounded up to 10 s. The cruise speed is
    the law's terminal speed f*/c (the attraction's far-field force over the damping: 4.8 m/s in R1), or
    ORCA's preferred speed, capped by the vehicle's top speed. With ``[formation]`` the AUVs follow its
    reference point instead: :data:`ROUTE_FACTOR` times the time its route takes at the formation's
    cruising speed v₀ (the legs from the swarm's centroid through the waypoints and the survey's lawnmower
    with its turns, shoal.spec.formation_route), plus :data:`FORMING_TIME`, rounded up to 10 s.
"""

from __future__ import annotations

import copy
import functools
import math
import tomllib
from typing import Any

from shoal.spec.source import SCENARIOS_DIR

#: The values Shoal derives from the rest of a scenario when it leaves them out (see the module's text).
DERIVED_KEYS = ("dim", "agents.grid.spacing", "agents.grid.columns", "target.safe_radius", "target.settle_radius",
                "integrator.duration")
#: The provenance of a derived value: worked out again from the scenario whenever it is loaded.
DEFAULT = "default"
#: The lattice spacing (m) when the law has no formation term: R1's d.
SPACING_WITHOUT_FORMATION = 7.0
#: How many times the straight run at cruise speed a derived duration allows (detours round obstacles,
#: the start from rest, the crowd at the target).
DURATION_FACTOR = 4.0
#: How many times its route's length over its cruising speed a formation's derived duration allows (the
#: reference slows for its slots' errors and in turns, a planned leg bends round obstacles).
ROUTE_FACTOR = 2.0
#: Time (s) a formation's derived duration adds for its AUVs to form at the start and settle at the end.
FORMING_TIME = 120.0


@functools.cache
def _paper() -> dict[str, Any]:
    return tomllib.loads((SCENARIOS_DIR / "paper.toml").read_text(encoding="utf-8"))


def paper_law() -> tuple[list[dict[str, Any]], dict[str, str]]:
    """The paper's control law, parameter set R1: its terms as scenario data and their provenance."""
    paper = _paper()
    provenance = {k: v for k, v in paper["provenance"].items() if k.startswith("controller.terms")}
    return copy.deepcopy(paper["controller"]["terms"]), provenance


def fill_before(data: dict[str, Any]) -> dict[str, Any]:
    """Scenario data with the defaults that need nothing validated: the law and ``dim``. Values marked
    ``[default]`` are taken out first, to be derived again. Returns a new dict (``data`` is not changed)."""
    data = dict(data)
    provenance = data.get("provenance")
    if isinstance(provenance, dict) and DEFAULT in provenance.values():
        data["provenance"] = provenance = dict(provenance)
        for key in [k for k, v in provenance.items() if v == DEFAULT and k in DERIVED_KEYS]:
            del provenance[key]
            _remove(data, key)
    controller = data.get("controller", {})
    if isinstance(controller, dict) and "terms" not in controller:
        terms, law_provenance = paper_law()
        data["controller"] = {**controller, "terms": terms}
        if provenance is None or isinstance(provenance, dict):
            data["provenance"] = {**law_provenance, **(provenance or {})}
    target = data.get("target")
    if "dim" not in data and isinstance(target, dict) and isinstance(target.get("position"), list) \
            and len(target["position"]) in (2, 3):
        data["dim"] = len(target["position"])
        _mark(data, "dim")
    return data


def _remove(data: dict[str, Any], key: str) -> None:
    *tables, last = key.split(".")
    for table in tables:
        data = data.get(table) if isinstance(data, dict) else None
        if not isinstance(data, dict):
            return
    if isinstance(data, dict):
        data.pop(last, None)


def _mark(data: dict[str, Any], key: str) -> None:
    if isinstance(data.get("provenance"), dict) or "provenance" not in data:
        data["provenance"] = {**(data.get("provenance") or {}), key: DEFAULT}


def lattice_spacing(terms: list[Any]) -> float:
    """d (m): the first formation term's spacing, or :data:`SPACING_WITHOUT_FORMATION`."""
    return next((t.d for t in terms if t.type == "formation"), SPACING_WITHOUT_FORMATION)


def lattice_radius(n: int, d: float) -> float:
    """R_N = d·√(N·√3/(2π)) (m): the radius of the disc N AUVs fill on a hexagonal lattice of spacing d."""
    return d * math.sqrt(n * math.sqrt(3.0) / (2.0 * math.pi))


def safe_radius(n: int, d: float) -> float:
    """1.2·R_N + 2d (m): see the module's text."""
    return 1.2 * lattice_radius(n, d) + 2.0 * d


def settle_radius(n: int, d: float) -> float:
    """0.8·R_N (m): see the module's text."""
    return 0.8 * lattice_radius(n, d)


def cruise(terms: list[Any], v_max: float | None) -> tuple[float, float] | None:
    """(speed in m/s, approach distance in m) of the law: its terminal speed far from the target and the
    distance from the target within which its pull weakens (the conic attraction's force peak ρ*); None
    when the law has no top speed (no damping, or an attraction that grows without bound) and the
    vehicle none either."""
    damping = sum(t.c2_gamma for t in terms if t.type in ("damping", "gamma_agent"))
    pull, approach, speed = 0.0, 0.0, None
    for t in terms:
        if t.type == "exponential_attraction" and not t.printed_sign:
            peak = t.l_g * ((t.m - 1.0) / (t.beta * t.m)) ** (1.0 / t.m)  # ρ* (m); the force there is its largest
            pull += t.lambda_ * t.alpha_g * t.beta * t.m * peak ** (t.m - 1.0) / t.l_g**t.m * math.exp(-t.beta * (peak / t.l_g) ** t.m)
            approach = max(approach, peak)
        elif t.type == "gamma_agent":
            pull += t.c1_gamma  # σ1 is at most 1
        elif t.type == "classic_attraction":
            pull = math.inf
        elif t.type == "orca":
            speed = t.preferred_speed
        elif t.type == "vasarhelyi":
            speed = t.v_flock if t.v_flock is not None else 6.0 / 7.0 * (t.v_max or v_max or 7.0)
    if speed is None and pull > 0.0 and damping > 0.0 and math.isfinite(pull):
        speed = pull / damping
    if v_max is not None:
        speed = v_max if speed is None else min(speed, v_max)
    return None if speed is None or not speed > 0.0 else (speed, approach)


def duration(distance: float, speed: float, approach: float) -> float:
    """The derived duration (s) for the farthest AUV ``distance`` m from its goal (see the module's text)."""
    return 10.0 * math.ceil(DURATION_FACTOR * (distance + approach) / speed / 10.0)


def formation_duration(length: float, speed: float) -> float:
    """The derived duration (s) of a formation whose route is ``length`` m at ``speed`` m/s (see the module's text)."""
    return 10.0 * math.ceil((ROUTE_FACTOR * length / speed + FORMING_TIME) / 10.0)
