"""Run folders on disk, written so that nothing half-done is ever left in place.

A run folder holds ``trajectory.parquet`` (one row per recorded frame and agent: ``step``, ``t`` s,
``agent``, ``x``, ``y`` [, ``z``] m, ``vx``, ``vy`` [, ``vz``] m/s, ``ux``, ``uy`` [, ``uz``] m/s²),
``series.parquet`` (one row per frame: swarm-wide measures), ``metrics.json`` and ``scenario.toml``
(fully resolved); with moving obstacles also ``obstacles.parquet`` (one row per recorded frame and
obstacle: ``step``, ``t`` s, ``obstacle``, ``x``, ``y`` [, ``z``] m, the obstacle's anchor). Layers above
add their own files (the figures) through ``extras``; ``run.json`` says what made it (``schema``
"shoal.run", ``version``, ``scenario``, ``source``: the built-in, file and changes it was run from, and
``files``: every file the run wrote, with its size and SHA-256). A folder is a run folder only if its
``run.json`` is such a record. The folder is built under a temporary name beside its destination and
put in place, replacing any previous one, only when complete (:func:`shoal.files.atomic_directory`); what
the previous run did not write (a replay, an animation, an MCAP log, the user's own files, in any
subfolder, and the run's own files changed since) is carried into the new folder and never deleted.

Where ``shoal run`` writes (:func:`run_folder`): ``<out>/<name>`` if it is free (absent or empty) or holds a
run from the same source; else the first ``<out>/<name>-2``, ``<out>/<name>-3``, … that is free or holds
one, so that a run never replaces another scenario's (a scenario copied from ``shoal show paper`` keeps the
name ``paper``); ``overwrite`` replaces ``<out>/<name>`` whatever run it holds, but never what is not a run
folder. A folder holding a file the run there did not write but this one would (a ``tracks.png`` of the
user's) is treated as taken. A run that diverged is written with what was recorded until the engine
stopped it and ``metrics.json``'s ``diverged``.
"""

from __future__ import annotations

import errno
import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from shoal.errors import RunDiverged, ScenarioError
from shoal.files import atomic_directory, foreign_entries, manifest_of
from shoal.running.columns import with_units
from shoal.running.driver import Frames, drive, series_of
from shoal.running.metrics import summarize
from shoal.running.run import Run
from shoal.spec.limits import MAX_RECORDED_VALUES
from shoal.spec.scenario import Scenario

AXES = "xyz"
#: Recordable fields: the engine's name of each and the prefix of its columns (x, y, z; vx, …; ux, …).
FIELDS = {"positions": ("q", ""), "velocities": ("p", "v"), "controls": ("u", "u")}
#: The files every run folder has.
RUN_FILES = ("scenario.toml", "trajectory.parquet", "series.parquet", "metrics.json")
#: What made a run folder: {"schema": RUN_SCHEMA, "version": RUN_VERSION, "scenario": name, "source": what it
#: was run from, "files": {name: {"bytes": size, "sha256": digest}} of every file the run wrote}.
RUN_RECORD = "run.json"
RUN_SCHEMA, RUN_VERSION = "shoal.run", 1
#: Why ``shoal run`` writes beside a folder that holds a run of another source (--overwrite replaces it).
ANOTHER_RUN = "holds a run of another scenario or source"
#: The files a run may write into its folder besides what ``extras`` adds.
RUN_OUTPUTS = (*RUN_FILES, RUN_RECORD, "obstacles.parquet")

#: What a layer above adds to a run folder before it is renamed into place: ``extras(folder, run)``.
Extras = Callable[[Path, Run], Any]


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
            columns[f"{FIELDS[name][1]}{AXES[k]}"] = data[:, :, k].reshape(-1)
    return with_units(pa.table(columns))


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
    return with_units(pa.table(columns))


