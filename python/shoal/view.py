"""``shoal view``: a run as one self-contained HTML file that replays it on a canvas.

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
  ``colours`` (one CSS colour per kept AUV, or ``null``: all in ``colour``), ``arrival_time_s`` (per kept
  AUV, ``null`` if it never arrived);
- ``positions``: little-endian float32, frame-major, shape (F, N, D), base64; ``speed``: float32 (F, N)
  in m/s, base64;
- ``obstacles``: ``{"type": ..., "centre": [..D], "radius": R}``: ``centre`` is the obstacle's anchor
  (a disc's centre; see :mod:`shoal.obstacles`) and ``radius`` its reference radius; a disc or sphere is
  drawn as a circle of that radius. Any other shape has ``"views"``: for each view (``"xy"``, and ``"xz"``
  in 3-D) a list of parts relative to the anchor, ``{"circle": [da, db, r]}``, ``{"polygon": [[da, db],
  ...]}`` or ``{"band": [z, up]}`` (the seabed or surface seen from the side: water on the ``up`` side of
  the height z). Optionally ``"track"``: F anchors, one per kept frame, for an obstacle that moves (the
  page draws it where the track puts it);
- ``clearance`` (only when some obstacle is not a disc): little-endian float32 (F, N), base64, each kept
  AUV's signed distance to the nearest obstacle surface (m) at each kept frame (``b64``), and the index of
  that obstacle, likewise (``nearest_b64``); the page shows these instead of measuring to circles;
- ``target``: ``{"position": [..D], "safe_radius": R}``; ``formation_range_m``: r, or ``null``;
- ``series``: ``t``, ``min_clearance``, ``min_separation`` (bucket minima of the per-frame series, so
  dips survive decimation; ``null`` where a value does not exist);
- ``metrics``: the run's summary (measured at every integration step); ``extent``: [min, max] per axis;
- ``decimation``: what was thinned, and ``note``, the sentence the page shows.

Moving obstacles: a run object with an ``obstacle_positions`` array (F, K, D) in m, one anchor per
recorded frame and obstacle (a run folder's ``obstacles.parquet``), has its obstacles drawn moving.
"""

from __future__ import annotations

import argparse
import base64
import html
import json
import math
import os
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from shoal.atomic import write_bytes
from shoal.errors import ScenarioError

HELP = "write a self-contained HTML replay of a run folder (opens in any browser, no network)"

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
#: Above this many AUVs all are drawn in one colour.
MAX_COLOURED_AGENTS = 20

FORMAT = "shoal-replay/1"
RUN_FILES = ("scenario.toml", "trajectory.parquet", "series.parquet", "metrics.json")
AXES = "xyz"
_DEFAULT_COLOUR = "#1f5fa8"
_SPEEDS = (0.1, 0.25, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0)


# ---- reading a run folder, with errors that name the file, the key and the value ----------------------------


