"""Running a sweep on Dask: on a local cluster it starts itself, or on an existing one; each finished run
is written the moment it finishes, so a re-run resumes."""

from __future__ import annotations

import contextlib
import json
import logging
import math
import os
import re
import signal
import threading
import time
from collections import deque
from contextlib import nullcontext
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rich.console import Console

from shoal.extras import require
from shoal.errors import ScenarioError
from shoal.spec.limits import check_threads
from shoal.files import clean_partials, sync_folder, write_text
from shoal.progress import showing, task
from shoal.studies.sweep.report import write_report
from shoal.studies.sweep.results import _clean_partials, _locked, claim, read_table, results_dir, write_row
from shoal.studies.sweep.runs import _failed_row, _probe, execute_runs
from shoal.studies.sweep.spec import RunSpec, Sweep

if TYPE_CHECKING:
    import pandas as pd


@dataclass
class Outcome:
    """What :func:`execute` did."""

    table: pd.DataFrame
    total: int
    skipped: int  # already in the table when it started
    ran: int = 0
    failed: int = 0  # runs recorded as failed in this execution
    unfinished: list[tuple[str, str]] = field(default_factory=list)  # (run id, why) never recorded
    other_rows: int = 0
    written: list[Path] = field(default_factory=list)
    #: Wall time (s) from the first run submitted to the last result written (the cluster ready).
    run_seconds: float = 0.0


#: How long (s) a connection to an existing scheduler is waited for.
CONNECT_TIMEOUT = 15


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


#: A Dask scheduler's address: an optional protocol, a host (a name, an IPv4 address, or an IPv6 one in
#: brackets) and a port.
_ADDRESS = re.compile(r"^(?:(?:tcp|tls|ws|wss|ucx)://)?(?:[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?|\[[0-9A-Fa-f:.]+\]):(\d{1,5})$")


def check_scheduler(scheduler: str | None) -> str | None:
    """``scheduler`` if it is written as a Dask scheduler's address (e.g. tcp://host:8786); else
    ScenarioError, before any connection is tried."""
    if scheduler is None:
        return None
    m = _ADDRESS.match(scheduler) if isinstance(scheduler, str) else None
    if m is None or not 1 <= int(m.group(1)) <= 65535:
        raise ScenarioError("command line", "--scheduler", scheduler,
                            "is not the address of a Dask scheduler: give [tcp://]host:port, e.g. tcp://10.0.0.5:8786")
    return scheduler


def _connect(scheduler: str | None, workers: int | None, console: Console | None):
    """A Dask client: to the scheduler at ``scheduler``, or to a local cluster started here."""
    Client = require("distributed", "dask", "Sweeps").Client  # imported where used: it takes most of a second

    if scheduler is not None:
        if console is not None:
            _note(f"connecting to the Dask scheduler at {scheduler} (waiting up to {CONNECT_TIMEOUT} s)")
        try:
            client = Client(scheduler, timeout=f"{CONNECT_TIMEOUT}s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as e:
            raise ScenarioError("command line", "--scheduler", scheduler, f"no Dask scheduler answered: {e}") from None
        return client, None
    # The workers ignore Ctrl-C (they inherit an ignored SIGINT when spawned): the sweep handles it, and
    # closes them, rather than each worker printing its own KeyboardInterrupt.
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None
    try:
        cluster = _local_cluster(workers)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster, set_as_default=False), cluster


def _local_cluster(workers: int | None):
    LocalCluster = require("distributed", "dask", "Sweeps").LocalCluster  # imported where used

    return LocalCluster(
        n_workers=workers or default_workers(),
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
        # no dashboard; the scheduler's small HTTP server (health, metrics) on a free loopback port
        scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
        silence_logs=logging.CRITICAL,  # races of the shutdown after Ctrl-C are not worth a traceback
    )


def _check_workers(client, console: Console | None) -> None:
    try:
        here = version("shoal")
    except PackageNotFoundError:
        here = "unknown"
    try:
        versions = client.run(_probe)
    except Exception as e:  # noqa: BLE001 - what a worker cannot do, said plainly
        raise RuntimeError(f"the cluster's workers cannot run Shoal ({type(e).__name__}: {e}); install shoal on every worker") from e
    other = {w: v["shoal"] for w, v in versions.items() if v["shoal"] != here}
    if other and console is not None:
        console.print(f"[yellow]warning[/yellow]: workers run another version of Shoal than this one ({here}): {other}")


