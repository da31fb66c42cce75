"""Publication-style figures for Shoal runs (the paper's Figs. 3 and 4).

All functions build :class:`matplotlib.figure.Figure` objects directly and
never touch :mod:`matplotlib.pyplot`, so they need no display, do not change
the global backend and are safe to call from several threads (each figure
gets its own Agg canvas).

The *run* argument is duck-typed.  It needs:

``t``
    (T,) sample times in seconds.
``positions``
    (T, N, D) positions in metres, D = 2 or 3 (only x and y are drawn).
``name``
    scenario name, used in titles.
``obstacles``
    list of ``{"type": "disc", "centre": [x, y], "radius": R}``.
``target``
    ``{"position": [x, y], "safe_radius": R_safe}``.
``metrics``
    dict with ``"arrival_time_s"`` (list of float or None per AUV).
``assumed`` / ``note`` (optional)
    when ``note`` is a string it is printed small at the bottom of the
    figure; when ``assumed`` is true and there is no note, a generic
    "assumed values" note is printed instead.

Artists are tagged with ``gid`` values so that callers (and the tests) can
find them: track lines are ``"track:<i>"`` (and are the only
:class:`~matplotlib.lines.Line2D` objects in a tracks panel), obstacles are
``"obstacle:<k>"``, the safe area is ``"safe-area"``, the target marker is
``"target"``, start/end marks are ``"starts"``/``"ends"`` and arrival-time
marks are ``"arrivals"``.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path
from typing import Any, Iterable, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle

from shoal.atomic import atomic_path

__all__ = [
    "tracks_figure",
    "xy_figure",
    "side_by_side_figure",
    "save_figure",
    "MAX_LEGEND_AUVS",
    "PNG_DPI",
]

#: Above this many AUVs no legend is drawn.
MAX_LEGEND_AUVS = 12
#: Resolution used for raster output.
PNG_DPI = 150

_DEFAULT_ASSUMED_NOTE = "parameters include assumed values (see docs/paper.md)"
_OBSTACLE_FACE = "0.72"
_OBSTACLE_EDGE = "0.35"
_TARGET_COLOUR = "#f2b600"
_NOTE_HEIGHT_IN = 0.24  # space reserved at the bottom for the note



# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------


def _new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)  # explicit Agg canvas: no pyplot, no global backend
    return fig


def _xy(run: Any) -> np.ndarray:
    """Return positions as a float (T, N, 2) array of x, y."""
    pos = np.asarray(run.positions, dtype=float)
    if pos.ndim != 3 or pos.shape[2] < 2:
        raise ValueError(
            f"run.positions must have shape (T, N, D) with D >= 2, got {pos.shape}"
        )
    return pos[:, :, :2]


def _times(run: Any, n_samples: int) -> np.ndarray:
    t = np.asarray(run.t, dtype=float).reshape(-1)
    if t.shape[0] != n_samples:
        raise ValueError(
            f"run.t has {t.shape[0]} samples but run.positions has {n_samples}"
        )
    return t


def _colours(n: int) -> list:
    """Distinct colours for n AUVs (qualitative for few, a colormap for many)."""
    from matplotlib import colormaps

    if n <= 10:
        cmap = colormaps["tab10"]
        return [cmap(i) for i in range(n)]
    if n <= 20:
        cmap = colormaps["tab20"]
        return [cmap(i) for i in range(n)]
    cmap = colormaps["viridis"]
    return [cmap(v) for v in np.linspace(0.0, 0.95, n)]


def _style(n: int) -> dict:
    """Line widths / marker sizes that stay readable from 1 to ~1000 AUVs."""
    if n <= MAX_LEGEND_AUVS:
        return dict(lw=1.5, alpha=1.0, start_s=42.0, end_s=22.0, arr_s=22.0)
    if n <= 100:
        return dict(lw=0.9, alpha=0.85, start_s=16.0, end_s=8.0, arr_s=8.0)
    return dict(lw=0.4, alpha=0.6, start_s=4.0, end_s=2.0, arr_s=2.0)


def _first_last_finite(xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per AUV, the first and last sample with finite x and y (NaN if none)."""
    T, N, _ = xy.shape
    ok = np.all(np.isfinite(xy), axis=2)  # (T, N)
    first = np.full((N, 2), np.nan)
    last = np.full((N, 2), np.nan)
    if T == 0:
        return first, last
    any_ok = ok.any(axis=0)
    i_first = np.argmax(ok, axis=0)
    i_last = T - 1 - np.argmax(ok[::-1], axis=0)
    cols = np.arange(N)
    first[any_ok] = xy[i_first, cols][any_ok]
    last[any_ok] = xy[i_last, cols][any_ok]
    return first, last