def open_run(source: str | os.PathLike):
    """Reads a run folder written by ``shoal run`` (see :func:`shoal.io.load_run`), checking it first.

    Raises :class:`ScenarioError` naming the file, the key and the value for anything that is not a
    complete, consistent run folder.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    from shoal.io import load_run
    from shoal.scenario import Scenario

    folder = Path(source)
    if not folder.exists():
        raise ScenarioError(str(folder), None, None, "no such run folder (give a folder written by `shoal run`)")
    if not folder.is_dir():
        raise ScenarioError(str(folder), None, None, "is not a folder (give a run folder written by `shoal run`)")
    for name in RUN_FILES:
        if not (folder / name).is_file():
            raise ScenarioError(str(folder / name), None, None, "missing: not a complete run folder (written by `shoal run`)")
    scenario = Scenario.load(folder / "scenario.toml")
    n, d = scenario.n_agents, scenario.dim

    def parquet(path: Path, columns: list[str]) -> int:
        try:
            meta = pq.read_metadata(path)
            names = set(pq.read_schema(path).names)
        except (pa.ArrowException, OSError) as e:
            raise ScenarioError(str(path), None, None, f"not a readable Parquet file: {e}") from None
        for column in columns:
            if column not in names:
                raise ScenarioError(str(path), column, None, f"missing column (scenario dim = {d})")
        return meta.num_rows

    trajectory = folder / "trajectory.parquet"
    # Positions are all a replay needs: a run streamed with `--fields positions` has no v or u columns.
    rows = parquet(trajectory, ["step", "t", "agent"] + [AXES[k] for k in range(d)])
    if rows == 0:
        raise ScenarioError(str(trajectory), None, "0 rows", "has no recorded frame")
    if rows % n:
        raise ScenarioError(str(trajectory), None, f"{rows} rows", f"is not a whole number of frames of {n} AUVs (scenario.toml)")
    frames = rows // n
    series_path = folder / "series.parquet"
    series_rows = parquet(series_path, ["t"])
    if series_rows != frames:
        raise ScenarioError(str(series_path), None, f"{series_rows} rows", f"must have one row per recorded frame ({frames})")
    agent = pq.read_table(trajectory, columns=["agent"]).column("agent").to_numpy()
    expected = np.tile(np.arange(n), frames)
    if not np.array_equal(agent, expected):
        bad = int(np.argmax(agent != expected))
        raise ScenarioError(str(trajectory), f"agent (row {bad})", int(agent[bad]),
                            f"rows must be in (frame, agent) order, agent {int(expected[bad])} expected")
    metrics_path = folder / "metrics.json"
    try:
        metrics = json.loads(metrics_path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise ScenarioError(str(metrics_path), None, None, f"not valid JSON: {e}") from None
    if not isinstance(metrics, dict):
        raise ScenarioError(str(metrics_path), None, type(metrics).__name__, "must be a JSON object")
    try:
        run = load_run(folder)
    except (pa.ArrowException, OSError, ValueError, KeyError) as e:
        raise ScenarioError(str(folder), None, None, f"cannot be read as a run folder: {e}") from None
    t = np.asarray(run.t, dtype=float)
    if not np.all(np.isfinite(t)):
        bad = int(np.argmax(~np.isfinite(t)))
        raise ScenarioError(str(series_path), f"t (row {bad})", float(t[bad]), "must be finite (s)")
    if np.any(np.diff(t) < 0):
        bad = int(np.argmax(np.diff(t) < 0)) + 1
        raise ScenarioError(str(series_path), f"t (row {bad})", float(t[bad]), "times must not decrease")
    return run


def check_run(run: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t (F,) s, positions (F, N, D) m, velocities (F, N, D) m/s) of a run object, checked."""
    t = np.asarray(run.t, dtype=float).reshape(-1)
    q = np.asarray(run.positions, dtype=float)
    if q.ndim != 3 or q.shape[2] not in (2, 3) or q.shape[0] < 1 or q.shape[1] < 1:
        raise ValueError(f"run.positions must have shape (frames, AUVs, 2 or 3) with at least one of each, got {q.shape}")
    if t.shape[0] != q.shape[0]:
        raise ValueError(f"run.t has {t.shape[0]} times but run.positions has {q.shape[0]} frames")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ValueError("run.t must be finite and non-decreasing (s)")
    v = getattr(run, "velocities", None)
    v = np.zeros_like(q) if v is None else np.asarray(v, dtype=float)
    if v.shape != q.shape:
        raise ValueError(f"run.velocities has shape {v.shape}, run.positions {q.shape}")
    return t, q, v


def obstacle_tracks(run: Any, n_frames: int, dim: int) -> np.ndarray | None:
    """The run's per-frame obstacle centres (F, K, D) in m, if it has them (moving obstacles), else None."""
    track = getattr(run, "obstacle_positions", None)
    if track is None:
        return None
    track = np.asarray(track, dtype=float)
    k = len(obstacles_of(run))
    if track.shape != (n_frames, k, dim):
        raise ValueError(f"run.obstacle_positions must have shape (frames, obstacles, D) = {(n_frames, k, dim)}, "
                         f"got {track.shape}")
    return track


def obstacles_of(run: Any) -> list[dict[str, Any]]:
    return [dict(o) for o in (getattr(run, "obstacles", None) or [])]


def target_of(run: Any) -> dict[str, Any] | None:
    target = getattr(run, "target", None)
    return dict(target) if target else None


def formation_range(run: Any) -> float | None:
    """The interaction range r (m) of the run's first formation term, if it has one."""
    scenario = getattr(run, "scenario", None)
    terms = getattr(getattr(scenario, "controller", None), "terms", None) or []
    for term in terms:
        if getattr(term, "type", None) == "formation":
            return float(term.r)
    return None


