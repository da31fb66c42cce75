"""Run folders on disk, written so that nothing half-done is ever left in place.

A run folder holds ``trajectory.parquet`` (one row per recorded frame and agent: ``step``, ``t`` s,
``agent``, ``x``, ``y`` [, ``z``] m, ``vx``, ``vy`` [, ``vz``] m/s, ``ux``, ``uy`` [, ``uz``] m/s²),
``series.parquet`` (one row per frame: swarm-wide measures), ``metrics.json``, ``scenario.toml`` (fully
resolved) and the figures ``tracks`` and ``xy`` as PNG and SVG. The folder is built under a temporary
name beside its destination and renamed into place only when complete.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

if TYPE_CHECKING:
    from shoal.run import Run

AXES = "xyz"


@contextlib.contextmanager
def atomic_directory(destination: Path) -> Iterator[Path]:
    """Yields an empty temporary folder that replaces ``destination`` if the block succeeds; on error it
    is removed and ``destination`` is left as it was."""
    destination.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{destination.name}.", suffix=".partial", dir=destination.parent))
    umask = os.umask(0)
    os.umask(umask)
    staging.chmod(0o777 & ~umask)  # mkdtemp makes it private; a run folder is as readable as any other
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    old = None
    if destination.exists():
        old = destination.with_name(f".{destination.name}.{os.getpid()}.old")
        destination.rename(old)
    staging.rename(destination)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def atomic_write_text(path: Path, text: str) -> None:
    """Writes ``text`` to a temporary file beside ``path`` and renames it into place."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def trajectory_table(run: Run) -> pa.Table:
    """The recorded frames as a long table, one row per (frame, agent)."""
    f, n, d = run.positions.shape
    columns: dict[str, Any] = {
        "step": np.repeat(run.step.astype(np.int64), n),
        "t": np.repeat(run.t, n),
        "agent": np.tile(np.arange(n, dtype=np.int32), f),
    }
    for prefix, data in (("", run.positions), ("v", run.velocities), ("u", run.controls)):
        for k in range(d):
            columns[f"{prefix}{AXES[k]}"] = data[:, :, k].reshape(-1)
    return pa.table(columns)


def series_table(run: Run) -> pa.Table:
    return pa.table({"t": run.t, **{key: np.asarray(value) for key, value in run.series.items()}})


def save_run(run: Run, destination: Path, figures: bool = True) -> Path:
    """Writes the run folder at ``destination`` (replacing any previous one, atomically)."""
    with atomic_directory(destination) as folder:
        pq.write_table(trajectory_table(run), folder / "trajectory.parquet", compression="zstd")
        pq.write_table(series_table(run), folder / "series.parquet", compression="zstd")
        (folder / "metrics.json").write_text(json.dumps(run.metrics, indent=2) + "\n", encoding="utf-8")
        (folder / "scenario.toml").write_text(run.scenario.to_toml(), encoding="utf-8")
        if figures:
            from shoal.plot import save_figure, tracks_figure, xy_figure

            save_figure(tracks_figure(run), folder / "tracks")
            save_figure(xy_figure(run), folder / "xy")
    return destination


def load_run(folder: str | Path) -> Run:
    """Reads a run folder written by :func:`save_run`."""
    from shoal.run import Run
    from shoal.scenario import Scenario

    folder = Path(folder)
    scenario = Scenario.load(folder / "scenario.toml")
    table = pq.read_table(folder / "trajectory.parquet").to_pydict()
    n = scenario.n_agents
    d = scenario.dim
    f = len(table["t"]) // n

    def stack(prefix: str) -> np.ndarray:
        return np.stack([np.asarray(table[f"{prefix}{AXES[k]}"]).reshape(f, n) for k in range(d)], axis=-1)

    series = pq.read_table(folder / "series.parquet").to_pydict()
    t = np.asarray(series.pop("t"))
    return Run(
        scenario=scenario,
        t=t,
        positions=stack(""),
        velocities=stack("v"),
        controls=stack("u"),
        series={key: np.asarray(value) for key, value in series.items()},
        metrics=json.loads((folder / "metrics.json").read_text(encoding="utf-8")),
        step=np.asarray(table["step"]).reshape(f, n)[:, 0].astype(np.uint64),
    )