def execute(
    sweep: Sweep,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    retry_failed: bool = False,
    console: Console | None = None,
    progress: bool = True,
    figures: bool = True,
) -> Outcome:
    """Runs every run of ``sweep`` that has no result in ``out`` yet and writes the results folder."""
    if workers is not None:
        check_threads(workers, "command line", "--workers")
    check_scheduler(scheduler)
    if workers is not None and scheduler is not None:
        raise ScenarioError("command line", "--workers", workers, "applies to the local cluster only, not with --scheduler")
    out = Path(out)
    why = claim(out, sweep)
    if why is not None:
        raise ScenarioError(str(out), "--out", str(out), f"{why}: give another --out (a re-run of the same sweep "
                            "into its folder resumes it)")
    # An existing cluster is reached before anything is written: a dead address is bad input, not a folder.
    connection = _connect(scheduler, workers, console) if scheduler is not None else None
    try:
        results_dir(out).mkdir(parents=True, exist_ok=True)
        with _locked(out):
            _clean_partials(out)
            write_text(out / "base.toml", sweep.base_toml)
            write_text(out / "sweep.toml", sweep.resolved_toml())
            runs = sweep.runs()
            existing = read_table(out, sweep)
            status = dict(zip(existing["run_id"], existing["status"]))
            todo = [r for r in runs if r.id not in status or (retry_failed and status[r.id] != "ok")]
            outcome = Outcome(existing, total=len(runs), skipped=len(runs) - len(todo))
            outcome.other_rows = _count_other(out, runs)
            if todo:
                _run_all(sweep, out, todo, outcome, connection, workers, console, progress, scheduler)
                connection = None  # closed by _run_all
                outcome.table = read_table(out, sweep)
            outcome.written = write_report(sweep, outcome.table, out, figures=figures)
    finally:
        if connection is not None:
            connection[0].close()
    return outcome


def _count_other(out: Path, runs: list[RunSpec]) -> int:
    ids = {r.id for r in runs}
    return sum(1 for p in results_dir(out).glob("*.parquet") if not p.name.startswith(".") and p.stem not in ids)


#: Runs per Dask task at most: a batch shares the scheduler's cost per task, and is lost whole (and run
#: again on a re-run) if the sweep is interrupted while it runs.
MAX_BATCH = 32