def agent_colours(n: int) -> list[str] | None:
    """One CSS colour per AUV (matplotlib's tab10/tab20, as in the figures), or None above
    MAX_COLOURED_AGENTS, where all are drawn in one colour."""
    from matplotlib import colormaps
    from matplotlib.colors import to_hex

    if n > MAX_COLOURED_AGENTS:
        return None
    cmap = colormaps["tab10" if n <= 10 else "tab20"]
    return [to_hex(cmap(i)) for i in range(n)]


def _anchor(o: dict[str, Any], d: int) -> np.ndarray:
    from shoal.reference import obstacle_anchor

    return obstacle_anchor(o, d)


def obstacle_bounds(o: dict[str, Any], d: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis [lo, hi] (D,) of an obstacle as written (m); ±inf where it is unbounded (the seabed and
    surface span every x and y: NaN there, so that they do not count)."""
    kind = o.get("type", "disc")
    lo, hi = np.full(d, np.nan), np.full(d, np.nan)
    if kind == "disc":
        c = np.asarray(o["centre"], dtype=float)[:d]
        if len(c) == d:
            lo, hi = c - float(o["radius"]), c + float(o["radius"])
    elif kind == "box":
        lo, hi = np.asarray(o["min"], dtype=float), np.asarray(o["max"], dtype=float)
    elif kind in ("polygon", "wall"):
        v = np.asarray(o["vertices" if kind == "polygon" else "points"], dtype=float)
        h = 0.5 * float(o.get("thickness", 0.0))
        lo, hi = v.min(axis=0) - h, v.max(axis=0) + h
    elif kind == "pillar":
        c, r = np.asarray(o["centre"], dtype=float), float(o["radius"])
        lo = np.array([c[0] - r, c[1] - r, o.get("z_min") if o.get("z_min") is not None else -math.inf])
        hi = np.array([c[0] + r, c[1] + r, o.get("z_max") if o.get("z_max") is not None else math.inf])
    elif kind in ("seabed", "surface") and d == 3:
        lo[2] = hi[2] = -float(o.get("depth", 0.0))
    return lo, hi


def extent(q: np.ndarray, obstacles: list[dict[str, Any]], track: np.ndarray | None,
           target: dict[str, Any] | None) -> list[list[float]]:
    """[min, max] per axis (m) of every recorded position, obstacle (to its bounded extent; moving ones
    over their track) and the safe area."""
    d = q.shape[2]
    flat = q.reshape(-1, d)
    flat = flat[np.all(np.isfinite(flat), axis=1)]
    lo = list(flat.min(axis=0)) if len(flat) else [math.inf] * d
    hi = list(flat.max(axis=0)) if len(flat) else [-math.inf] * d
    boxes = []
    for k, o in enumerate(obstacles):
        b_lo, b_hi = obstacle_bounds(o, d)
        shifts = [np.zeros(d)] if track is None else list(track[:, k] - _anchor(o, d))
        boxes += [(b_lo + s, b_hi + s) for s in shifts]
    if target:
        c, r = np.asarray(target["position"], dtype=float), float(target.get("safe_radius") or 0.0)
        if len(c) >= d:
            boxes.append((c[:d] - r, c[:d] + r))
    for b_lo, b_hi in boxes:
        for a in range(d):
            if math.isfinite(b_lo[a]):
                lo[a] = min(lo[a], b_lo[a])
            if math.isfinite(b_hi[a]):
                hi[a] = max(hi[a], b_hi[a])
    out = []
    for a in range(d):
        if not (math.isfinite(lo[a]) and math.isfinite(hi[a])):
            lo[a], hi[a] = -1.0, 1.0
        if hi[a] - lo[a] < 1e-9:
            lo[a], hi[a] = lo[a] - 1.0, hi[a] + 1.0
        out.append([float(lo[a]), float(hi[a])])
    return out


# ---- the embedded data ---------------------------------------------------------------------------------------


def evenly(count: int, keep: int) -> np.ndarray:
    """``keep`` indices of ``range(count)``, evenly spread, first and last included."""
    if keep >= count:
        return np.arange(count)
    if keep <= 1:
        return np.arange(1)
    return np.unique(np.round(np.linspace(0, count - 1, keep)).astype(np.int64))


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


def _bucket_min(t: np.ndarray, series: dict[str, np.ndarray], limit: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Reduces each series to at most ``limit`` points: the minimum of each bucket of frames, at the
    bucket's first time (the series are minima over the swarm; their dips must survive)."""
    f = len(t)
    if f <= limit:
        return t, series
    starts = np.unique(np.linspace(0, f, limit, endpoint=False).astype(np.int64))
    out = {}
    for key, values in series.items():
        v = np.asarray(values, dtype=float)
        v = np.where(np.isfinite(v), v, np.nan)
        with np.errstate(invalid="ignore"):
            out[key] = np.fmin.reduceat(v, starts)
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
    obstacles = obstacles_of(run)
    track = obstacle_tracks(run, f_all, d)
    target = target_of(run)
    speed = np.linalg.norm(v[fidx][:, aidx], axis=2)
    trail_agents = min(len(aidx), MAX_TRAIL_AGENTS)

    obstacle_data = [obstacle_item(o, d) for o in obstacles]
    for k, item in enumerate(obstacle_data):
        if track is not None:
            item["track"] = [[round(float(c), 6) for c in row] for row in track[fidx, k]]

    raw_series = getattr(run, "series", None) or {}
    wanted = {key: np.asarray(raw_series[key], dtype=float) for key in ("min_clearance", "min_separation")
              if key in raw_series and len(raw_series[key]) == f_all}
    st, reduced = _bucket_min(t, wanted, MAX_SERIES_POINTS)

    arrivals = list(metrics.get("arrival_time_s") or [])
    arrivals += [None] * (n_all - len(arrivals))
    colours = agent_colours(len(aidx))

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
            "colour": _DEFAULT_COLOUR,
            "arrival_time_s": [arrivals[i] for i in aidx],
            "trail_count": trail_agents,
        },
        "positions": {"dtype": "float32", "shape": [len(fidx), len(aidx), d], "b64": _b64(q[fidx][:, aidx])},
        "speed": {"dtype": "float32", "shape": [len(fidx), len(aidx)], "b64": _b64(speed)},
        "obstacles": obstacle_data,
        **clearance_data(q[fidx][:, aidx], obstacles, None if track is None else track[fidx], t[fidx]),
        "target": target and {"position": [float(c) for c in target["position"]],
                              "safe_radius": float(target.get("safe_radius") or 0.0)},
        "formation_range_m": formation_range(run),
        "series": {"t": _rounded(st, 6), **{k: _rounded(val, 5) for k, val in reduced.items()}},
        "metrics": {k: metrics.get(k) for k in (
            "all_arrived", "arrived", "n_agents", "last_arrival_s", "min_clearance_m", "min_clearance_auv",
            "min_clearance_obstacle", "min_clearance_time_s", "min_separation_m", "min_separation_pair",
            "min_separation_time_s", "duration_s")},
        "extent": extent(q, obstacles, track, target),
        "playback": {"speeds": list(_SPEEDS), "default_speed": default_speed(duration),
                     "trail_s": default_trail(duration)},
        "decimation": {
            "frames": {"kept": len(fidx), "of": f_all},
            "agents": {"kept": len(aidx), "of": n_all},
            "trails": {"kept": trail_agents, "of": len(aidx)},
            "note": note,
        },
    })