def _obstacle_discs(run: Any) -> list[tuple[float, float, float]]:
    discs = []
    for obs in getattr(run, "obstacles", None) or []:
        centre = obs.get("centre", obs.get("center"))
        radius = obs.get("radius")
        if centre is None or radius is None:
            continue
        discs.append((float(centre[0]), float(centre[1]), float(radius)))
    return discs


def _target(run: Any) -> tuple[np.ndarray | None, float | None]:
    target = getattr(run, "target", None)
    if not target:
        return None, None
    pos = target.get("position")
    p = None if pos is None else np.asarray(pos, dtype=float)[:2]
    r = target.get("safe_radius")
    return p, (None if r is None else float(r))


def _extent(run: Any) -> tuple[float, float, float, float]:
    """Bounding box (xmin, xmax, ymin, ymax) of tracks, obstacles and target."""
    xy = _xy(run).reshape(-1, 2)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    xs = list(xy[:, 0]) if xy.size else []
    ys = list(xy[:, 1]) if xy.size else []
    xmins, xmaxs, ymins, ymaxs = [], [], [], []
    if xs:
        xmins.append(min(xs)); xmaxs.append(max(xs))
        ymins.append(min(ys)); ymaxs.append(max(ys))
    for cx, cy, r in _obstacle_discs(run):
        xmins.append(cx - r); xmaxs.append(cx + r)
        ymins.append(cy - r); ymaxs.append(cy + r)
    p, r = _target(run)
    if p is not None:
        rr = r or 0.0
        xmins.append(p[0] - rr); xmaxs.append(p[0] + rr)
        ymins.append(p[1] - rr); ymaxs.append(p[1] + rr)
    if not xmins:
        return (-1.0, 1.0, -1.0, 1.0)
    return (min(xmins), max(xmaxs), min(ymins), max(ymaxs))


def _padded(ext: tuple[float, float, float, float], frac: float = 0.06):
    xmin, xmax, ymin, ymax = ext
    span = max(xmax - xmin, ymax - ymin, 1e-9)
    pad = frac * span
    return (xmin - pad, xmax + pad), (ymin - pad, ymax + pad)


def _union(exts: Iterable[tuple[float, float, float, float]]):
    exts = list(exts)
    return (
        min(e[0] for e in exts),
        max(e[1] for e in exts),
        min(e[2] for e in exts),
        max(e[3] for e in exts),
    )


def _note_text(run: Any) -> str | None:
    note = getattr(run, "note", None)
    if note:
        return str(note)
    if getattr(run, "assumed", False):
        return _DEFAULT_ASSUMED_NOTE
    return None


def _add_note(fig: Figure, text: str | None) -> None:
    """Print *text* small at the bottom-left, reserving room in the layout."""
    if not text:
        return
    frac = min(0.2, _NOTE_HEIGHT_IN / fig.get_figheight())
    engine = fig.get_layout_engine()
    if engine is not None and hasattr(engine, "set"):
        try:
            engine.set(rect=(0.0, frac, 1.0, 1.0 - frac))
        except TypeError:  # pragma: no cover - very old matplotlib
            pass
    fig.text(
        0.01, frac * 0.35, text, fontsize=7, color="0.35",
        ha="left", va="center", gid="note",
    )


# --------------------------------------------------------------------------
# drawing
# --------------------------------------------------------------------------


