"""Faults injected at every point of writing a run folder and a sweep (the writers' hook,
``shoal.files.FAULTS``, not luck of timing): a process killed there, a disk that is full, an output that
is read-only. After each, the previous results are intact, and the next run cleans up what was left."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from conftest import interrupt, start_interruptible

import shoal.files
from shoal.cli import RUN_FAILED, main
from shoal.files import atomic_directory, clean_partials

#: The points of a folder's write, and of a file's, at which the hook is called.
FOLDER_POINTS = ("staged", "exchange", "replaced")  # and "kept", once what the previous run did not write is carried
FILE_POINTS = ("written", "renamed")

RUN = ["--no-figures", "--set", "integrator.duration=1"]


def tree(directory: Path) -> dict[str, bytes]:
    return {str(p.relative_to(directory)): p.read_bytes() for p in sorted(directory.rglob("*")) if p.is_file()}


def partials(directory: Path) -> list[Path]:
    return sorted(directory.rglob(".*partial*"))


#: A child that runs ``shoal`` with argv, ending abruptly (as SIGKILL would: no cleanup of any kind) the
#: nth time the write reaches the point; without the atomic exchange if asked.
CHILD = """
import os, sys
import shoal.files
from shoal.cli import main

point, nth, exchange, argv = sys.argv[1], int(sys.argv[2]), sys.argv[3] == "1", sys.argv[4:]
seen = [0]

def fault(at):
    if at == point:
        seen[0] += 1
        if seen[0] == nth:
            os._exit(9)

shoal.files.FAULTS = fault
if not exchange:
    shoal.files._renameat2 = None
os._exit(main(argv))
"""


def killed_at(point: str, argv: list[str], nth: int = 1, exchange: bool = True) -> int:
    done = subprocess.run([sys.executable, "-c", CHILD, point, str(nth), "1" if exchange else "0", *argv],
                          capture_output=True, text=True, timeout=300)
    assert "Traceback" not in done.stderr, done.stderr
    return done.returncode


@pytest.fixture(scope="module")
def previous(tmp_path_factory) -> Path:
    """An output folder holding a run of paper (the previous results every fault must leave intact)."""
    out = tmp_path_factory.mktemp("previous") / "runs"
    assert main(["run", "paper", "--out", str(out), *RUN]) == 0
    return out


def copy_of(previous: Path, tmp_path: Path) -> Path:
    import shutil

    out = tmp_path / "runs"
    shutil.copytree(previous, out)
    return out


@pytest.mark.parametrize("exchange", [True, False], ids=["exchange", "two-renames"])
@pytest.mark.parametrize("point", FOLDER_POINTS + FILE_POINTS)
def test_a_run_killed_at_any_point_of_its_write_loses_nothing(previous, tmp_path, point, exchange):
    out = copy_of(previous, tmp_path)
    before = tree(out / "paper")
    # A replacement of the same run (same source; its trajectory, of positions only, tells it apart):
    # killed at the point.
    code = killed_at(point, ["run", "paper", "--out", str(out), *RUN, "--fields", "positions"], exchange=exchange)
    assert code == (0 if point in FILE_POINTS else 9)  # a run folder's files are written inside its staging folder
    folder = out / "paper"
    if not folder.exists():  # a kill between the two renames: the previous folder is aside, put back next time
        assert point == "replaced" and not exchange
        clean_partials(out)
    after = tree(folder)
    # Either the previous run or the new one, whole: never nothing, never a mixture.
    assert after == before or (after.keys() == before.keys() and after["trajectory.parquet"] != before["trajectory.parquet"]
                               and all(after[k] == before[k] for k in ("metrics.json", "scenario.toml")))
    # The next run cleans up whatever the killed one left, and leaves a complete folder.
    assert main(["run", "paper", "--out", str(out), *RUN]) == 0
    assert partials(out) == []
    assert tree(out / "paper") == before


@pytest.mark.parametrize("exchange", [True, False], ids=["exchange", "two-renames"])
@pytest.mark.parametrize("point", ("staged", "kept", "exchange", "replaced"))
def test_a_run_killed_at_any_point_of_its_write_keeps_the_users_files(previous, tmp_path, point, exchange):
    """A user's files in every place of the run folder (test_run_folders.USER_FILES): a re-run killed at
    each point of its write, as SIGKILL would, leaves every one of them at its place with its content, and
    the run's own files the previous run's or the new one's, whole."""
    from test_run_folders import plant, planted_intact

    out = copy_of(previous, tmp_path)
    folder = out / "paper"
    plant(folder)
    ours = {k: v for k, v in tree(folder).items() if k in tree(previous / "paper")}
    assert killed_at(point, ["run", "paper", "--out", str(out), *RUN, "--fields", "positions"], exchange=exchange) == 9
    if not folder.exists():  # killed between the two renames: the previous folder is aside, put back next time
        assert point == "replaced" and not exchange
        clean_partials(out)
    assert planted_intact(folder)
    after = {k: v for k, v in tree(folder).items() if k in ours}
    assert after == ours or (after.keys() == ours.keys() and after["trajectory.parquet"] != ours["trajectory.parquet"])
    assert main(["run", "paper", "--out", str(out), *RUN]) == 0  # cleans up, and keeps them again
    assert planted_intact(folder) and partials(out) == []