def series_table(step: np.ndarray, t: np.ndarray, series: dict[str, np.ndarray]) -> pa.Table:
    """The per-frame series (F,) as a table, one row per recorded frame: ``step``, ``t`` s, then each
    series under its name (the engine's, with its unit in it), units in the schema."""
    columns = {"step": np.asarray(step, dtype=np.int64), "t": t, **{key: np.asarray(value) for key, value in series.items()}}
    return with_units(pa.table(columns))


def metrics_json(metrics: dict[str, Any]) -> str:
    """``metrics.json``'s text: strict JSON (a value that is not finite is refused, never written as NaN)."""
    return json.dumps(metrics, indent=2, allow_nan=False) + "\n"


def _write_summary(folder: Path, run: Run, extras: Extras | None, source: str | None = None) -> None:
    """Everything but the trajectory: series, metrics, resolved scenario, what ``extras`` adds, and last
    the record of what made it and every file it holds (:data:`RUN_RECORD`)."""
    pq.write_table(series_table(run.step, run.t, run.series), folder / "series.parquet", compression="zstd")
    (folder / "metrics.json").write_text(metrics_json(run.metrics), encoding="utf-8")
    (folder / "scenario.toml").write_text(run.scenario.to_toml(), encoding="utf-8")
    if extras is not None:
        extras(folder, run)
    record = {"schema": RUN_SCHEMA, "version": RUN_VERSION, "scenario": run.scenario.name, "source": source,
              "files": manifest_of(folder, exclude=(RUN_RECORD,))}
    (folder / RUN_RECORD).write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")