def _draw_tracks(ax: Axes, run: Any, *, set_limits: bool = True) -> list:
    """Draw one run's tracks on *ax*; return legend handles (may be empty)."""
    xy = _xy(run)
    _, n, _ = xy.shape
    colours = _colours(n)
    st = _style(n)

    # Obstacles (filled grey, to scale) and the safe area (dashed, to scale).
    for k, (cx, cy, r) in enumerate(_obstacle_discs(run)):
        ax.add_patch(Circle(
            (cx, cy), r, facecolor=_OBSTACLE_FACE, edgecolor=_OBSTACLE_EDGE,
            linewidth=0.8, zorder=1, gid=f"obstacle:{k}",
            label="obstacle" if k == 0 else "_nolegend_",
        ))
    p_target, r_safe = _target(run)
    if p_target is not None and r_safe is not None and r_safe > 0:
        ax.add_patch(Circle(
            tuple(p_target), r_safe, fill=False, edgecolor="0.15",
            linestyle=(0, (4, 3)), linewidth=1.0, zorder=2, gid="safe-area",
            label="safe area",
        ))

    # Tracks: the only Line2D artists in the panel.
    handles = []
    for i in range(n):
        (line,) = ax.plot(
            xy[:, i, 0], xy[:, i, 1], color=colours[i], lw=st["lw"],
            alpha=st["alpha"], solid_capstyle="round", zorder=3,
            label=f"AUV {i + 1}", gid=f"track:{i}",
        )
        handles.append(line)

    first, last = _first_last_finite(xy)
    ax.scatter(
        first[:, 0], first[:, 1], s=st["start_s"], facecolors="none",
        edgecolors=colours, linewidths=1.1, zorder=4, gid="starts",
        label="start",
    )
    ax.scatter(
        last[:, 0], last[:, 1], s=st["end_s"], c=colours, marker="s",
        edgecolors="black", linewidths=0.4 if n <= 100 else 0.0, zorder=5,
        gid="ends", label="end",
    )
    # Neutral legend proxies (not added to the axes, so ax.lines == tracks).
    handles.append(Line2D(
        [], [], ls="none", marker="o", ms=6.5, mfc="none", mec="0.25",
        mew=1.1, label="start",
    ))
    handles.append(Line2D(
        [], [], ls="none", marker="s", ms=4.5, mfc="0.55", mec="black",
        mew=0.4, label="end",
    ))
    if p_target is not None:
        star = ax.scatter(
            [p_target[0]], [p_target[1]], s=190, marker="*", c=_TARGET_COLOUR,
            edgecolors="black", linewidths=0.7, zorder=6, gid="target",
            label="target",
        )
        handles.append(star)
    handles += [p for p in ax.patches if p.get_label() in ("safe area", "obstacle")]

    ax.set_aspect("equal", adjustable="box")
    if set_limits:
        xlim, ylim = _padded(_extent(run))
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.tick_params(direction="in", top=True, right=True)
    ax.grid(True, color="0.9", linewidth=0.6, zorder=0)
    ax.set_axisbelow(True)
    return handles if n <= MAX_LEGEND_AUVS else []


def tracks_figure(run: Any, ax: Axes | None = None) -> Figure:
    """Fig. 3: every AUV's x-y track with obstacles, target and safe area.

    If *ax* is given the tracks are drawn into it (no note is added and its
    figure is returned); otherwise a new figure is made.
    """
    n = _xy(run).shape[1]
    own = ax is None
    if own:
        fig = _new_figure(6.4 if n <= MAX_LEGEND_AUVS else 5.4, 5.0)
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    handles = _draw_tracks(ax, run)
    name = str(getattr(run, "name", "") or "")
    ax.set_title(f"{name} ({n} AUV{'s' if n != 1 else ''})" if name else f"{n} AUVs")
    if handles:
        ax.legend(
            handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0),
            borderaxespad=0.0, fontsize=8, frameon=False, handlelength=1.6,
            scatterpoints=1,
        )
    if own:
        _add_note(fig, _note_text(run))
    return fig


def xy_figure(run: Any) -> Figure:
    """Fig. 4: x(t) and y(t) for every AUV, with arrival times marked."""
    xy = _xy(run)
    t = _times(run, xy.shape[0])
    n = xy.shape[1]
    colours = _colours(n)
    st = _style(n)
    fig = _new_figure(6.4 if n <= MAX_LEGEND_AUVS else 5.6, 5.0)
    ax_x, ax_y = fig.subplots(2, 1, sharex=True)

    metrics = getattr(run, "metrics", None) or {}
    arrivals = list(metrics.get("arrival_time_s") or [])
    arrivals += [None] * (n - len(arrivals))
    p_target, _ = _target(run)

    for k, ax in enumerate((ax_x, ax_y)):
        if p_target is not None:
            ax.axhline(
                p_target[k], color="0.3", lw=0.9, ls=(0, (4, 3)), zorder=2,
                gid="target", label="target",
            )
        for i in range(n):
            ax.plot(
                t, xy[:, i, k], color=colours[i], lw=st["lw"],
                alpha=st["alpha"], zorder=3, label=f"AUV {i + 1}",
                gid=f"track:{i}",
            )
        idx = [i for i in range(n) if arrivals[i] is not None]
        ta = np.array([float(arrivals[i]) for i in idx])
        va = np.array([np.interp(arrivals[i], t, xy[:, i, k]) for i in idx])
        ax.scatter(
            ta, va, s=st["arr_s"] * 1.3, marker="o",
            c=[colours[i] for i in idx] if idx else None,
            edgecolors="black", linewidths=0.5, zorder=5, gid="arrivals",
            label="arrival",
        )
        ax.set_ylabel(f"{'xy'[k]} (m)")
        ax.tick_params(direction="in", top=True, right=True)
        ax.grid(True, color="0.9", linewidth=0.6)
        ax.set_axisbelow(True)
        ax.margins(x=0.0)
    ax_y.set_xlabel("t (s)")
    if t.size:
        ax_y.set_xlim(float(np.nanmin(t)), float(np.nanmax(t)))

    name = str(getattr(run, "name", "") or "")
    ax_x.set_title(f"{name}: position vs time" if name else "position vs time")
    if n <= MAX_LEGEND_AUVS:
        handles = [h for h in ax_x.get_lines()]
        handles.append(Line2D(
            [], [], ls="none", marker="o", ms=5, mfc="0.55", mec="black",
            mew=0.5, label="arrival",
        ))
        ax_x.legend(
            handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
            fontsize=8, frameon=False, handlelength=1.6, scatterpoints=1,
        )
    _add_note(fig, _note_text(run))
    return fig


