"""``shoal animate``: an animation of a run, as MP4 or GIF.

Each frame shows the obstacles and the safe area to scale, the target, every AUV with a fading trail of
where it was over the last ``trail`` seconds, and the time. A 3-D run shows a top view (x-y) and a depth
view (x-z) side by side. Built with :mod:`matplotlib.animation`; MP4 (H.264) is encoded by the ffmpeg
that the imageio-ffmpeg package ships inside its wheel, GIF by Pillow.

Animation frames are evenly spaced recorded frames: ``frames`` of them, or every recorded frame if the
run has fewer. Obstacles of every shape are drawn to scale as each view sees them (the seabed and surface
as bands in the depth view); they move if the run object has ``obstacle_positions`` (F, K, D) in m.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from shoal.atomic import atomic_path
from shoal.errors import ScenarioError

HELP = "write an animation of a run folder (MP4, or GIF)"

#: Animation frames by default.
DEFAULT_FRAMES = 200
#: Frames per second by default.
DEFAULT_FPS = 20
#: Trails are drawn for at most this many AUVs (an even subset).
MAX_TRAIL_AGENTS = 300
#: At most this many points along each trail.
TRAIL_POINTS = 40
FORMATS = ("mp4", "gif")

_OBSTACLE_FACE = "0.72"
_OBSTACLE_EDGE = "0.35"
_SEABED_FACE = "#d9c7a0"
_SURFACE_FACE = "#dbe9f5"
_TARGET_COLOUR = "#f2b600"


def mp4_available() -> bool:
    """Whether MP4 can be written: imageio-ffmpeg, which ships its own ffmpeg, is installed."""
    try:
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return False
    return True


def default_trail(duration: float) -> float:
    """A tenth of the run (s), to one significant figure."""
    from shoal.view import default_trail as trail

    return trail(duration)


class RunAnimation:
    """The animated figure of a run; ``save(path)`` renders it with :class:`matplotlib.animation.FuncAnimation`.

    ``indices`` are the recorded frames shown, one per animation frame; ``update(k)`` draws animation
    frame k. Artists carry ``gid`` tags: ``agents``, ``trails``, ``obstacle:<k>``, ``safe-area``,
    ``target`` (one of each per panel) and ``time``.
    """

    def __init__(self, run: Any, *, frames: int = DEFAULT_FRAMES, trail: float | None = None, dpi: int = 100):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.colors import to_rgba
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Polygon, Rectangle

        from shoal.plot import obstacle_outline
        from shoal.reference import obstacle_anchor
        from shoal.view import agent_colours, check_run, evenly, extent, obstacle_tracks, obstacles_of, target_of

        if frames < 1:
            raise ValueError(f"frames must be at least 1, got {frames}")
        self.t, self.q, _ = check_run(run)
        f_all, n, d = self.q.shape
        self.dim = d
        self.indices = evenly(f_all, frames)
        duration = float(self.t[-1] - self.t[0])
        self.trail = default_trail(duration) if trail is None else float(trail)
        if not (math.isfinite(self.trail) and self.trail >= 0):
            raise ValueError(f"trail must be a finite number of seconds ≥ 0, got {trail}")
        self.obstacles = obstacles_of(run)
        self.track = obstacle_tracks(run, f_all, d)
        target = target_of(run)
        series = getattr(run, "series", None) or {}
        self.arrived = np.asarray(series["arrived"]) if "arrived" in series and len(series["arrived"]) == f_all else None
        self.name = str(getattr(run, "name", "") or "run")

        colours = agent_colours(n)
        rgba = np.array([to_rgba(c) for c in colours]) if colours else np.tile(to_rgba("#1f5fa8"), (n, 1))
        self.trail_agents = evenly(n, MAX_TRAIL_AGENTS)
        self.trail_rgba = rgba[self.trail_agents]
        size = 36.0 if n <= 12 else 14.0 if n <= 100 else 4.0 if n <= 2000 else 1.0

        views = [(0, 1, "top view (x–y)" if d == 3 else None)] + ([(0, 2, "depth view (x–z)")] if d == 3 else [])
        ext = extent(self.q, self.obstacles, self.track, target)
        width = 6.4 if d == 2 else 11.6
        fig = Figure(figsize=(width, 6.0), dpi=dpi, layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(1, len(views), squeeze=False)[0]
        self.fig, self.axes, self.views = fig, list(axes), views
        self.scatters, self.trails, self.circles = [], [], []
        labels = "xyz"
        # Where each obstacle is written relative to its track (its anchor), to move its outline rigidly.
        anchors = np.array([obstacle_anchor(o, d) for o in self.obstacles]).reshape(-1, d)
        self.shifts = None if self.track is None else self.track - anchors[None]
        for ax, (a, b, title) in zip(axes, views):
            for k, o in enumerate(self.obstacles):
                for part, data in obstacle_outline(o, a, b):
                    style = dict(facecolor=_OBSTACLE_FACE, edgecolor=_OBSTACLE_EDGE, linewidth=0.8, zorder=1,
                                 gid=f"obstacle:{k}")
                    if part == "circle":
                        base = np.array(data[:2])
                        patch = Circle(tuple(base), data[2], **style)
                    elif part == "polygon":
                        base = np.asarray(data, dtype=float)
                        patch = Polygon(base, closed=True, **style)
                    else:  # the seabed or surface seen from the side: a band across the view
                        z, up = data
                        lo, hi = (z - 1e5, z) if up > 0 else (z, z + 1e5)
                        ax.add_patch(Rectangle((0.0, lo), 1.0, hi - lo, transform=ax.get_yaxis_transform(),
                                               **{**style, "zorder": 0.5, "facecolor": _SEABED_FACE if up > 0
                                                  else _SURFACE_FACE}))
                        continue
                    ax.add_patch(patch)
                    self.circles.append((patch, base, part == "polygon", k, a, b))
            if target:
                g = target["position"]
                if target.get("safe_radius"):
                    ax.add_patch(Circle((g[a], g[b]), float(target["safe_radius"]), fill=False, edgecolor="0.15",
                                        linestyle=(0, (4, 3)), linewidth=1.0, zorder=2, gid="safe-area"))
                ax.scatter([g[a]], [g[b]], s=170, marker="*", c=_TARGET_COLOUR, edgecolors="black",
                           linewidths=0.7, zorder=6, gid="target")
            lines = LineCollection([], linewidths=1.3 if n <= 100 else 0.6, zorder=3, gid="trails",
                                   capstyle="round")
            ax.add_collection(lines)
            self.trails.append((lines, a, b))
            self.scatters.append((ax.scatter(self.q[0, :, a], self.q[0, :, b], s=size, c=rgba, zorder=5,
                                             edgecolors="black" if n <= 100 else "none",
                                             linewidths=0.5, gid="agents"), a, b))
            pad = 0.05 * max(ext[a][1] - ext[a][0], ext[b][1] - ext[b][0])
            ax.set_xlim(ext[a][0] - pad, ext[a][1] + pad)
            ax.set_ylim(ext[b][0] - pad, ext[b][1] + pad)
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlabel(f"{labels[a]} (m)")
            ax.set_ylabel(f"{labels[b]} (m)")
            ax.tick_params(direction="in", top=True, right=True)
            ax.grid(True, color="0.92", linewidth=0.6, zorder=0)
            ax.set_axisbelow(True)
            if title:
                ax.set_title(title, fontsize=10)
        fig.suptitle(f"{self.name}: {n:,} AUV{'s' if n != 1 else ''}", fontsize=12)
        self.time_text = axes[0].text(0.02, 0.97, "", transform=axes[0].transAxes, ha="left", va="top", fontsize=11,
                                      family="monospace", gid="time", zorder=8,
                                      bbox=dict(facecolor="white", edgecolor="0.8", alpha=0.85, boxstyle="round,pad=0.3"))
        foot = ["obstacles and safe area to scale"]
        if self.trail > 0:
            foot.append(f"trails: the last {self.trail:g} s")
            if len(self.trail_agents) < n:
                foot.append(f"trails for {len(self.trail_agents):,} of {n:,} AUVs")
        fig.text(0.01, 0.005, "; ".join(foot), fontsize=7.5, color="0.35", ha="left", va="bottom")
        self.update(0)
        fig.canvas.draw()  # lay out once, then freeze the layout so that nothing moves between frames
        fig.set_layout_engine("none")

    @property
    def frame_count(self) -> int:
        return len(self.indices)

    def update(self, k: int) -> list:
        f = int(self.indices[k])
        t = float(self.t[f])
        pos = self.q[f]
        for scatter, a, b in self.scatters:
            scatter.set_offsets(pos[:, [a, b]])
        for patch, base, polygon, j, a, b in self.circles:
            if self.shifts is not None:
                shift = np.array([self.shifts[f, j, a], self.shifts[f, j, b]])
                if polygon:
                    patch.set_xy(base + shift)
                else:
                    patch.set_center(tuple(base + shift))
        lo = int(np.searchsorted(self.t, t - self.trail, side="left"))
        frames = np.unique(np.round(np.linspace(lo, f, min(TRAIL_POINTS, f - lo + 1))).astype(np.int64))
        for lines, a, b in self.trails:
            if self.trail <= 0 or len(frames) < 2:
                lines.set_segments([])
                continue
            pts = self.q[frames][:, self.trail_agents][:, :, [a, b]]  # (P, M, 2)
            segs = np.stack([pts[:-1], pts[1:]], axis=2)  # (P-1, M, 2, 2)
            age = (np.arange(1, len(frames)) / (len(frames) - 1))[:, None]  # oldest → 1/(P-1), newest → 1
            colours = np.broadcast_to(self.trail_rgba, (len(frames) - 1,) + self.trail_rgba.shape).copy()
            colours[..., 3] = 0.05 + 0.8 * np.broadcast_to(age, colours.shape[:2])
            lines.set_segments(segs.reshape(-1, 2, 2))
            lines.set_color(colours.reshape(-1, 4))
        label = f"t = {t:7.1f} s"
        if self.arrived is not None:
            label += f"   arrived {int(self.arrived[f])}/{self.q.shape[1]}"
        self.time_text.set_text(label)
        return []

    def save(self, path: str | os.PathLike, fmt: str | None = None, fps: int = DEFAULT_FPS, progress=None) -> Path:
        """Writes the animation to ``path`` (MP4 or GIF, from ``fmt`` or the suffix) atomically."""
        from matplotlib import rc_context
        from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

        path = Path(path)
        fmt = (fmt or path.suffix.lstrip(".")).lower()
        if fmt not in FORMATS:
            raise ValueError(f"unknown animation format {fmt!r}; choose from {', '.join(FORMATS)}")
        rc: dict[str, Any] = {}
        if fmt == "mp4":
            if not mp4_available():
                raise RuntimeError("MP4 needs the imageio-ffmpeg package (pip install imageio-ffmpeg); or write a GIF")
            import imageio_ffmpeg

            rc["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
            writer = FFMpegWriter(fps=fps, codec="h264", extra_args=["-pix_fmt", "yuv420p", "-crf", "20",
                                                                     "-movflags", "+faststart"])
        else:
            writer = PillowWriter(fps=fps)
        with atomic_path(path) as tmp:
            animation = FuncAnimation(self.fig, self.update, frames=self.frame_count, blit=False, repeat=False,
                                      cache_frame_data=False)
            # Each frame is drawn by the writer's savefig; FuncAnimation's own draw_idle after each update
            # would draw it a second time for no one, so it is skipped while saving.
            canvas = self.fig.canvas
            canvas.draw_idle = lambda *args, **kwargs: None
            try:
                with rc_context(rc):
                    animation.save(tmp, writer=writer, dpi=self.fig.dpi, progress_callback=progress)
            finally:
                del canvas.draw_idle
        return path


def animate(run: Any, path: str | os.PathLike, *, fmt: str | None = None, frames: int = DEFAULT_FRAMES,
            fps: int = DEFAULT_FPS, trail: float | None = None, dpi: int = 100, progress=None) -> Path:
    """Writes an animation of ``run`` (a :class:`shoal.Run`) to ``path``: MP4 or GIF, from ``fmt`` or the
    suffix. ``frames``: animation frames (evenly spaced recorded frames); ``fps``: frames per second;
    ``trail``: trail length in s (default: a tenth of the run); ``dpi``: pixels per inch of the 6-inch-high
    figure."""
    return RunAnimation(run, frames=frames, trail=trail, dpi=dpi).save(path, fmt=fmt, fps=fps, progress=progress)


# ---- the command line ----------------------------------------------------------------------------------------


def _number(kind, minimum, maximum=None, name="value"):
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {'whole ' if kind is int else ''}number") from None
        if not math.isfinite(value) or value < minimum or (maximum is not None and value > maximum):
            bound = f"at least {minimum}" if maximum is None else f"from {minimum} to {maximum}"
            raise argparse.ArgumentTypeError(f"{text} is not {bound}")
        return value

    return parse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run", metavar="RUN", help="a run folder written by `shoal run`")
    kind = parser.add_mutually_exclusive_group()
    kind.add_argument("--mp4", dest="fmt", action="store_const", const="mp4",
                      help="write MP4 (H.264, with the ffmpeg of imageio-ffmpeg); the default when it is installed")
    kind.add_argument("--gif", dest="fmt", action="store_const", const="gif", help="write an animated GIF")
    parser.add_argument("--out", metavar="FILE", help="the file to write (default: RUN/animation.mp4 or .gif)")
    parser.add_argument("--frames", type=_number(int, 2), default=DEFAULT_FRAMES, metavar="N",
                        help=f"animation frames, evenly spaced recorded frames (default: {DEFAULT_FRAMES})")
    parser.add_argument("--fps", type=_number(int, 1, 100), default=DEFAULT_FPS, metavar="N",
                        help=f"frames per second (default: {DEFAULT_FPS})")
    parser.add_argument("--trail", type=_number(float, 0.0), default=None, metavar="SECONDS",
                        help="trail length in simulated seconds (default: a tenth of the run)")
    parser.add_argument("--dpi", type=_number(int, 20, 600), default=100, metavar="N",
                        help="resolution: pixels per inch of the 6-inch-high figure (default: 100)")


def run(args: argparse.Namespace, console) -> int:
    from shoal.view import open_run

    fmt = args.fmt
    if args.out:
        out = Path(args.out)
        suffix = out.suffix.lower().lstrip(".")
        if suffix not in FORMATS:
            raise ScenarioError("--out", None, str(out), "must end in .mp4 or .gif")
        if fmt and fmt != suffix:
            raise ScenarioError("--out", None, str(out), f"does not end in .{fmt} (--{fmt} was given)")
        fmt = suffix
    else:
        fmt = fmt or ("mp4" if mp4_available() else "gif")
        out = Path(args.run) / f"animation.{fmt}"
    if out.is_dir():
        raise ScenarioError("--out", None, str(out), "is a folder; give the file to write")
    if fmt == "mp4" and not mp4_available():
        raise ScenarioError("--mp4", None, None, "needs the imageio-ffmpeg package, which brings its own ffmpeg "
                            "(pip install imageio-ffmpeg); or use --gif")
    if fmt == "gif" and not args.fmt and not args.out:
        console.print("imageio-ffmpeg is not installed: writing a GIF")
    recorded = open_run(args.run)
    scene = RunAnimation(recorded, frames=args.frames, trail=args.trail, dpi=args.dpi)
    with console.status(f"rendering {scene.frame_count} frames") as status:
        def progress(i: int, n: int) -> None:
            status.update(f"rendering frame {i + 1} of {n}")

        scene.save(out, fmt=fmt, fps=args.fps, progress=progress)
    console.print(f"[green]wrote[/green] {out} ({scene.frame_count} frames at {args.fps} fps, "
                  f"{out.stat().st_size / 1e6:.1f} MB)")
    return 0