def obstacle_item(o: dict[str, Any], d: int) -> dict[str, Any]:
    """An obstacle as the page draws it (see the module's docstring): its anchor, its reference radius and,
    unless it is a disc or sphere, its outline in each view relative to the anchor."""
    from shoal.plot import obstacle_outline
    from shoal.reference import reference_radius

    kind = o.get("type", "disc")
    anchor = _anchor(o, d)
    item: dict[str, Any] = {"type": kind, "centre": [float(c) for c in anchor], "radius": reference_radius(o)}
    if kind == "disc":
        return item
    views = {}
    for name, (a, b) in (("xy", (0, 1)), ("xz", (0, 2)))[: 1 if d == 2 else 2]:
        parts = []
        for part, data in obstacle_outline(o, a, b):
            if part == "circle":
                parts.append({"circle": [data[0] - anchor[a], data[1] - anchor[b], data[2]]})
            elif part == "polygon":
                rel = np.asarray(data, dtype=float) - anchor[[a, b]]
                parts.append({"polygon": [[round(float(x), 6), round(float(y), 6)] for x, y in rel]})
            else:
                parts.append({"band": [float(data[0]), float(data[1])]})
        views[name] = parts
    item["views"] = views
    return item


def clearance_data(q: np.ndarray, obstacles: list[dict[str, Any]], track: np.ndarray | None,
                   t: np.ndarray) -> dict[str, Any]:
    """``clearance`` and ``nearest`` (see the module's docstring) for kept frames q (F, N, D) at times t (F,)
    s, when some obstacle is not a disc; else nothing (the page measures to the circles itself)."""
    from shoal.reference import closest, obstacle_at

    if all(o.get("type", "disc") == "disc" for o in obstacles) or not obstacles:
        return {}
    f, n, d = q.shape
    best = np.full((f, n), np.inf)
    which = np.zeros((f, n))
    for k, o in enumerate(obstacles):
        if track is None:
            delta = closest(q.reshape(-1, d), o)[0].reshape(f, n)
        else:  # where the obstacle is at each kept frame
            delta = np.stack([closest(q[j], obstacle_at(o, float(t[j]), d))[0] for j in range(f)])
        closer = delta < best
        best = np.where(closer, delta, best)
        which = np.where(closer, k, which)
    return {"clearance": {"dtype": "float32", "shape": [f, n], "b64": _b64(best), "nearest_b64": _b64(which)}}


