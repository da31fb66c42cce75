"""A sweep's results folder: one Parquet file per finished run, read back as one table."""

from __future__ import annotations

import contextlib
import fcntl
import os
import tomllib
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from shoal.errors import ScenarioError
from shoal.files import PARTIAL_GLOB, atomic_path, clean_partials
from shoal.studies.sweep.spec import Success, Sweep

if TYPE_CHECKING:
    import pandas as pd


def results_dir(out: Path) -> Path:
    return Path(out) / "results"


def claim(out: str | Path, sweep: Sweep) -> str | None:
    """Why ``out`` cannot hold ``sweep``'s results, or None if it can: it is absent or empty, or it holds
    this same sweep's (its ``sweep.toml`` and ``base.toml``, written by a run of this sweep, say what this
    one's would, comments aside). Another sweep's results, even of the same name, are never mixed in and
    its ``sweep.toml`` never replaced; nor is a folder of other files used."""
    out = Path(out)
    if not out.exists() and not out.is_symlink():
        return None
    if not out.is_dir():
        return "is a file, not a folder"
    entries = [p for p in out.iterdir() if p.name != ".lock" and not p.match(PARTIAL_GLOB)
               and not (p.name == "results" and p.is_dir() and not any(p.iterdir()))]
    if not entries:
        return None
    try:
        theirs = [tomllib.loads((out / name).read_text(encoding="utf-8")) for name in ("sweep.toml", "base.toml")]
    except (OSError, UnicodeDecodeError, ValueError):
        return "holds files that are not the results of a sweep (no sweep.toml and base.toml of one)"
    if theirs != [tomllib.loads(sweep.resolved_toml()), tomllib.loads(sweep.base_toml)]:
        return (f"holds the results of another sweep (named {theirs[0].get('name')!r}: its sweep.toml or base.toml "
                "differs from this one's)")
    return None


def free_folder(root: Path, sweep: Sweep) -> Path:
    """The first of ``root/<name>``, ``root/<name>-2``, … that is free or holds this sweep's results."""
    for k in range(1, 10_000):
        out = root / (sweep.name if k == 1 else f"{sweep.name}-{k}")
        if claim(out, sweep) is None:
            return out
    raise ScenarioError(str(root / sweep.name), None, None, "every folder name from it to -9999 is taken: give --out")


def write_row(out: Path, row: dict[str, Any], schema: pa.Schema, sync: bool = True) -> Path:
    """Writes one run's row as ``results/<run_id>.parquet``, atomically (temp name, rename; flushed to disk
    first if ``sync``, else left to :func:`shoal.files.sync_folder`)."""
    table = pa.Table.from_pylist([row], schema=schema)
    path = results_dir(out) / f"{row['run_id']}.parquet"
    with atomic_path(path, sync=sync) as tmp:
        # One row: nothing worth compressing, and compressing or its statistics cost more than the write.
        pq.write_table(table, tmp, compression="none", write_statistics=False)
    return path


def read_table(out: str | Path, sweep: Sweep) -> pd.DataFrame:
    """This sweep's results in ``out``, one row per run that has a result, in run order.

    Every part file is read as one dataset (pyarrow.dataset); rows of other sweeps are ignored, and if a
    run id appears twice (it cannot, unless files were copied in by hand) its first successful row is kept.
    A ``success`` column is added from the sweep's ``[success]`` criteria.
    """
    import pandas as pd  # imported where used: importing it takes most of a second
    import pyarrow.dataset as ds  # (and it imports pandas)

    schema = sweep.schema()
    order = {r.id: r.index for r in sweep.runs()}
    directory = results_dir(Path(out))
    files = sorted(str(p) for p in directory.glob("*.parquet") if not p.name.startswith((".", "_"))) if directory.is_dir() else []
    wanted = pc.field("run_id").isin(pa.array(list(order), pa.string()))
    try:
        table = ds.dataset(files, schema=schema, format="parquet").to_table(filter=wanted) if files else schema.empty_table()
    except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError, OSError):
        parts = []  # a file of another sweep whose columns clash with ours, or a damaged file: skip it
        for f in files:
            with contextlib.suppress(pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError, OSError):
                parts.append(ds.dataset([f], schema=schema, format="parquet").to_table(filter=wanted))
        table = pa.concat_tables(parts) if parts else schema.empty_table()
    frame = table.to_pandas(types_mapper={pa.int64(): pd.Int64Dtype(), pa.bool_(): pd.BooleanDtype()}.get)
    frame["_order"] = frame["run_id"].map(order)
    frame["_failed"] = frame["status"] != "ok"
    frame = frame.sort_values(["_order", "_failed"], kind="stable").drop_duplicates("run_id", keep="first")
    frame = frame.drop(columns=["_order", "_failed"]).reset_index(drop=True)
    frame["success"] = success_column(frame, sweep.success)
    return frame


def success_column(frame: pd.DataFrame, success: Success) -> pd.Series:
    """A run succeeds if it completed, every AUV was in its safe area at the end, no collision happened (closer than the
    scenario's required separation or clearance), and it kept the sweep's own clearance and separation."""
    ok = frame["status"] == "ok"
    # Rows written before `all_in_at_end` was measured have only `all_arrived` (every AUV came in once).
    inside = frame["all_in_at_end"]
    arrived = inside.where(inside.notna(), frame["all_arrived"]).fillna(False).astype(bool)
    safe = frame["collisions"].fillna(1) == 0
    clearance = frame["min_clearance_m"]
    separation = frame["min_separation_m"]
    clear = clearance.isna() | (clearance > success.min_clearance_m)  # no obstacles: nothing to hit
    apart = separation.isna() | (separation > success.min_separation_m)  # no pair ever within range
    return (ok & arrived & safe & clear & apart).astype(bool)


def read_results(out: str | Path) -> pd.DataFrame:
    """The results table of the sweep written to ``out`` (from its resolved ``sweep.toml``)."""
    return read_table(out, Sweep.load(Path(out) / "sweep.toml"))


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Holds ``out/.lock`` so that two sweeps never write to one folder at once."""
    path = out / ".lock"
    with open(path, "a+", encoding="utf-8") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            raise ScenarioError(str(out), "--out", str(out), f"is in use by another shoal sweep (pid {f.read().strip() or '?'})") from None
        f.seek(0)
        f.truncate()
        f.write(str(os.getpid()))
        f.flush()
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _clean_partials(out: Path) -> None:
    """Removes temporary files that an interrupted sweep left: every one in ``results`` (we hold the
    folder's lock, so no living sweep writes there), and those of dead writers beside them."""
    for p in results_dir(out).glob(PARTIAL_GLOB):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()
    clean_partials(out)