def side_by_side_figure(runs: Sequence[Any], titles: Sequence[str] | None = None) -> Figure:
    """Figs. 3(a)/(b): one tracks panel per run, in a row, with equal limits."""
    runs = list(runs)
    if not runs:
        raise ValueError("side_by_side_figure needs at least one run")
    if titles is not None and len(titles) != len(runs):
        raise ValueError(f"got {len(titles)} titles for {len(runs)} runs")
    ns = [_xy(r).shape[1] for r in runs]
    want_legend = max(ns) <= MAX_LEGEND_AUVS
    fig = _new_figure(4.2 * len(runs) + (1.3 if want_legend else 0.0), 4.6)
    axes = fig.subplots(1, len(runs), sharex=True, sharey=True, squeeze=False)[0]

    xlim, ylim = _padded(_union(_extent(r) for r in runs))
    best_handles: list = []
    for k, (ax, run) in enumerate(zip(axes, runs)):
        handles = _draw_tracks(ax, run, set_limits=False)
        if len(handles) > len(best_handles):
            best_handles = handles
        title = titles[k] if titles is not None else str(getattr(run, "name", "") or "")
        label = f"({chr(ord('a') + k)})" if k < 26 else f"({k + 1})"
        ax.set_title(f"{label} {title}".rstrip(), loc="left")
    axes[0].set_xlim(*xlim)
    axes[0].set_ylim(*ylim)
    for ax in axes:
        ax.label_outer()
    if want_legend and best_handles:
        fig.legend(
            handles=best_handles, loc="outside right upper", fontsize=8,
            frameon=False, handlelength=1.6, scatterpoints=1,
        )
    notes: list[str] = []
    for run in runs:
        text = getattr(run, "note", None)
        if text and str(text) not in notes:
            notes.append(str(text))
    if not notes and any(getattr(r, "assumed", False) for r in runs):
        notes.append(_DEFAULT_ASSUMED_NOTE)
    _add_note(fig, "; ".join(notes) if notes else None)
    return fig


# --------------------------------------------------------------------------
# saving
# --------------------------------------------------------------------------


def save_figure(
    fig: Figure,
    path_without_suffix: str | os.PathLike,
    formats: Sequence[str] = ("png", "svg"),
) -> list[Path]:
    """Write *fig* as ``<path>.<fmt>`` for each format, atomically.

    Every format is first rendered to a temporary file in the destination
    directory; only when all of them succeeded are they moved into place
    with :func:`os.replace`.  On failure the temporary files are removed and
    the exception propagates, so a failed save leaves nothing behind.
    PNG is written at :data:`PNG_DPI` dpi.  Returns the final paths.
    """
    if isinstance(formats, str):
        formats = (formats,)
    base = Path(path_without_suffix)
    if not base.name:
        raise ValueError(f"invalid output path: {path_without_suffix!r}")
    supported = FigureCanvasAgg(Figure()).get_supported_filetypes()
    fmts = []
    for fmt in formats:
        fmt = str(fmt).lower().lstrip(".")
        if fmt not in supported:
            raise ValueError(
                f"unsupported format {fmt!r}; choose from {sorted(supported)}"
            )
        if fmt not in fmts:
            fmts.append(fmt)
    if not fmts:
        return []

    if not base.parent.is_dir():
        raise FileNotFoundError(f"no such folder: {base.parent}")
    finals = [base.with_name(f"{base.name}.{fmt}") for fmt in fmts]
    # Every format is rendered before any is renamed into place: all of them or none.
    with contextlib.ExitStack() as stack:
        for fmt, final in zip(fmts, finals):
            tmp = stack.enter_context(atomic_path(final))
            kwargs: dict = {"format": fmt}
            if fmt in ("png", "jpg", "jpeg", "tif", "tiff", "webp", "raw", "rgba"):
                kwargs["dpi"] = PNG_DPI
            if fmt == "svg":  # reproducible output: no timestamps
                kwargs["metadata"] = {"Date": None}
            elif fmt == "pdf":
                kwargs["metadata"] = {"CreationDate": None}
            fig.savefig(tmp, **kwargs)
    return finals