def run_record(folder: Path) -> dict[str, Any] | None:
    """The record of the run folder ``folder`` (its ``run.json``) if Shoal wrote it: a table with the schema
    name, a version and the files of the run; None for anything else (no such file, another's, or one
    of an earlier Shoal that listed no files)."""
    folder = Path(folder)
    if not folder.is_dir() or folder.is_symlink() or (folder / RUN_RECORD).is_symlink():
        return None
    try:
        record = json.loads((folder / RUN_RECORD).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not (isinstance(record, dict) and record.get("schema") == RUN_SCHEMA and isinstance(record.get("version"), int)
            and isinstance(record.get("files"), dict)
            and all(isinstance(k, str) and isinstance(v, dict) for k, v in record["files"].items())):
        return None
    return record


def run_source(folder: Path) -> str | None:
    """What the run folder ``folder`` was run from (its record's ``source``); None if unknown."""
    record = run_record(folder)
    return record.get("source") if record is not None and isinstance(record.get("source"), str) else None


def is_run_folder(path: Path) -> bool:
    """Whether ``path`` is a run folder: one whose ``run.json`` Shoal wrote (see :func:`run_record`)."""
    return run_record(path) is not None


def foreign_files(folder: Path) -> list[str]:
    """What in the folder ``folder`` its run did not write (relative paths): files added to it since (the
    replay, the animation, an MCAP log, a user's own), and its run's files changed since; all of it for a
    folder that is not a run folder."""
    record = run_record(folder)
    return foreign_entries(Path(folder), record["files"] if record is not None else {}, RUN_RECORD)


def in_the_way(folder: Path, writes: tuple[str, ...] = RUN_OUTPUTS) -> str | None:
    """Why a run may not be written at ``folder``, or None if it may: a folder that is absent or empty,
    or a run folder none of whose other files is named like one the run writes (``writes``)."""
    folder = Path(folder)
    if not os.path.lexists(folder):
        return None
    if folder.is_symlink() or not folder.is_dir():
        return "is not a folder"
    if not any(folder.iterdir()):
        return None
    if not is_run_folder(folder):
        return "holds files and is not a run folder written by Shoal (no run.json of one)"
    clash = sorted(set(writes) & set(foreign_files(folder)))
    if clash:
        return (f"holds {', '.join(clash)}, which the run there did not write (or which changed since) and this "
                "run would write")
    return None


def _check_destination(destination: Path, writes: tuple[str, ...]) -> None:
    why = in_the_way(destination, writes)
    if why is not None:
        raise FileExistsError(errno.EEXIST, f"{why}: it is never replaced", str(destination))


def run_folder(out: Path, name: str, source: str, overwrite: bool = False,
               writes: tuple[str, ...] = RUN_OUTPUTS) -> tuple[Path, str | None]:
    """Where ``shoal run`` writes the run of scenario ``name`` run from ``source`` (see the module's
    description), and why not at ``<out>/<name>`` (None if there). ``writes``: the files the run will
    write. Raises ScenarioError when ``overwrite`` meets what is not a run folder, or a file of another
    that the run would replace."""
    first = Path(out) / name
    if overwrite:
        why = in_the_way(first, writes)
        if why is not None:
            raise ScenarioError(str(first), "--overwrite", None, f"{why}: it is never replaced (give another --out)")
        return first, None
    reason = None
    for k in range(1, 10_000):
        folder = first if k == 1 else first.with_name(f"{name}-{k}")
        why = in_the_way(folder, writes)
        if why is None and (not is_run_folder(folder) or run_source(folder) == source):
            return folder, reason
        if k == 1:
            reason = why or ANOTHER_RUN
    raise ScenarioError(str(first), None, None, "every folder name from it to -9999 is taken: give another --out")


def write_run(run: Run, destination: str | Path, extras: Extras | None = None, source: str | None = None,
              writes: tuple[str, ...] = RUN_OUTPUTS) -> Path:
    """Writes the run folder of an in-memory run at ``destination``: a folder that is absent or empty, or a
    run folder, which it replaces atomically, keeping every file its run did not write (see
    :func:`foreign_files`); anything else (a folder of other files, a file of another named like one
    this run writes, ``writes``) raises FileExistsError and is never replaced."""
    destination = Path(destination)
    _check_destination(destination, writes)
    arrays = {name: getattr(run, name) for name in FIELDS if getattr(run, name) is not None}
    with atomic_directory(destination, keep=foreign_files) as folder:
        pq.write_table(frames_table(run.step, run.t, arrays, run.agents), folder / "trajectory.parquet", compression="zstd")
        if run.obstacle_positions is not None:
            table = obstacles_table(run.step, run.t, run.obstacle_positions)
            pq.write_table(table, folder / "obstacles.parquet", compression="zstd")
        _write_summary(folder, run, extras, source)
    return destination


class ParquetSink:
    """Streams chunks of frames (see :mod:`shoal.running.driver`) into ``trajectory.parquet`` (the
    ``fields`` asked for) and, with moving obstacles, ``obstacles.parquet`` in ``folder``, a row group
    per chunk."""

    def __init__(self, folder: Path, fields: tuple[str, ...]):
        unknown = set(fields) - set(FIELDS)
        if unknown or not fields:
            raise ValueError(f"fields must be a non-empty subset of {sorted(FIELDS)}, got {sorted(fields)}")
        self.folder, self.fields = folder, fields
        self.writers: dict[str, pq.ParquetWriter] = {}

    def _append(self, name: str, table: pa.Table) -> None:
        if name not in self.writers:
            self.writers[name] = pq.ParquetWriter(self.folder / name, table.schema, compression="zstd")
        self.writers[name].write_table(table)

    def write(self, frames: Frames) -> None:
        arrays = {f: frames[FIELDS[f][0]] for f in self.fields}
        self._append("trajectory.parquet", frames_table(frames["step"], frames["t"], arrays))
        if "obstacles" in frames:
            self._append("obstacles.parquet", obstacles_table(frames["step"], frames["t"], frames["obstacles"]))

    def close(self) -> None:
        for writer in self.writers.values():
            writer.close()


def stream_run(
    scenario: Scenario,
    destination: str | Path,
    *,
    threads: int | None = None,
    fields: tuple[str, ...] = tuple(FIELDS),
    extras: Extras | None = None,
    read_back_agents: int = 1000,
    source: str | None = None,
    writes: tuple[str, ...] = RUN_OUTPUTS,
) -> Run:
    """Runs ``scenario`` and writes its run folder at ``destination``, streaming the trajectory to
    Parquet as the simulation advances, so memory is bounded by one chunk of frames and the trajectory
    read back, not by the run's length.

    ``destination`` is written as by :func:`write_run` (``writes``: the files the run will write there).
    Returns the run with every metric and the trajectory of at most ``read_back_agents`` AUVs (evenly
    spaced ids, ``run.agents``), read back for ``extras`` (the figures). If the run diverged, the folder
    holds what was recorded until the engine stopped it, with ``metrics.json``'s ``diverged`` (see
    :func:`diverged_metrics`), and :class:`shoal.errors.RunDiverged` is raised once it is in place (its
    ``run`` the run); a run that diverged at its first state writes nothing.
    """
    destination = Path(destination)
    _check_destination(destination, writes)
    diverged = None
    with atomic_directory(destination, keep=foreign_files) as folder:
        sink = ParquetSink(folder, fields)
        try:
            raw = drive(scenario, sink, threads=threads)
        except RunDiverged as e:
            if "trajectory.parquet" not in sink.writers:
                raise  # nothing was recorded: there is no run to write
            diverged, raw = e, e.raw
        finally:
            sink.close()
        run = read_trajectory(folder, scenario, max_agents=read_back_agents)
        run.series, run.metrics = series_of(raw), summarize(scenario, raw)
        if diverged is not None:
            run.metrics = diverged_metrics(run.metrics, diverged.divergence)
        _write_summary(folder, run, extras, source)
    if diverged is not None:
        diverged.run = run
        raise diverged
    return run


def diverged_metrics(metrics: dict[str, Any], divergence: dict[str, Any]) -> dict[str, Any]:
    """The metrics of a run the engine stopped: the measures up to its last sound step, ``steps`` and
    ``duration_s`` as flown, ``success`` false, ``outcome`` "diverged", and ``diverged``: ``auv`` (from 0),
    ``step``, ``t_s``, ``quantity``, ``value`` and ``cause``."""
    step = int(divergence["step"])
    dt = metrics["duration_s"] / metrics["steps"] if metrics["steps"] else 0.0
    return metrics | {
        "steps": step - 1, "duration_s": (step - 1) * dt, "all_arrived": False, "all_in_at_end": False,
        "success": False,
        "outcome": "diverged",
        "diverged": {"auv": int(divergence["auv"]), "step": step, "t_s": float(divergence["t"]),
                     "quantity": divergence["quantity"], "value": divergence["value"], "cause": divergence["cause"]},
    }


def read_trajectory(folder: Path, scenario: Scenario, max_agents: int | None = None) -> Run:
    """The trajectory of a run folder as a Run without metrics; at most ``max_agents`` evenly spaced AUVs."""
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
    """Reads a run folder written by :func:`write_run` or :func:`stream_run`."""
    folder = Path(folder)
    scenario = Scenario.load(folder / "scenario.toml")
    run = read_trajectory(folder, scenario, max_agents)
    series = pq.read_table(folder / "series.parquet").to_pydict()
    series.pop("t")
    series.pop("step", None)
    run.series = {key: np.asarray(value) for key, value in series.items()}
    run.metrics = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))
    return run


def open_run(source: str | os.PathLike):
    """Reads a run folder written by ``shoal run`` (see :func:`load_run`), checking it first.

    Raises :class:`ScenarioError` naming the file, the key and the value for anything that is not a
    complete, consistent run folder.
    """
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
    values = rows * len(pq.read_schema(trajectory).names)  # counted as stored, before anything is read
    if values > MAX_RECORDED_VALUES:
        raise ScenarioError(str(trajectory), None, f"{rows:,} rows", f"hold {values:,} values, more than are read at once "
                            f"({MAX_RECORDED_VALUES:,}): a run recorded less often (integrator.record_every) or with "
                            "--fields positions")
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
