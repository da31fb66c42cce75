"""A run as one self-contained HTML file that replays it on a canvas (``shoal view``).

The page has everything inline (script, style, data) and makes no network request, so it can be mailed,
archived or opened from a USB stick. It replays the run with play/pause, a time slider, playback speed,
zoom and pan, fading trails, obstacles (also moving ones), the target and its safe area, the
proximity-graph edges on demand, and, for a clicked AUV, its speed, its clearance to the nearest
obstacle surface and its neighbours within the formation range r. Below the replay, the run's minimum
clearance and separation over time, with the current time marked. A 3-D run shows a top view (x-y) and a
depth view (x-z).

To stay small and smooth for large swarms the page carries a decimated copy of the run: at most
``max_frames`` recorded frames (evenly spaced; the page interpolates linearly between them) and at most
``sample_budget`` agent-frames in all (frames are thinned first, down to ``MIN_FRAMES``, then AUVs);
trails are drawn for at most ``MAX_TRAIL_AGENTS`` AUVs. The page states every decimation it shows.

The data format embedded in the page (``<script type="application/json" id="shoal-data">``),
``"format": "shoal-replay/1"``; lengths in m, times in s, speeds in m/s:

- ``dim`` (2 or 3), ``name``, ``description``;
- ``frames.t``: the F kept frame times; ``frames.source_count``: the run's recorded frames;
- ``agents``: ``count`` (N kept), ``source_count``, ``ids`` (the kept AUVs' 0-based indices in the run),
  ``colours`` (one CSS colour per kept AUV, or ``null``: all in ``colour``), ``dashes`` (per kept AUV, its
  trail's dash pattern in line widths, ``[]`` solid; an AUV with a dashed trail is drawn hollow; ``null``
  with ``colours``), ``arrival_time_s`` (per kept AUV, ``null`` if it never arrived);
- ``style``: the colours of the scene by name (obstacles, seabed, surface, target, planned way, the
  clearance and separation series), those of the figures and animations
  (:func:`shoal.seeing.style.scene_colours`);
- ``positions``: little-endian float32, frame-major, shape (F, N, D), base64; ``speed``: float32 (F, N)
  in m/s, base64;
- ``obstacles``: ``{"centre": [..D], "radius": R, "views": {...}}``: ``centre`` is the obstacle's anchor
  as written (a disc's centre; see :mod:`shoal.spec.obstacles`), ``radius`` its reference radius, and
  ``views`` its outline as the engine gives it: for each view (``"xy"``, and ``"xz"`` in 3-D) a list of
  parts relative to the anchor, ``{"circle": [da, db, r]}``, ``{"polygon": [[da, db], ...]}`` or
  ``{"band": [z, up]}`` (the seabed or surface seen from the side: water on the ``up`` side of the height
  z). Optionally ``"track"``: F anchors, one per kept frame, for an obstacle that moves (the page draws it
  where the track puts it);
- ``clearance`` (only when some obstacle is not round, a disc or sphere): little-endian float32 (F, N), base64, each kept
  AUV's signed distance to the nearest obstacle surface (m) at each kept frame (``b64``), and the index of
  that obstacle, likewise (``nearest_b64``), as the engine measures them; the page shows these instead
  of measuring to circles;
- ``target``: ``{"position": [..D], "safe_radius": R}``; ``formation_range_m``: r, or ``null``;
- ``planned_path``: with guidance, the way the engine planned, K points [..D] in m; else ``null``;
- ``series``: ``t``, ``min_clearance_m``, ``min_separation_m`` (bucket minima of the per-frame series, so
  dips survive decimation; ``null`` where a value does not exist) and, with drifting navigation,
  ``navigation_error_m`` (the AUVs' mean estimation error, bucket maxima);
- ``survey`` (only with ``[formation.survey]``): ``polygon`` (the area, [x, y] in m), ``swath_m``, the coverage cells
  (:mod:`shoal.seeing.coverage`) as ``origin`` [x, y] m, ``resolution`` m, ``size`` [nx, ny] and ``seen_b64``:
  little-endian float32 (ny, nx), row-major from the lower row, the time (s) each cell was first seen, -1 outside
  the area, -2 never seen (a gap); and ``covered_m2``, the area seen by each kept frame. ``series`` then also
  holds ``slot_error_rms_m`` (bucket maxima) and ``coverage_percent``;
- ``metrics``: the run's summary (measured at every integration step); ``extent``: [min, max] per axis
  of what is drawn, with a margin;
- ``decimation``: what was thinned, and ``note``, the sentence the page shows.

Moving obstacles: a run object with an ``obstacle_positions`` array (F, K, D) in m, one anchor per
recorded frame and obstacle (a run folder's ``obstacles.parquet``), has its obstacles drawn moving.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from shoal.files import write_bytes
from shoal.seeing.coverage import OUTSIDE, UNSEEN, SwathCells, swath_cells
from shoal.seeing.sampling import check_run, default_trail, evenly, obstacle_tracks, planned_path, target_data
from shoal.progress import task
from shoal.seeing.style import (MAX_COLOURED_AGENTS, ONE_COLOUR, agent_colours, agent_dashes, extent, is_round,
                                outlines, padded, scene_colours)

#: At most this many recorded frames are embedded (evenly spaced; the page interpolates between them).
MAX_FRAMES = 2000
#: Frames are thinned to fit the sample budget, but not below this many (then AUVs are thinned).
MIN_FRAMES = 100
#: At most this many agent-frames (positions and speeds) are embedded.
SAMPLE_BUDGET = 1_000_000
#: Trails are drawn for at most this many AUVs.
MAX_TRAIL_AGENTS = 1000
#: The clearance/separation series is reduced to at most this many points (minimum of each bucket).
MAX_SERIES_POINTS = 4000

FORMAT = "shoal-replay/1"
_SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)


def formation_range(run: Any) -> float | None:
    """The interaction range r (m) of the run's first formation term, if it has one."""
    scenario = getattr(run, "scenario", None)
    terms = getattr(getattr(scenario, "controller", None), "terms", None) or []
    for term in terms:
        if getattr(term, "type", None) == "formation":
            return float(term.r)
    return None


