"""Run folders on disk, written so that nothing half-done is ever left in place.

A run folder holds ``trajectory.parquet`` (one row per recorded frame and agent: ``step``, ``t`` s,
``agent``, ``x``, ``y`` [, ``z``] m, ``vx``, ``vy`` [, ``vz``] m/s, ``ux``, ``uy`` [, ``uz``] m/s²),
``series.parquet`` (one row per frame: swarm-wide measures), ``metrics.json``, ``scenario.toml`` (fully
resolved) and the figures ``tracks`` and ``xy`` as PNG and SVG; with moving obstacles also
``obstacles.parquet`` (one row per recorded frame and obstacle: ``step``, ``t`` s, ``obstacle``, ``x``,
``y`` [, ``z``] m, the obstacle's anchor). The folder is built under a temporary name beside its
destination and renamed into place only when complete.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from shoal.atomic import atomic_directory

if TYPE_CHECKING:
    from shoal.run import Run
    from shoal.scenario import Scenario

AXES = "xyz"


#: Recordable fields and their column prefixes: x, y, z; vx, vy, vz; ux, uy, uz.
FIELDS = {"positions": "", "velocities": "v", "controls": "u"}
#: Frames are streamed to the trajectory in chunks of about this many bytes of state.
CHUNK_BYTES = 128 * 2**20


def frames_table(step: np.ndarray, t: np.ndarray, arrays: dict[str, np.ndarray], agents: np.ndarray | None = None) -> pa.Table:
    """Frames as a long table, one row per (frame, agent). ``arrays`` maps a field of FIELDS to its
    (F, N, D) array; ``agents`` (N,) are the agent ids (default 0..N-1)."""
    first = next(iter(arrays.values()))
    f, n, d = first.shape
    ids = np.arange(n, dtype=np.int32) if agents is None else np.asarray(agents, dtype=np.int32)
    columns: dict[str, Any] = {
        "step": np.repeat(np.asarray(step, dtype=np.int64), n),
        "t": np.repeat(t, n),
        "agent": np.tile(ids, f),
    }
    for name, data in arrays.items():
        for k in range(d):
            columns[f"{FIELDS[name]}{AXES[k]}"] = data[:, :, k].reshape(-1)
    return pa.table(columns)


def obstacles_table(step: np.ndarray, t: np.ndarray, anchors: np.ndarray) -> pa.Table:
    """Obstacle anchors (F, M, D) in m as a long table, one row per (frame, obstacle)."""
    f, m, d = anchors.shape
    columns: dict[str, Any] = {
        "step": np.repeat(np.asarray(step, dtype=np.int64), m),
        "t": np.repeat(np.asarray(t, dtype=float), m),
        "obstacle": np.tile(np.arange(m, dtype=np.int32), f),
    }
    for k in range(d):
        columns[AXES[k]] = anchors[:, :, k].reshape(-1)
    return pa.table(columns)


def _recorded(run: Run) -> dict[str, np.ndarray]:
    return {name: getattr(run, name) for name in FIELDS if getattr(run, name) is not None}


def trajectory_table(run: Run) -> pa.Table:
    """The recorded frames of an in-memory run as a long table."""
    return frames_table(run.step, run.t, _recorded(run), run.agents)


def series_table(t: np.ndarray, series: dict[str, np.ndarray]) -> pa.Table:
    return pa.table({"t": t, **{key: np.asarray(value) for key, value in series.items()}})


def _write_summary(folder: Path, run: Run, figures: bool) -> None:
    """Everything but the trajectory: series, metrics, resolved scenario, figures."""
    pq.write_table(series_table(run.t, run.series), folder / "series.parquet", compression="zstd")
    (folder / "metrics.json").write_text(json.dumps(run.metrics, indent=2) + "\n", encoding="utf-8")
    (folder / "scenario.toml").write_text(run.scenario.to_toml(), encoding="utf-8")
    if figures:
        from shoal.plot import save_figure, tracks_figure, xy_figure

        save_figure(tracks_figure(run), folder / "tracks")
        save_figure(xy_figure(run), folder / "xy")


def save_run(run: Run, destination: Path, figures: bool = True) -> Path:
    """Writes the run folder of an in-memory run at ``destination`` (replacing any previous one, atomically)."""
    with atomic_directory(destination) as folder:
        pq.write_table(trajectory_table(run), folder / "trajectory.parquet", compression="zstd")
        if run.obstacle_positions is not None:
            table = obstacles_table(run.step, run.t, run.obstacle_positions)
            pq.write_table(table, folder / "obstacles.parquet", compression="zstd")
        _write_summary(folder, run, figures)
    return destination


def stream_run(
    scenario: Scenario,
    destination: Path,
    *,
    threads: int | None = None,
    fields: tuple[str, ...] = tuple(FIELDS),
    figures: bool = True,
    max_plotted_agents: int = 1000,
) -> Run:
    """Runs ``scenario`` and writes its run folder at ``destination``, streaming the trajectory to
    Parquet in row groups as the simulation advances, so memory is bounded by one chunk of frames
    (about CHUNK_BYTES) and the trajectory read back for the figures, not by the run's length.

    Returns the run with every metric and the trajectory of at most ``max_plotted_agents`` AUVs
    (evenly spaced ids, ``run.agents``), read back for the figures.
    """
    from shoal import _core
    from shoal.metrics import summarize
    from shoal.run import split_metrics

    unknown = set(fields) - set(FIELDS)
    if unknown or not fields:
        raise ValueError(f"fields must be a non-empty subset of {sorted(FIELDS)}, got {sorted(fields)}")
    q, p = scenario.initial_state()
    n, d = q.shape
    every = scenario.integrator.record_every
    frame_bytes = n * d * 8 * len(fields)
    chunk_steps = max(1, CHUNK_BYTES // frame_bytes) * every
    keys = {"positions": "q", "velocities": "p", "controls": "u"}
    with atomic_directory(destination) as folder:
        sim = _core.Simulation(scenario.world_json(), q, p)
        writer = obstacle_writer = None
        try:
            remaining = scenario.integrator.steps
            while remaining > 0:
                k = min(chunk_steps, remaining)
                frames = sim.advance(k, every, threads)
                remaining -= k
                if len(frames["t"]):
                    table = frames_table(frames["step"], frames["t"], {f: frames[keys[f]] for f in fields})
                    if writer is None:
                        writer = pq.ParquetWriter(folder / "trajectory.parquet", table.schema, compression="zstd")
                    writer.write_table(table)
                if len(frames["t"]) and "obstacles" in frames:
                    table = obstacles_table(frames["step"], frames["t"], frames["obstacles"])
                    if obstacle_writer is None:
                        obstacle_writer = pq.ParquetWriter(folder / "obstacles.parquet", table.schema, compression="zstd")
                    obstacle_writer.write_table(table)
        finally:
            for w in (writer, obstacle_writer):
                if w is not None:
                    w.close()
        raw = sim.metrics()
        run = read_trajectory(folder, scenario, max_agents=max_plotted_agents)
        run.series, run.metrics = split_metrics(raw)[1], summarize(scenario, raw)
        _write_summary(folder, run, figures)
    return run


def read_trajectory(folder: Path, scenario: Scenario, max_agents: int | None = None) -> Run:
    """The trajectory of a run folder as a Run without metrics; at most ``max_agents`` evenly spaced AUVs."""
    import pyarrow.compute as pc

    from shoal.run import Run

    n, d = scenario.n_agents, scenario.dim
    path = folder / "trajectory.parquet"
    ids = np.arange(n)
    if max_agents is not None and n > max_agents:
        ids = np.linspace(0, n - 1, max_agents).round().astype(np.int64)
        # Batch by batch, so only the chosen AUVs' rows are ever held in memory.
        keep = pa.array(ids, type=pa.int32())
        parquet = pq.ParquetFile(path)
        batches = [b.filter(pc.is_in(b["agent"], value_set=keep)) for b in parquet.iter_batches()]
        table = pa.Table.from_batches(batches, schema=parquet.schema_arrow)
    else:
        table = pq.read_table(path)
    m = len(ids)
    f = table.num_rows // m
    names = set(table.column_names)
    columns = {name: table[name].to_numpy() for name in names}

    def stack(prefix: str) -> np.ndarray | None:
        if f"{prefix}x" not in names:
            return None
        return np.stack([columns[f"{prefix}{AXES[k]}"].reshape(f, m) for k in range(d)], axis=-1)

    return Run(
        scenario=scenario,
        t=columns["t"].reshape(f, m)[:, 0],
        positions=stack(""),
        velocities=stack("v"),
        controls=stack("u"),
        series={},
        metrics={},
        step=columns["step"].reshape(f, m)[:, 0].astype(np.uint64),
        agents=None if m == n else ids,
        obstacle_positions=read_obstacle_positions(folder, len(scenario.obstacles), d),
    )


def read_obstacle_positions(folder: Path, m: int, d: int) -> np.ndarray | None:
    """The obstacle anchors (F, M, D) in m of a run folder's ``obstacles.parquet``, None without one."""
    path = folder / "obstacles.parquet"
    if not path.exists():
        return None
    table = pq.read_table(path)
    f = table.num_rows // max(m, 1)
    return np.stack([table[AXES[k]].to_numpy().reshape(f, m) for k in range(d)], axis=-1)


def load_run(folder: str | Path, max_agents: int | None = None) -> Run:
    """Reads a run folder written by :func:`save_run` or :func:`stream_run`."""
    from shoal.scenario import Scenario

    folder = Path(folder)
    scenario = Scenario.load(folder / "scenario.toml")
    run = read_trajectory(folder, scenario, max_agents)
    series = pq.read_table(folder / "series.parquet").to_pydict()
    series.pop("t")
    run.series = {key: np.asarray(value) for key, value in series.items()}
    run.metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
    return run