def batches(runs: list[RunSpec], threads: int) -> list[list[RunSpec]]:
    """The runs cut into Dask tasks, largest first ("guided"): each takes about a quarter of what is left
    per thread (1 to :data:`MAX_BATCH` runs), so early tasks share the scheduler's cost among many runs and
    the last ones are single runs that keep every thread busy to the end."""
    out, k = [], 0
    while k < len(runs):
        size = max(1, min(MAX_BATCH, (len(runs) - k) // (4 * max(1, threads))))
        out.append(runs[k : k + size])
        k += size
    return out


class WorkerWait:
    """Says on standard error, every :data:`WAIT_NOTE` seconds, that a sweep has no worker to run on (a
    cluster whose workers all left waits for new ones rather than fail), and when one comes back."""

    def __init__(self, where: str, say: bool):
        self.where, self.say = where, say
        self.since: float | None = None
        self.noted = 0.0

    def update(self, workers: int, now: float) -> None:
        if workers > 0:
            if self.since is not None and self.say:
                _note(f"sweep: {workers} worker thread(s) on {self.where} again; running")
            self.since = None
            return
        if self.since is None:
            self.since, self.noted = now, -math.inf
        if self.say and now - self.noted >= WAIT_NOTE:
            _note(f"sweep: waiting for workers: none is connected to {self.where} (for {now - self.since:.0f} s); "
                  "the runs go on when one joins (Ctrl-C stops, and a re-run resumes)")
            self.noted = now


#: Seconds between two notes that a sweep is waiting for workers.
WAIT_NOTE = 5.0


def _note(text: str) -> None:
    Console(stderr=True, soft_wrap=True, highlight=False).print(text, markup=False)


def _run_all(sweep: Sweep, out: Path, todo: list[RunSpec], outcome: Outcome, connection: tuple[Any, Any] | None,
             workers: int | None, console: Console | None, progress: bool, scheduler: str | None) -> None:
    require("distributed", "dask", "Sweeps")
    from distributed.client import FutureCancelledError  # imported where used: importing it takes most of a second
    from distributed.scheduler import KilledWorker

    schema = sweep.schema()
    client, cluster = connection if connection is not None else _connect(None, workers, console)
    pending: dict[Any, list[RunSpec]] = {}
    killed = False
    try:
        _check_workers(client, console)
        nthreads = max(1, sum(client.nthreads().values()))
        queue = deque(batches(todo, nthreads))
        if progress and console is not None:
            where = f"the Dask cluster at {scheduler}" if scheduler else f"a local cluster of {nthreads} workers"
            console.print(f"sweep '{sweep.name}': running {len(todo)} of {outcome.total} runs on {where}")

        def record(rows: list[dict[str, Any]]) -> None:
            for row in rows:
                # Each file appears whole (renamed into place); the folder is flushed to disk at the end.
                write_row(out, row, schema, sync=False)
                outcome.ran += 1
                if row["status"] != "ok":
                    outcome.failed += 1
            bar.advance(len(rows), note=f"[red]{outcome.failed} failed[/red], {min(len(pending), nthreads)} running")

        waiting = WorkerWait(scheduler or "the local cluster", console is not None)
        with showing(console) if progress and console is not None else nullcontext(), \
                task(sweep.name, outcome.total, "runs", completed=outcome.skipped) as bar:
            polled = started = time.monotonic()
            while queue or pending:
                try:
                    if time.monotonic() - polled > 1.0:  # workers may come and go on a cluster
                        live, polled = sum(client.nthreads().values()), time.monotonic()
                        nthreads = max(1, live)
                        waiting.update(live, polled)
                    while queue and len(pending) < max(4, 3 * nthreads):
                        batch = queue.popleft()
                        key = f"shoal-runs-{batch[0].id}-{len(batch)}"
                        tasks = json.dumps([spec.task() for spec in batch])
                        future = client.submit(execute_runs, tasks, key=key, pure=False)
                        pending[future] = batch
                    finished = [f for f in pending if f.done()]
                    if not finished:
                        time.sleep(0.02)
                        continue
                    ok = [f for f in finished if f.status == "finished"]
                    results = client.gather(ok) if ok else []
                except (OSError, TimeoutError) as e:  # the scheduler is gone: what is left stays to do
                    why = f"lost the connection to the Dask scheduler ({type(e).__name__}: {e})"
                    outcome.unfinished += [(s.id, why) for batch in [*pending.values(), *queue] for s in batch]
                    pending.clear()
                    break
                for future, rows in zip(ok, results):
                    pending.pop(future)
                    future.release()
                    record(rows)
                for future in finished:
                    if future not in pending:  # recorded above
                        continue
                    batch = pending.pop(future)
                    try:
                        error = future.exception()
                    except FutureCancelledError as e:
                        error = e
                    future.release()
                    if not isinstance(error, KilledWorker):  # lost, not a result: a re-run runs it again
                        why = (f"{type(error).__name__}: {error}" if error is not None
                               else f"the task was lost by the cluster ({future.status})")
                        outcome.unfinished += [(s.id, why) for s in batch]
                    elif len(batch) > 1:  # some run of the batch kills its workers: find which, alone
                        queue.extendleft([spec] for spec in reversed(batch))
                    else:
                        record([_failed_row(batch[0], f"KilledWorker: every worker that ran it died ({error})")])
            outcome.run_seconds = time.monotonic() - started
    except KeyboardInterrupt:
        if cluster is not None:  # Ctrl-C: the runs in flight are lost anyway (a re-run resumes them)
            logging.disable(logging.CRITICAL)  # not the scheduler's account of the connections it then loses
            _kill_workers(cluster)
            killed = True
        raise
    finally:
        for future in pending:
            future.cancel()
        client.close()
        if cluster is not None:
            cluster.close()
            if killed:  # a worker killed while it wrote a result left its temporary file: it is dead now
                clean_partials(results_dir(out))
        logging.disable(logging.NOTSET)
        sync_folder(results_dir(out))


def _kill_workers(cluster) -> None:
    """Ends the local cluster's worker processes at once (SIGKILL), so that an interrupted sweep exits within
    a second instead of waiting for each worker to finish its batch and close gracefully."""
    for nanny in list(getattr(cluster, "workers", {}).values()):
        with contextlib.suppress(AttributeError):
            nanny.close_gracefully()  # its worker is not started again when it dies
        pid = getattr(nanny, "pid", None)
        if pid:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)