def default_speed(duration: float) -> float:
    """The playback speed (simulated s per real s) that plays the run in about 20 s."""
    wanted = max(duration, 1e-9) / 20.0
    return min(_SPEEDS, key=lambda s: abs(math.log(s / wanted)))


def default_trail(duration: float) -> float:
    """Default trail length (s): a tenth of the run, rounded to one significant figure."""
    if duration <= 0:
        return 0.0
    x = duration / 10.0
    p = 10.0 ** math.floor(math.log10(x))
    return float(round(x / p) * p)


# ---- the page -------------------------------------------------------------------------------------------------


def _asset(name: str) -> str:
    return resources.files("shoal").joinpath("web", name).read_text(encoding="utf-8")


def replay_html(run: Any, **options: Any) -> str:
    """The replay page of ``run`` as one self-contained HTML document (options: see :func:`replay_data`)."""
    return page_html(replay_data(run, **options))


def page_html(data: dict[str, Any]) -> str:
    """The replay page for data made by :func:`replay_data`."""
    payload = json.dumps(data, allow_nan=False, separators=(",", ":")).replace("<", "\\u003c")
    script, style = _asset("viewer.js"), _asset("viewer.css")
    for text, what in ((script, "viewer.js"), (style, "viewer.css")):
        if "</" in text.replace("<\\/", ""):
            raise RuntimeError(f"shoal/web/{what} must not contain '</' (it is inlined into the page)")
    page = _asset("viewer.html")
    title = f"Shoal replay: {data['name']}"
    for key, value in (("{{TITLE}}", html.escape(title)), ("/*{{STYLE}}*/", style), ("{{DATA}}", payload),
                       ("/*{{SCRIPT}}*/", script)):
        if page.count(key) != 1:
            raise RuntimeError(f"shoal/web/viewer.html must contain {key} exactly once")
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


# ---- the command line ----------------------------------------------------------------------------------------


def _count(minimum: int):
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"{value} is less than {minimum}")
        return value

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", metavar="RUN", help="a run folder written by `shoal run`")
    parser.add_argument("--out", metavar="FILE", help="the HTML file to write (default: RUN/view.html)")
    parser.add_argument("--max-frames", type=_count(2), default=MAX_FRAMES, metavar="N",
                        help=f"embed at most N recorded frames, evenly spaced (default: {MAX_FRAMES})")
    parser.add_argument("--max-agents", type=_count(1), default=None, metavar="N",
                        help=f"draw at most N AUVs (default: as many as fit in {SAMPLE_BUDGET:,} agent-frames)")


def run(args: argparse.Namespace, console) -> int:
    out = Path(args.out) if args.out else Path(args.run) / "view.html"
    if out.suffix.lower() not in (".html", ".htm"):
        raise ScenarioError("--out", None, str(out), "must end in .html")
    if out.is_dir():
        raise ScenarioError("--out", None, str(out), "is a folder; give the HTML file to write")
    recorded = open_run(args.run)
    data = replay_data(recorded, max_frames=args.max_frames, max_agents=args.max_agents)
    page = page_html(data)
    write_bytes(out, page.encode("utf-8"))
    console.print(f"[green]wrote[/green] {out} ({len(page) / 1e6:.1f} MB)")
    if data["decimation"]["note"]:
        console.print(data["decimation"]["note"])
    return 0