# ---- the embedded data ---------------------------------------------------------------------------------------


def plan(frames: int, agents: int, max_frames: int = MAX_FRAMES, sample_budget: int = SAMPLE_BUDGET,
         max_agents: int | None = None) -> tuple[int, int]:
    """(frames kept, AUVs kept): frames are thinned first (not below MIN_FRAMES), then AUVs, so that
    frames × AUVs ≤ sample_budget."""
    n_keep = agents if max_agents is None else min(agents, max_agents)
    f_keep = min(frames, max_frames)
    if f_keep * n_keep > sample_budget:
        f_keep = min(f_keep, max(MIN_FRAMES, sample_budget // n_keep))
        n_keep = min(n_keep, max(1, sample_budget // f_keep))
    return f_keep, n_keep


def _b64(array: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(array, dtype="<f4").tobytes()).decode("ascii")


def _clean(value: Any) -> Any:
    """JSON-ready: NumPy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    return value


def _rounded(values: np.ndarray, digits: int) -> list[float | None]:
    values = np.asarray(values, dtype=float)
    return [round(float(x), digits) if math.isfinite(x) else None for x in values]


#: The series the page plots whose peaks must survive decimation (the others are minima over the swarm).
PEAK_SERIES = ("navigation_error_m", "slot_error_rms_m")


def _bucket_min(t: np.ndarray, series: dict[str, np.ndarray], limit: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Reduces each series to at most ``limit`` points: the minimum of each bucket of frames, at the
    bucket's first time (the series are minima over the swarm; their dips must survive), or, for those of
    :data:`PEAK_SERIES`, the maximum."""
    f = len(t)
    if f <= limit:
        return t, series
    starts = np.unique(np.linspace(0, f, limit, endpoint=False).astype(np.int64))
    out = {}
    for key, values in series.items():
        v = np.asarray(values, dtype=float)
        v = np.where(np.isfinite(v), v, np.nan)
        with np.errstate(invalid="ignore"):
            out[key] = (np.fmax if key in PEAK_SERIES else np.fmin).reduceat(v, starts)
    return t[starts], out


def replay_data(run: Any, *, max_frames: int = MAX_FRAMES, sample_budget: int = SAMPLE_BUDGET,
                max_agents: int | None = None) -> dict[str, Any]:
    """The JSON-ready data the replay page embeds (see the module's docstring for its format)."""
    t, q, v = check_run(run)
    f_all, n_all, d = q.shape
    if max_frames < 2 or sample_budget < 2:
        raise ValueError("max_frames and sample_budget must be at least 2")
    f_keep, n_keep = plan(f_all, n_all, max_frames, sample_budget, max_agents)
    fidx = evenly(f_all, f_keep)
    aidx = evenly(n_all, n_keep)
    metrics = dict(getattr(run, "metrics", None) or {})
    if n_keep < n_all:  # keep the AUVs the metrics name: the closest to an obstacle, the closest pair
        named = [metrics.get("min_clearance_auv")] + list(metrics.get("min_separation_pair") or [])
        extra = [int(i) for i in named if isinstance(i, (int, np.integer)) and 0 <= int(i) < n_all]
        aidx = np.unique(np.concatenate([aidx, np.asarray(extra, dtype=np.int64)]))
    track = obstacle_tracks(run, f_all, d)
    target = target_data(run)
    speed = np.linalg.norm(v[fidx][:, aidx], axis=2)
    trail_agents = min(len(aidx), MAX_TRAIL_AGENTS)

    compiled = run.scenario.compiled
    anchors, radii = compiled.obstacle_anchors(), compiled.reference_radii()
    by_view = {name: outlines(compiled, a, b) for name, (a, b) in (("xy", (0, 1)), ("xz", (0, 2)))[: 1 if d == 2 else 2]}
    views = [{name: parts[k] for name, parts in by_view.items()} for k in range(len(anchors))]
    obstacle_data = [obstacle_item(views[k], anchors[k], float(radii[k])) for k in range(len(anchors))]
    for k, item in enumerate(obstacle_data):
        if track is not None:
            item["track"] = [[round(float(c), 6) for c in row] for row in track[fidx, k]]

    raw_series = getattr(run, "series", None) or {}
    wanted = {key: np.asarray(raw_series[key], dtype=float)
              for key in ("min_clearance_m", "min_separation_m", "navigation_error_m", "slot_error_rms_m")
              if key in raw_series and len(raw_series[key]) == f_all}
    cells = swath_cells(run)
    survey = None if cells is None else survey_data(cells, t, fidx)
    if survey is not None and metrics.get("coverage_area_m2"):
        wanted["coverage_percent"] = 100.0 * cells.covered_by_frame(f_all) / metrics["coverage_area_m2"]
    st, reduced = _bucket_min(t, wanted, MAX_SERIES_POINTS)

    arrivals = list(metrics.get("arrival_time_s") or [])
    arrivals += [None] * (n_all - len(arrivals))
    coloured = len(aidx) <= MAX_COLOURED_AGENTS
    colours, dashes = (agent_colours(len(aidx)), agent_dashes(len(aidx))) if coloured else (None, None)

    notes = []
    if len(fidx) < f_all:
        notes.append(f"{len(fidx):,} of {f_all:,} recorded frames (evenly spaced, interpolated between)")
    if len(aidx) < n_all:
        notes.append(f"{len(aidx):,} of {n_all:,} AUVs drawn, evenly by index with the closest to an obstacle and "
                     "the closest pair; edges and neighbours among those drawn")
    if trail_agents < len(aidx):
        notes.append(f"trails for {trail_agents:,} of the {len(aidx):,} AUVs drawn")
    note = ("Decimated for a smooth replay: " + "; ".join(notes) + ".") if notes else ""

    scenario = getattr(run, "scenario", None)
    name = str(getattr(run, "name", None) or getattr(scenario, "name", "") or "run")
    duration = float(t[-1] - t[0])
    return _clean({
        "format": FORMAT,
        "name": name,
        "description": str(getattr(scenario, "description", "") or ""),
        "dim": d,
        "units": {"length": "m", "time": "s", "speed": "m/s"},
        "frames": {"t": _rounded(t[fidx], 9), "source_count": f_all},
        "agents": {
            "count": len(aidx),
            "source_count": n_all,
            "ids": aidx.tolist(),
            "colours": colours,
            "dashes": None if dashes is None else [list(d) for d in dashes],
            "colour": ONE_COLOUR,
            "arrival_time_s": [arrivals[i] for i in aidx],
            "trail_count": trail_agents,
        },
        "positions": {"dtype": "float32", "shape": [len(fidx), len(aidx), d], "b64": _b64(q[fidx][:, aidx])},
        "speed": {"dtype": "float32", "shape": [len(fidx), len(aidx)], "b64": _b64(speed)},
        "obstacles": obstacle_data,
        **clearance_data(compiled, q[fidx][:, aidx], views, t[fidx]),
        "target": target and {"position": [float(c) for c in target["position"]],
                              "safe_radius": float(target.get("safe_radius") or 0.0)},
        "formation_range_m": formation_range(run),
        "style": scene_colours(),
        "planned_path": None if (path := planned_path(run)) is None else [_rounded(p, 3) for p in path],
        "series": {"t": _rounded(st, 6), **{k: _rounded(val, 5) for k, val in reduced.items()}},
        "metrics": {k: metrics.get(k) for k in (
            "all_arrived", "arrived", "all_in_at_end", "in_at_end", "n_agents", "last_arrival_s", "min_clearance_m", "min_clearance_auv",
            "min_clearance_obstacle", "min_clearance_time_s", "min_separation_m", "min_separation_pair",
            "min_separation_time_s", "duration_s", "collisions", "required_separation_m", "required_clearance_m",
            "success", "mean_order", "min_connectivity", "navigation_error_mean_m", "navigation_error_max_m")}
        | {k: metrics[k] for k in ("coverage_fraction", "covered_m2", "coverage_area_m2", "gaps", "gap_m2",
                                   "slot_error_rms_m", "slot_error_max_m", "time_in_formation_fraction") if k in metrics}
        | {"collision_events": (metrics.get("collision_events") or [])[:1]},
        **({} if survey is None else {"survey": survey}),
        "extent": replay_extent(run, d),
        "playback": {"speeds": list(_SPEEDS), "default_speed": default_speed(duration),
                     "trail_s": default_trail(duration)},
        "decimation": {
            "frames": {"kept": len(fidx), "of": f_all},
            "agents": {"kept": len(aidx), "of": n_all},
            "trails": {"kept": trail_agents, "of": len(aidx)},
            "note": note,
        },
    })


def survey_data(cells: SwathCells, t: np.ndarray, fidx: np.ndarray) -> dict[str, Any]:
    """A survey's area and its coverage cells for the page (see the module's text); t: every recorded frame's time,
    fidx: the kept frames."""
    seen = np.where(cells.first == OUTSIDE, -1.0, -2.0)
    hit = (cells.first >= 0) & (cells.first != UNSEEN)
    seen[hit] = t[cells.first[hit]]
    ny, nx = cells.first.shape
    return {"polygon": cells.polygon.tolist(), "swath_m": cells.swath, "origin": cells.origin.tolist(),
            "resolution": cells.resolution, "size": [nx, ny], "seen_b64": _b64(seen),
            "covered_m2": _rounded(cells.covered_by_frame(len(t))[fidx], 3)}


def replay_extent(run: Any, d: int) -> list[list[float]]:
    """[min, max] per axis (m) of what the page draws, with the figures' margin round it
    (:func:`shoal.seeing.style.padded`): the x and y of the top view, the z of the depth view."""
    (x0, x1), (y0, y1) = padded(extent(run, 0, 1))
    out = [[x0, x1], [y0, y1]]
    if d == 3:
        out.append(list(padded(extent(run, 0, 2))[1]))
    for pair in out:
        if not (math.isfinite(pair[0]) and math.isfinite(pair[1])):
            pair[:] = [-1.0, 1.0]
        if pair[1] - pair[0] < 1e-9:
            pair[:] = [pair[0] - 1.0, pair[1] + 1.0]
    return [[float(lo), float(hi)] for lo, hi in out]


def obstacle_item(views: dict[str, list[tuple[str, Any]]], anchor: np.ndarray, radius: float) -> dict[str, Any]:
    """An obstacle as the page draws it (see the module's docstring): its anchor as written and its
    reference radius, and its outline in each view (``views``: the engine's, by view name) relative to the
    anchor."""
    relative = {}
    for name, parts in views.items():
        a, b = (0, 1) if name == "xy" else (0, 2)
        out = []
        for part, data in parts:
            if part == "circle":
                out.append({"circle": [data[0] - anchor[a], data[1] - anchor[b], data[2]]})
            elif part == "polygon":
                rel = np.asarray(data, dtype=float) - anchor[[a, b]]
                out.append({"polygon": [[round(float(x), 6), round(float(y), 6)] for x, y in rel]})
            else:
                out.append({"band": [float(data[0]), float(data[1])]})
        relative[name] = out
    return {"centre": [float(c) for c in anchor], "radius": radius, "views": relative}


def clearance_data(compiled: Any, q: np.ndarray, views: list[dict[str, list[tuple[str, Any]]]],
                   t: np.ndarray) -> dict[str, Any]:
    """``clearance`` and ``nearest`` (see the module's docstring) for kept frames q (F, N, D) at times t (F,)
    s, measured by the engine's world ``compiled`` with every obstacle where it is at that time, when some
    obstacle is not round (its outlines, ``views``, not each one circle); else nothing (the page measures
    to the circles itself)."""
    if all(is_round(v.values()) for v in views):
        return {}
    f, n, _ = q.shape
    best, which = np.empty((f, n)), np.empty((f, n))
    with task("clearances for the replay", f, "frames") as bar:
        for j in range(f):
            best[j], which[j] = compiled.nearest_obstacle(np.ascontiguousarray(q[j]), float(t[j]))
            bar.advance(1)
    return {"clearance": {"dtype": "float32", "shape": [f, n], "b64": _b64(best), "nearest_b64": _b64(which)}}


def default_speed(duration: float) -> float:
    """The playback speed (simulated s per real s) that plays the run in about 20 s."""
    wanted = max(duration, 1e-9) / 20.0
    return min(_SPEEDS, key=lambda s: abs(math.log(s / wanted)))



# ---- the page -------------------------------------------------------------------------------------------------


def _asset(name: str) -> str:
    return resources.files("shoal.seeing").joinpath("web", name).read_text(encoding="utf-8")


def replay_html(run: Any, **options: Any) -> str:
    """The replay page of ``run`` as one self-contained HTML document (options: see :func:`replay_data`)."""
    return page_html(replay_data(run, **options))


def page_html(data: dict[str, Any]) -> str:
    """The replay page for data made by :func:`replay_data`."""
    payload = json.dumps(data, allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")
    script, style = _asset("viewer.js"), _asset("viewer.css")
    for text, what in ((script, "viewer.js"), (style, "viewer.css")):
        if "</" in text.replace("<\\/", ""):
            raise RuntimeError(f"shoal/seeing/web/{what} must not contain '</' (it is inlined into the page)")
    page = _asset("viewer.html")
    title = f"Shoal replay: {data['name']}"
    for key, value in (("{{TITLE}}", html.escape(title)), ("/*{{STYLE}}*/", style), ("{{DATA}}", payload),
                       ("/*{{SCRIPT}}*/", script)):
        if page.count(key) != 1:
            raise RuntimeError(f"shoal/seeing/web/viewer.html must contain {key} exactly once")
        page = page.replace(key, value)
    return page




def write_replay(run: Any, path: str | os.PathLike, **options: Any) -> Path:
    """Writes the replay page of ``run`` to ``path`` (atomically) and returns the path."""
    return write_bytes(Path(path), replay_html(run, **options).encode("utf-8"))


class Replay:
    """A run's replay page. In Jupyter it shows inline (an iframe holding the page); ``save(path)``
    writes it as a file; ``html`` is the page itself."""

    def __init__(self, run: Any, height: int = 980, **options: Any):
        self.html = replay_html(run, **options)
        self.height = int(height)
        self.name = str(getattr(run, "name", "run"))

    def save(self, path: str | os.PathLike) -> Path:
        return write_bytes(Path(path), self.html.encode("utf-8"))

    def _repr_html_(self) -> str:
        return (f'<iframe title="Shoal replay: {html.escape(self.name)}" srcdoc="{html.escape(self.html, quote=True)}" '
                f'sandbox="allow-scripts" style="width: 100%; height: {self.height}px; border: 0;"></iframe>')

    def __repr__(self) -> str:
        return f"<shoal replay of {self.name!r}: {len(self.html) / 1e6:.1f} MB of HTML; save(path) writes it>"