def test_a_disk_that_is_full_loses_nothing(previous, tmp_path, monkeypatch, capsys):
    out = copy_of(previous, tmp_path)
    before = tree(out)
    real = pq.write_table

    def full(table, where, *args, **kwargs):
        if str(where).endswith("series.parquet"):
            raise OSError(errno.ENOSPC, "No space left on device", str(where))
        return real(table, where, *args, **kwargs)

    monkeypatch.setattr(pq, "write_table", full)
    assert main(["run", "paper", "--out", str(out), *RUN, "--fields", "positions"]) == RUN_FAILED
    assert "No space left on device" in capsys.readouterr().err
    assert tree(out) == before and partials(out) == []


def test_a_read_only_output_loses_nothing(previous, tmp_path, monkeypatch, capsys):
    out = copy_of(previous, tmp_path)
    before = tree(out)

    def read_only(point: str) -> None:
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(shoal.files, "FAULTS", read_only)
    assert main(["run", "paper", "--out", str(out), *RUN]) == RUN_FAILED
    assert "Read-only file system" in capsys.readouterr().err
    assert tree(out) == before and partials(out) == []


def test_a_living_writers_temporaries_are_never_touched(tmp_path):
    folder = tmp_path / "runs" / "paper"
    with atomic_directory(folder) as staging:
        (staging / "x").write_text("mine")
        assert clean_partials(tmp_path / "runs") == []  # this process is alive: its staging folder stays
        assert (staging / "x").read_text() == "mine"
    assert (folder / "x").read_text() == "mine" and partials(tmp_path) == []


def test_an_abandoned_partial_of_an_old_name_is_cleaned_once_old(tmp_path):
    old = tmp_path / ".paper.abc123.partial"
    old.mkdir()
    assert clean_partials(tmp_path) == [] and old.exists()  # recent: it may belong to a living writer
    os.utime(old, (0, 0))
    assert clean_partials(tmp_path) == [old] and not old.exists()


SWEEP = """name = "faults"
base = "paper"
[set]
"integrator.duration" = 0.5
[[parameters]]
key = "agents.speed_scale"
values = [0.5, 0.75, 1.0]
"""


@pytest.mark.parametrize("point", FILE_POINTS)
def test_a_sweep_killed_while_writing_a_result_resumes_with_every_result_intact(tmp_path, point):
    path = tmp_path / "faults.toml"
    path.write_text(SWEEP, encoding="utf-8")
    out = tmp_path / "sweep"
    argv = ["sweep", str(path), "--out", str(out), "--workers", "1", "--no-figures"]
    # base.toml and sweep.toml are the first two files written; the first result is the third.
    assert killed_at(point, argv, nth=3) == 9
    results = out / "results"
    kept = {p.name: p.read_bytes() for p in results.glob("*.parquet") if not p.name.startswith(".")}
    assert len(kept) == (1 if point == "renamed" else 0)
    assert main(argv) == 0
    assert partials(out) == []
    final = {p.name: p.read_bytes() for p in results.glob("*.parquet")}
    assert len(final) == 3 and all(final[name] == content for name, content in kept.items())


MONTE_CARLO = """name = "killed"
base = "paper"
repetitions = 8
[set]
"integrator.duration" = 2.0
"agents.position_jitter" = 1.0
"""

#: Columns of a results table that say where and how fast a run went, not what it gave.
CIRCUMSTANCES = ["wall_time_s", "worker"]


