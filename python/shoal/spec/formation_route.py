"""How long a formation's route is, for the duration Shoal derives for it (shoal.spec.defaults).

The route is the reference point's: from the swarm's centroid through the waypoints (none: the target),
then the survey's lawnmower (docs/formations.md, "Surveys and coverage"). Its length is estimated from the
scenario alone, without the engine's plan: the legs straight, the survey's lines as the engine lays them
(along ``angle`` or the area's longest edge, a pass apart, each the area's extent over its band plus a
swath), joined by half circles of the pass, or for a vehicle with a turning radius by turns round the
formation's turn radius R (a quarter circle out, across and in, or a bulb turn: at most 2πR and a pass).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

#: The fifth of the way to the cruising speed a torpedo formation keeps in hand at each end of its speeds,
#: and the share of the cruising speed its reference slows to at least (crates/shoal-core/src/formation).
IN_HAND, REFERENCE_SLOWEST = 0.2, 0.8


def slot_radius(shape: str, n: int, spacing: float, slots: list[list[float]] | None) -> float:
    """The farthest (m) a slot of the shape is from its reference point in the horizontal plane."""
    if shape == "line_abreast":
        return 0.5 * (n - 1) * spacing
    if shape == "column":
        return (n - 1) * spacing
    if shape == "wedge":
        return math.ceil((n - 1) / 2) * spacing
    if shape == "circle":
        return spacing / (2.0 * math.sin(math.pi / n)) if n > 1 else 0.0
    if shape == "grid":
        side = math.isqrt(n - 1) + 1
        return math.hypot(0.5 * (side - 1), 0.5 * (math.ceil(n / side) - 1)) * spacing
    return max((math.hypot(o[0], o[1]) for o in slots or []), default=0.0)


def cruise(formation: Any, capability: dict[str, Any]) -> tuple[float, float]:
    """(v₀ in m/s, the vehicle's turning radius in m, 0 for point masses) as the engine sets them."""
    top, heading = capability.get("v_max"), capability.get("heading")
    torpedo = heading is not None and top is not None and heading.get("radius", 0.0) > 0.0
    if not torpedo:
        return formation.speed or (0.5 * top if top is not None else 1.5), 0.0
    lo, hi = max(heading.get("steerage", 0.0), top / 4.0), 0.9 * top
    return formation.speed or 0.5 * (lo + hi), heading["radius"]


def turn_radius(rho: float, v0: float, r_min: float, capability: dict[str, Any]) -> float:
    """R (m): the tightest circle a torpedo formation's reference turns on (docs/formations.md)."""
    top, heading = capability["v_max"], capability["heading"]
    lo, hi = max(heading.get("steerage", 0.0), top / 4.0), 0.9 * top
    lo, hi = lo + IN_HAND * (v0 - lo), hi - IN_HAND * (hi - v0)
    slow = REFERENCE_SLOWEST * v0
    return max(rho + 2.0 * r_min, rho * slow / max(slow - lo, 1e-9), rho * v0 / max(hi - v0, 1e-9))


def _band_extent(polygon: np.ndarray, lo: float, hi: float) -> float | None:
    """The polygon's extent (m) along x over the band lo ≤ y ≤ hi (None: it does not reach the band)."""
    xs = [x for (x, y) in polygon if lo <= y <= hi]
    for (x0, y0), (x1, y1) in zip(polygon, np.roll(polygon, -1, axis=0)):
        for y in (lo, hi):
            if (y0 - y) * (y1 - y) < 0.0:
                xs.append(x0 + (x1 - x0) * (y - y0) / (y1 - y0))
    return max(xs) - min(xs) if xs else None


def lawnmower_length(area: list[list[float]], angle: float | None, swath: float, pass_: float,
                     turn: float) -> tuple[float, list[float]]:
    """(length in m, the first line's middle [x, y] in m) of the survey's lawnmower with lines ``pass_`` apart
    and turns of radius ``turn`` (0: half circles of the pass)."""
    p = np.asarray(area, dtype=float)
    if angle is None:
        edges = np.roll(p, -1, axis=0) - p
        k = int(np.argmax(np.hypot(edges[:, 0], edges[:, 1])))
        a = math.atan2(edges[k, 1], edges[k, 0])
    else:
        a = math.radians(angle)
    c, s = math.cos(a), math.sin(a)
    frame = np.stack([c * p[:, 0] + s * p[:, 1], -s * p[:, 0] + c * p[:, 1]], axis=1)
    lo, hi = frame[:, 1].min(), frame[:, 1].max()
    lines = [e + swath for k in range(max(1, math.ceil((hi - lo) / pass_)))
             if (e := _band_extent(frame, lo + k * pass_, min(hi, lo + (k + 1) * pass_))) is not None]
    if turn > 0.0 and 0.5 * pass_ < turn:
        join = 2.0 * math.pi * turn + pass_
    else:
        join = 0.5 * math.pi * max(pass_, 2.0 * turn)
    return float(sum(lines) + join * max(0, len(lines) - 1)), p.mean(axis=0).tolist()


def route_length(formation: Any, start: np.ndarray, target: list[float], n: int,
                 capability: dict[str, Any]) -> tuple[float, float]:
    """(length in m, v₀ in m/s) of the formation's route from ``start`` (the swarm's centroid) for ``n`` AUVs."""
    v0, r_min = cruise(formation, capability)
    per_layer = math.ceil(n / formation.layers)
    rho = slot_radius(formation.shape, per_layer, formation.spacing, formation.slots)
    turn = turn_radius(rho, v0, r_min, capability) if r_min > 0.0 else 0.0
    points = [np.asarray(w, dtype=float)[:2] for w in (formation.waypoints or ([] if formation.survey else [target]))]
    length = 0.0
    if formation.survey is not None:
        sv = formation.survey
        mower, middle = lawnmower_length(sv.area, sv.angle, sv.swath, per_layer * formation.spacing, turn)
        points.append(np.asarray(middle))
        length += mower
    at = np.asarray(start, dtype=float)[:2]
    for w in points:
        length += float(np.linalg.norm(w - at))
        at = w
    return length, v0