def results_of(out: Path):
    from shoal.studies.sweep import read_results

    return read_results(out).drop(columns=CIRCUMSTANCES)


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The results of the Monte-Carlo sweep run to its end in one go."""
    root = tmp_path_factory.mktemp("uninterrupted")
    (root / "killed.toml").write_text(MONTE_CARLO, encoding="utf-8")
    assert main(["sweep", str(root / "killed.toml"), "--out", str(root / "out"), "--workers", "1", "--no-figures"]) == 0
    return results_of(root / "out")


@pytest.mark.parametrize("nth", [4, 7])
def test_a_sweep_whose_main_process_is_killed_midway_resumes_exactly(tmp_path, uninterrupted, nth):
    """SIGKILL of the main process with some results written (the 2nd or the 5th, after base.toml and
    sweep.toml) and others running: the re-run runs only what has no result, and the results are those
    of the sweep run in one go, value for value."""
    path = tmp_path / "killed.toml"
    path.write_text(MONTE_CARLO, encoding="utf-8")
    out = tmp_path / "out"
    argv = ["sweep", str(path), "--out", str(out), "--workers", "1", "--no-figures"]
    assert killed_at("renamed", argv, nth=nth) == 9
    kept = {p.name: p.read_bytes() for p in (out / "results").glob("*.parquet")}
    assert len(kept) == nth - 2 < 8  # in the middle: some runs done, the others not
    assert main(argv) == 0
    assert all((out / "results" / name).read_bytes() == content for name, content in kept.items())
    resumed = results_of(out)
    assert len(resumed) == 8 and resumed.equals(uninterrupted)


def test_ctrl_c_during_a_sweep_exits_130_at_once_and_resumes(tmp_path, uninterrupted):
    """SIGINT while the workers run: exit 130 with no traceback, within a bound a loaded machine keeps
    (the sweep ends its workers rather than wait for them: about a second here), every result written
    intact, and the re-run completes it exactly."""
    import time

    path = tmp_path / "killed.toml"
    path.write_text(MONTE_CARLO, encoding="utf-8")
    out = tmp_path / "out"
    argv = ["sweep", str(path), "--out", str(out), "--workers", "1", "--no-figures"]
    child = start_interruptible([sys.executable, "-m", "shoal.cli", *argv], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and child.poll() is None and not list((out / "results").glob("*.parquet")):
        time.sleep(0.02)
    assert child.poll() is None, "the sweep ended before it could be interrupted"
    interrupt(child)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    assert partials(out) == []
    assert main(argv) == 0 and results_of(out).equals(uninterrupted)


def a_long_run_writing(out: Path, staged_in: Path) -> subprocess.Popen:
    """`shoal run paper` into ``out`` for far longer than any test waits, in a process Ctrl-C reaches,
    returned once its staging folder is in ``staged_in`` (its standard error piped, as text)."""
    import time

    child = start_interruptible([sys.executable, "-m", "shoal.cli", "run", "paper", "--out", str(out), "--no-figures",
                                 "--set", "integrator.duration=100000", "--set", "integrator.record_every=1000"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not partials(staged_in) and time.monotonic() < deadline and child.poll() is None:
        time.sleep(0.05)
    assert partials(staged_in), "the run never started writing"
    return child


def test_ctrl_c_during_a_run_exits_130_cleanly_and_leaves_nothing(previous, tmp_path):
    """SIGINT once the run is writing (its staging folder exists): exit 130, no traceback, the previous
    run intact, nothing half-written left."""
    import time

    out = copy_of(previous, tmp_path)
    before = tree(out)
    child = a_long_run_writing(out, out)
    time.sleep(0.5)
    interrupt(child)
    _, err = child.communicate(timeout=120)
    assert child.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    assert tree(out) == before and partials(out) == []


def test_a_second_ctrl_c_while_the_program_ends_still_exits_130(tmp_path):
    """Ctrl-C twice, the second as soon as the first is reported: the program still exits 130 with no
    traceback (Python puts SIGINT's default back while it shuts down, so an unguarded second signal
    would end it by the signal)."""
    child = a_long_run_writing(tmp_path / "out", tmp_path)
    interrupt(child)
    seen = []
    while not any("interrupted" in line for line in seen) and (line := child.stderr.readline()):
        seen.append(line)
    interrupt(child)  # the child has not been waited for: its process group is there even if it has ended
    _, rest = child.communicate(timeout=120)
    err = "".join(seen) + rest
    assert child.returncode == 130 and "interrupted" in err and "Traceback" not in err, (child.returncode, err)
