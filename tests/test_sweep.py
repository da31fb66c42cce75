"""Sweeps: the sweep file, Monte-Carlo jitter, runs on a local and on a real Dask cluster, resume after an
interruption, failed runs, and the results table, summary and figures."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from conftest import interrupt, start_interruptible

import shoal
from shoal import Scenario, ScenarioError, simulate
from shoal.cli import BAD_INPUT, main
from shoal.studies.sweep import Sweep, builtin_sweeps, read_results, read_table
from shoal.studies.sweep.results import results_dir
from shoal.studies.sweep.runs import execute_run
from shoal.studies.sweep.spec import PROVENANCE_COLUMNS
from shoal.studies.sweep.report import summarize, wilson

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def scenario_file(directory: Path, name: str = "short", **changes) -> Path:
    """``paper``, shortened (20 s), as a file: runs of a few milliseconds."""
    scenario = Scenario.load("paper").with_changes(name=name, **{"integrator.duration": 20.0, **changes})
    path = directory / f"{name}.toml"
    path.write_text(scenario.to_toml(), encoding="utf-8")
    return path


def slow_file(directory: Path) -> Path:
    """20 s of ``paper`` at dt = 0.2 ms (100,000 steps): runs of about 0.3 s, long enough to be caught in
    the middle of a sweep."""
    return scenario_file(directory, "slow", **{"integrator.dt": 0.0002, "integrator.record_every": 10000})


def sweep_file(directory: Path, body: str, base: str = "short.toml", name: str = "test") -> Path:
    path = directory / f"{name}.toml"
    path.write_text(f'name = "{name}"\nbase = "{base}"\n{body}', encoding="utf-8")
    return path


def comparable(frame: pd.DataFrame) -> pd.DataFrame:
    """The results without the columns that say where and how fast a run was computed."""
    return frame.drop(columns=list(PROVENANCE_COLUMNS)).reset_index(drop=True)


def assert_metrics_as_alone(sweep: Sweep, table: pd.DataFrame) -> None:
    """Every run's recorded metrics are those of its scenario simulated alone, bit for bit."""
    by_id = {r.id: r for r in sweep.runs()}
    for row in table.itertuples(index=False):
        alone = simulate(by_id[row.run_id].scenario(), threads=1).metrics
        assert json.loads(row.metrics_json) == alone, row.run_id
        assert row.min_clearance_m == alone["min_clearance_m"]


GRID = """
repetitions = 2
[set]
"agents.position_jitter" = 0.5
"agents.velocity_jitter" = 0.25
[[parameters]]
key = "obstacles[*].radius"
name = "radius_m"
values = [5.0, 7.5]
[[parameters]]
key = "method"
values = ["exponential", "khatib"]
"""


# ---- Monte-Carlo jitter in the scenario ---------------------------------------------------------------


def test_jitter_same_seed_same_start_other_seed_other_start():
    base = Scenario.load("paper")
    q0, p0 = base.initial_state()
    jittered = base.with_changes(**{"agents.position_jitter": 1.0, "agents.velocity_jitter": 0.5})
    q1, p1 = jittered.initial_state()
    q1b, p1b = jittered.with_changes().initial_state()
    assert np.array_equal(q1, q1b) and np.array_equal(p1, p1b)  # same seed: same state, bit for bit
    q2, p2 = jittered.with_changes(seed=1).initial_state()
    assert not np.array_equal(q1, q2) and not np.array_equal(p1, p2)  # another seed: another state
    # the noise is N(0, σ²) per coordinate, from numpy.random.default_rng(seed): positions, then velocities
    rng = np.random.default_rng(0)
    assert np.array_equal(q1, q0 + 1.0 * rng.standard_normal(q0.shape))
    assert np.array_equal(p1, p0 + 0.5 * rng.standard_normal(p0.shape))
    # position noise does not depend on the velocity jitter, and vice versa
    q3, p3 = base.with_changes(**{"agents.position_jitter": 1.0}).initial_state()
    assert np.array_equal(q3, q1) and np.array_equal(p3, p0)
    # no jitter: exactly the state without the fields, whatever the seed
    q4, p4 = base.with_changes(seed=7).initial_state()
    assert np.array_equal(q4, q0) and np.array_equal(p4, p0)
    # same seed, same run
    a = simulate(jittered.with_changes(**{"integrator.duration": 10.0}), threads=1)
    b = simulate(jittered.with_changes(**{"integrator.duration": 10.0}), threads=1)
    assert a.metrics == b.metrics and np.array_equal(a.positions, b.positions)


def test_jitter_is_applied_after_the_speed_changes():
    base = Scenario.load("paper").with_changes(**{"agents.speed_scale": 0.0, "agents.velocity_jitter": 0.5})
    _, p = base.initial_state()
    rng = np.random.default_rng(0)
    rng.standard_normal((10, 2))  # the positions' noise comes first
    assert np.array_equal(p, 0.5 * rng.standard_normal((10, 2)))


@pytest.mark.parametrize(
    "changes, key",
    [({"agents.position_jitter": -1.0}, "agents.position_jitter"),
     ({"agents.velocity_jitter": -0.1}, "agents.velocity_jitter"),
     ({"agents.position_jitter": 1.0, "seed": -1}, "seed")],
)
def test_bad_jitter_is_refused(changes, key):
    with pytest.raises(ScenarioError) as e:
        Scenario.load("paper").with_changes(**changes)
    assert e.value.key == key


def test_a_jittered_start_within_the_clearance_of_an_obstacle_is_a_failed_run(tmp_path):
    """AUV 0 starts 1 m from an obstacle: some seeds put it within the required clearance (the hull
    radius, 0.8 m), and those runs fail (recorded), the others run."""
    sweep = Sweep.load(sweep_file(tmp_path, """
repetitions = 8
[set]
"agents.position_jitter" = 1.0
"obstacles[0].centre" = [4.0, 10.0]
""", base=scenario_file(tmp_path).name))
    rows = [execute_run(r.task()) for r in sweep.runs()]
    failed = [row for row in rows if row["status"] == "failed"]
    assert 0 < len(failed) < len(rows)
    # Which starts are too near, from the documented draw (default_rng(seed), standard normal per
    # coordinate) and the obstacle's geometry, not from the code that refuses them.
    paper = Scenario.load("paper")
    starts = paper.agents.initial_positions(2)
    radius, clearance = paper.obstacles[0].radius, paper.vehicle.hull_radius
    for row, spec in zip(rows, sweep.runs()):
        noise = np.random.default_rng(spec.seed).standard_normal(starts.shape)[0]
        near = np.linalg.norm(starts[0] + 1.0 * noise - np.array([4.0, 10.0])) - radius < clearance
        assert (row["status"] == "failed") == near
    assert all("within the required clearance" in row["error"] and row["min_clearance_m"] is None for row in failed)


# ---- the sweep file --------------------------------------------------------------------------------------


def test_runs_are_every_combination_with_stable_ids(tmp_path):
    scenario_file(tmp_path)
    path = sweep_file(tmp_path, """
seed = 3
repetitions = 2
[[parameters]]
key = "obstacles[*].radius"
values = [5.0, 6.0]
[[parameters]]
key = "agents.speed_scale"
linspace = [0.5, 1.0]
count = 3
[[parameters]]
key = "target.safe_radius"
uniform = [15.0, 25.0]
draws = 2
""")
    sweep = Sweep.load(path)
    runs = sweep.runs()
    assert len(runs) == 2 * 3 * 2 * 2
    assert [a.values for a in sweep.axes[:2]] == [(5.0, 6.0), (0.5, 0.75, 1.0)]
    draws = sweep.axes[2].values
    assert len(set(draws)) == 2 and all(15.0 <= v < 25.0 for v in draws)
    assert draws == Sweep.load(path).axes[2].values  # drawn from the sweep's seed
    other_seed = sweep_file(tmp_path, path.read_text().split("\n", 2)[2].replace("seed = 3", "seed = 4"), name="other")
    assert draws != Sweep.load(other_seed).axes[2].values
    # order: combinations in file order, the last parameter fastest, then repetitions
    assert [r.values for r in runs[:4]] == [(5.0, 0.5, draws[0])] * 2 + [(5.0, 0.5, draws[1])] * 2
    assert [r.repetition for r in runs[:4]] == [0, 1, 0, 1]
    assert [r.seed for r in runs[:2]] == [0, 1]  # the scenario's seed plus the repetition
    ids = [r.id for r in runs]
    assert len(set(ids)) == len(ids)
    assert ids == [r.id for r in Sweep.load(path).runs()]  # stable
    # a run's scenario: every obstacle gets the radius, the other keys their values
    scenario = runs[-1].scenario()
    assert [o.radius for o in scenario.obstacles] == [6.0] * 6
    assert scenario.agents.speed_scale == 1.0 and scenario.target.safe_radius == draws[1] and scenario.seed == 1
    # another base: other ids
    scenario_file(tmp_path, **{"target.position": [301.0, 300.0]})
    assert not set(ids) & {r.id for r in Sweep.load(path).runs()}


def test_a_changed_sweep_keeps_the_ids_of_the_runs_it_shares(tmp_path):
    scenario_file(tmp_path)
    one = Sweep.load(sweep_file(tmp_path, '[[parameters]]\nkey = "agents.speed_scale"\nvalues = [0.5, 1.0]\n'))
    two = Sweep.load(sweep_file(tmp_path, '[[parameters]]\nkey = "agents.speed_scale"\nvalues = [0.5, 1.0, 2.0]\n'))
    assert {r.id for r in one.runs()} < {r.id for r in two.runs()}


def test_builtin_sweeps_load():
    assert {"paper-methods", "paper-monte-carlo"} <= set(builtin_sweeps())
    methods = Sweep.load("paper-methods")
    assert [a.column for a in methods.axes] == ["obstacle_radius_m", "initial_speed_scale", "method"]
    assert len(methods.runs()) == 3 * 3 * 5 * methods.repetitions
    assert methods.base.agents.position_jitter > 0 and methods.base.agents.velocity_jitter > 0
    assert len(Sweep.load("paper-monte-carlo").runs()) > 1


BAD = [
    # (id, sweep body, key named, words in the reason)
    ("unknown-top-key", 'repetitons = 3\n', "repetitons", "unknown key"),
    ("unknown-parameter-key", '[[parameters]]\nkey = "agents.speed_scale"\nvalues = [1.0]\nstep = 2\n',
     "parameters[0].step", "unknown key"),
    ("unknown-success-key", '[success]\nmin_clearance = 1.0\n', "success.min_clearance", "unknown key"),
    ("empty-values", '[[parameters]]\nkey = "agents.speed_scale"\nvalues = []\n', "parameters[0].values", "empty"),
    ("empty-uniform", '[[parameters]]\nkey = "agents.speed_scale"\nuniform = [1.0, 1.0]\ndraws = 3\n',
     "parameters[0].uniform", "empty range"),
    ("reversed-uniform", '[[parameters]]\nkey = "agents.speed_scale"\nuniform = [2.0, 1.0]\ndraws = 3\n',
     "parameters[0].uniform", "empty range"),
    ("empty-linspace", '[[parameters]]\nkey = "agents.speed_scale"\nlinspace = [1.0, 1.0]\ncount = 3\n',
     "parameters[0].linspace", "empty range"),
    ("no-draws", '[[parameters]]\nkey = "agents.speed_scale"\nuniform = [0.5, 1.0]\n', "parameters[0].draws", "missing"),
    ("zero-draws", '[[parameters]]\nkey = "agents.speed_scale"\nuniform = [0.5, 1.0]\ndraws = 0\n',
     "parameters[0].draws", "≥ 1"),
    ("log-uniform-at-zero", '[[parameters]]\nkey = "agents.speed_scale"\nlog_uniform = [0.0, 1.0]\ndraws = 2\n',
     "parameters[0].log_uniform", "> 0"),
    ("two-kinds", '[[parameters]]\nkey = "agents.speed_scale"\nvalues = [1.0]\nuniform = [0.5, 1.0]\ndraws = 2\n',
     "parameters[0]", "exactly one"),
    ("no-values", '[[parameters]]\nkey = "agents.speed_scale"\n', "parameters[0]", "exactly one"),
    ("missing-key", '[[parameters]]\nkey = "agents.sped_scale"\nvalues = [1.0]\n', "parameters[0].key", "no such key"),
    ("missing-index", '[[parameters]]\nkey = "obstacles[6].radius"\nvalues = [1.0]\n', "parameters[0].key", "no such key"),
    ("wildcard-on-a-table", '[[parameters]]\nkey = "agents[*].speed_scale"\nvalues = [1.0]\n', "parameters[0].key",
     "no such key"),
    ("malformed-key", '[[parameters]]\nkey = "obstacles[x].radius"\nvalues = [1.0]\n', "parameters[0].key", "no such key"),
    ("missing-set-key", '[set]\n"integrator.durration" = 10.0\n', 'set."integrator.durration"', "no such key"),
    ("bad-set-value", '[set]\n"integrator.duration" = -10.0\n', 'set."integrator.duration"', "at least one time step"),
    ("bad-value", '[[parameters]]\nkey = "obstacles[*].radius"\nvalues = [5.0, -1.0]\n', "parameters[0].values[1]",
     "radius"),
    ("bad-draws", '[[parameters]]\nkey = "agents.speed_scale"\nuniform = [-2.0, -1.0]\ndraws = 2\n',
     "parameters[0].uniform", "speed_scale"),
    ("wrong-type", '[[parameters]]\nkey = "agents.grid.count"\nvalues = ["ten"]\n', "parameters[0].values[0]", "integer"),
    ("repeated-value", '[[parameters]]\nkey = "agents.speed_scale"\nvalues = [0.5, 1.0, 0.5]\n', "parameters[0].values[2]",
     "repeats"),
    ("unknown-method", '[[parameters]]\nkey = "method"\nvalues = ["exponential", "khatibb"]\n', "parameters[0].values[1]",
     "unknown method"),
    ("method-range", '[[parameters]]\nkey = "method"\nuniform = [0.0, 1.0]\ndraws = 2\n', "parameters[0].uniform", "method"),
    ("key-missing-under-a-method", '[[parameters]]\nkey = "method"\nvalues = ["exponential", "khatib"]\n'
     '[[parameters]]\nkey = "controller.terms[2].k_v"\nvalues = [4.0]\n', "parameters[1].key", "under method 'khatib'"),
    ("same-key-twice", '[[parameters]]\nkey = "obstacles[*].radius"\nvalues = [5.0]\n'
     '[[parameters]]\nkey = "obstacles[1].radius"\nname = "r1"\nvalues = [6.0]\n', "parameters[1].key", "already"),
    ("same-column-twice", '[[parameters]]\nkey = "agents.speed_scale"\nvalues = [1.0]\n'
     '[[parameters]]\nkey = "agents.speed_offset"\nname = "agents.speed_scale"\nvalues = [0.0]\n', "parameters[1].name",
     "column"),
    ("reserved-column", '[[parameters]]\nkey = "agents.speed_scale"\nname = "status"\nvalues = [1.0]\n',
     "parameters[0].name", "column"),
    ("zero-repetitions", 'repetitions = 0\n', "repetitions", "greater than or equal to 1"),
    ("negative-seed", 'seed = -1\n', "seed", "greater than or equal to 0"),
]


@pytest.mark.parametrize("body, key, reason", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_a_malformed_sweep_is_refused_before_anything_runs(tmp_path, capsys, body, key, reason):
    scenario_file(tmp_path)
    path = sweep_file(tmp_path, body)
    with pytest.raises(ScenarioError) as e:
        Sweep.load(path)
    assert e.value.source == str(path) and e.value.key == key, str(e.value)
    assert reason in e.value.reason, str(e.value)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == BAD_INPUT
    err = capsys.readouterr().err
    assert str(path) in err and key in err
    assert not out.exists()


def test_a_missing_base_is_refused(tmp_path):
    path = sweep_file(tmp_path, "", base="nowhere.toml")
    with pytest.raises(ScenarioError) as e:
        Sweep.load(path)
    assert (e.value.source, e.value.key, e.value.value) == (str(path), "base", "nowhere.toml")
    with pytest.raises(ScenarioError) as e:
        Sweep.load(tmp_path / "no-such-sweep.toml")
    assert "no such file or built-in sweep" in str(e.value)


def test_bad_command_lines_are_refused(tmp_path, capsys):
    scenario_file(tmp_path)
    path = sweep_file(tmp_path, "")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "0"]) == BAD_INPUT
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--scheduler", "tcp://127.0.0.1:1"]) == BAD_INPUT
    assert main(["sweep", "--out", str(out)]) == BAD_INPUT
    assert "--workers" in capsys.readouterr().err
    assert not out.exists()


def test_list_and_dry_run(tmp_path, capsys):
    assert main(["sweep", "--list"]) == 0
    assert "paper-methods" in capsys.readouterr().out
    assert main(["sweep", "paper-methods", "--dry-run", "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "900 runs" in out and "khatib" in out
    assert not (tmp_path / "out").exists()


# ---- running a sweep -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory):
    """GRID run through shoal.sweep on a local cluster of two workers: (sweep, folder, table)."""
    directory = tmp_path_factory.mktemp("grid")
    scenario_file(directory)
    sweep = Sweep.load(sweep_file(directory, GRID))
    out = directory / "out"
    table = shoal.sweep(sweep_file(directory, GRID), out, workers=2, progress=False)
    return sweep, out, table


def test_sweep_from_python_returns_one_row_per_run_with_the_metrics_of_the_run_alone(grid_sweep):
    sweep, out, table = grid_sweep
    assert isinstance(table, pd.DataFrame)
    assert list(table["run_id"]) == [r.id for r in sweep.runs()]  # every run once, in run order
    assert (table["status"] == "ok").all() and table["error"].isna().all()
    assert list(table["radius_m"]) == [5.0] * 4 + [7.5] * 4
    assert list(table["method"]) == ["exponential", "exponential", "khatib", "khatib"] * 2
    assert list(table["run_seed"]) == [0, 1] * 4
    assert_metrics_as_alone(sweep, table)
    assert table["worker"].str.startswith("tcp://127.0.0.1:").all()
    # one Parquet file per run, each a one-row table with the sweep's schema (units in its metadata)
    files = sorted(results_dir(out).glob("*.parquet"))
    assert sorted(p.stem for p in files) == sorted(table["run_id"])
    part = pq.read_table(files[0])
    assert part.num_rows == 1 and part.schema.equals(sweep.schema(), check_metadata=True)
    assert part.schema.field("min_clearance_m").metadata == {b"unit": b"m"}
    assert not [p for p in out.rglob(".*") if p.name != ".lock"]  # no temporary files left


def test_the_folder_holds_the_resolved_sweep_the_summary_and_the_figures(grid_sweep):
    sweep, out, table = grid_sweep
    assert comparable(read_results(out)).equals(comparable(table))  # from the folder alone
    assert [r.id for r in Sweep.load(out / "sweep.toml").runs()] == [r.id for r in sweep.runs()]
    assert Scenario.load(out / "base.toml").agents.position_jitter == 0.5
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary["parameter"]) == ["(all)", "radius_m", "radius_m", "method", "method"]
    assert list(summary["runs"]) == [8, 4, 4, 4, 4]
    combos = pd.read_csv(out / "combinations.csv")
    assert len(combos) == 4 and list(combos["runs"]) == [2] * 4
    for name in ("success", "clearance"):
        assert (out / f"{name}.png").read_bytes()[:8] == PNG_MAGIC
        assert (out / f"{name}.svg").read_text(encoding="utf-8").lstrip().startswith("<?xml")
    khatib = table[table["method"] == "khatib"]["min_clearance_m"]
    assert summary.loc[4, "clearance_q50_m"] == pytest.approx(float(khatib.median()))


def test_running_a_finished_sweep_again_runs_nothing(grid_sweep, capsys):
    sweep, out, table = grid_sweep
    before = {p.name: p.stat().st_mtime_ns for p in results_dir(out).glob("*.parquet")}
    assert main(["sweep", str(sweep.source), "--out", str(out), "--no-figures"]) == 0
    assert "8 of 8 runs already had a result" in capsys.readouterr().out
    assert {p.name: p.stat().st_mtime_ns for p in results_dir(out).glob("*.parquet")} == before


def test_rows_are_never_counted_twice_and_other_sweeps_rows_are_ignored(grid_sweep, tmp_path):
    sweep, out, table = grid_sweep
    copy = tmp_path / "copy"
    shutil.copytree(out, copy)
    first = results_dir(copy) / f"{table['run_id'][0]}.parquet"
    shutil.copy(first, results_dir(copy) / "copied-by-hand.parquet")  # the same run twice
    other = table.iloc[:1].drop(columns=["success"]).assign(run_id="0" * 20, method=None)
    other.to_parquet(results_dir(copy) / f"{'0' * 20}.parquet")  # a run of another sweep
    (results_dir(copy) / ".half-written.parquet.partial").write_bytes(b"PAR1")  # an interrupted write
    again = read_table(copy, sweep)
    assert comparable(again).equals(comparable(table))


def test_a_failing_run_is_recorded_with_its_error_and_the_others_complete(tmp_path, capsys):
    """Damping of 80/s is stable at dt = 20 ms and unstable at 30 ms (c2γ·dt = 2.4 > 2): each value is good
    alone, their combination is refused when its run comes; the sweep goes on."""
    scenario_file(tmp_path)
    path = sweep_file(tmp_path, """
[[parameters]]
key = "integrator.dt"
name = "dt"
values = [0.02, 0.03]
[[parameters]]
key = "controller.terms[4].c2_gamma"
name = "damping"
values = [0.21081851067789195, 80.0, 0.3]
""")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2"]) == 1
    printed = capsys.readouterr().out
    assert "failed" in printed and "unstable" in printed
    table = read_results(out)
    assert len(table) == 6
    failed = table[table["status"] == "failed"]
    assert list(failed["damping"]) == [80.0] and list(failed["dt"]) == [0.03]
    assert failed["error"].str.startswith("ScenarioError: ").all() and failed["error"].str.contains("c2_gamma").all()
    assert failed["min_clearance_m"].isna().all() and not failed["success"].any()
    ok = table[table["status"] == "ok"]
    assert len(ok) == 5 and ok["error"].isna().all()
    assert_metrics_as_alone(Sweep.load(path), ok)
    assert pd.read_csv(out / "summary.csv").loc[0, "failed"] == 1
    # --retry-failed runs them again: they fail again, and are still recorded once
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--retry-failed", "--no-figures"]) == 1
    again = read_results(out)
    assert len(again) == 6 and list(again["run_id"]) == list(table["run_id"])
    pd.testing.assert_frame_equal(comparable(again), comparable(table))


def test_a_folder_in_use_is_refused(tmp_path, capsys):
    from shoal.studies.sweep.results import _locked

    scenario_file(tmp_path)
    path = sweep_file(tmp_path, "")
    out = tmp_path / "out"
    out.mkdir()
    with _locked(out):
        assert main(["sweep", str(path), "--out", str(out)]) == BAD_INPUT
    assert "in use by another shoal sweep" in capsys.readouterr().err
    assert not results_dir(out).exists() or not list(results_dir(out).iterdir())


def test_success_criteria_and_summary_statistics(grid_sweep):
    sweep, _, table = grid_sweep
    low, high = wilson(8, 10)
    assert (round(low, 4), round(high, 4)) == (0.4902, 0.9433)  # Wilson 1927, z = 1.96
    assert all(np.isnan(wilson(0, 0)))  # no completed runs, no rate
    # the short runs do not arrive: no success
    assert not table["success"].any()
    frame = table.copy()
    frame["all_arrived"] = pd.array([True] * 8, dtype="boolean")
    strict = Sweep.from_dict({"name": "x", "base": "short.toml", "success": {"min_clearance_m": 1e9}},
                             root=Path(sweep.source).parent)
    from shoal.studies.sweep.results import success_column

    # Every AUV came in once, but not every one is in at the end: no success.
    frame["all_in_at_end"] = pd.array([False] * 8, dtype="boolean")
    assert not success_column(frame, sweep.success).any()
    frame["all_in_at_end"] = pd.array([True] * 8, dtype="boolean")
    assert success_column(frame, sweep.success).all()
    assert not success_column(frame, strict.success).any()
    frame["success"] = success_column(frame, sweep.success)
    summary = summarize(sweep, frame)
    assert summary.loc[0, "success_rate"] == 1.0 and summary.loc[0, "successes"] == 8
    assert summary.loc[0, "clearance_q05_m"] == pytest.approx(frame["min_clearance_m"].quantile(0.05))


# ---- interruption, crash and a killed worker -------------------------------------------------------------


@contextlib.contextmanager
def processes():
    """Starts subprocesses, each in its own session; kills every one of them (and their children) at
    the end, whatever happens."""
    started: list[subprocess.Popen] = []

    def start(args: list[str], log: Path) -> subprocess.Popen:
        with open(log, "wb") as f:
            proc = start_interruptible(args, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        started.append(proc)
        return proc

    try:
        yield start
    finally:
        for proc in started:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=10)


def shoal_cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "shoal.cli", *args]


def wait_for(condition, timeout: float, what: str, proc: subprocess.Popen | None = None, log: Path | None = None):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"exited with {proc.returncode} before {what}:\n{log.read_text() if log else ''}")
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}:\n{log.read_text() if log else ''}")


def n_results(out: Path) -> int:
    directory = results_dir(out)
    # Finished results only: a write in progress is a hidden temporary file.
    return len([p for p in directory.glob("*.parquet") if not p.name.startswith(".")]) if directory.is_dir() else 0


def finished_by(out: Path) -> set[str]:
    """The addresses of the workers that wrote the finished results so far."""
    files = [p for p in results_dir(out).glob("*.parquet") if not p.name.startswith(".")] if results_dir(out).is_dir() else []
    return {w for p in files for w in pd.read_parquet(p, columns=["worker"])["worker"]}


SLOW = """
repetitions = 4
[set]
"agents.position_jitter" = 0.5
[[parameters]]
key = "obstacles[*].radius"
values = [5.0, 7.5]
[[parameters]]
key = "agents.speed_scale"
values = [0.5, 1.0]
"""


@pytest.fixture(scope="module")
def slow_sweep(tmp_path_factory):
    """SLOW (16 runs of about 0.3 s) run without interruption: (sweep file, table)."""
    directory = tmp_path_factory.mktemp("slow")
    slow_file(directory)
    path = sweep_file(directory, SLOW, base="slow.toml")
    assert main(["sweep", str(path), "--out", str(directory / "out"), "--workers", "2", "--no-figures"]) == 0
    return path, read_results(directory / "out")


@pytest.mark.parametrize("how", ["ctrl-c", "crash"])
def test_an_interrupted_sweep_resumed_ends_with_the_same_table(slow_sweep, tmp_path, how):
    path, uninterrupted = slow_sweep
    out = tmp_path / "out"
    log = tmp_path / "sweep.log"
    with processes() as start:
        proc = start(shoal_cli("sweep", str(path), "--out", str(out), "--workers", "2", "--no-figures"), log)
        wait_for(lambda: n_results(out) >= 3, 60, "the first results", proc, log)
        if how == "ctrl-c":
            interrupt(proc)
            assert proc.wait(timeout=30) == 130
        else:  # the sweep and its workers die at once
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    partial = n_results(out)
    assert 3 <= partial < len(uninterrupted), "the sweep was not interrupted in the middle"
    done = read_results(out)  # what was recorded before the interruption is complete and correct
    pd.testing.assert_frame_equal(comparable(done), comparable(uninterrupted[uninterrupted["run_id"].isin(done["run_id"])]))
    assert main(["sweep", str(path), "--out", str(out), "--workers", "2", "--no-figures"]) == 0
    resumed = read_results(out)
    assert len(resumed) == len(uninterrupted) == n_results(out)
    pd.testing.assert_frame_equal(comparable(resumed), comparable(uninterrupted))
    assert (out / "summary.csv").read_bytes() == (Path(path).parent / "out" / "summary.csv").read_bytes()


def test_a_sweep_on_a_dask_cluster_survives_a_killed_worker(tmp_path):
    """A real scheduler and two worker processes on 127.0.0.1; one worker is killed in the middle of
    the sweep: every run's result is there exactly once, with the metrics of the run alone."""
    from distributed import Client

    slow_file(tmp_path)
    path = sweep_file(tmp_path, SLOW, base="slow.toml")
    sweep = Sweep.load(path)
    out = tmp_path / "out"
    scheduler_file = tmp_path / "scheduler.json"
    with processes() as start:
        start([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0",
               "--no-dashboard", "--scheduler-file", str(scheduler_file)], tmp_path / "scheduler.log")
        wait_for(lambda: scheduler_file.exists() and scheduler_file.stat().st_size > 0, 60, "the scheduler")
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        workers = {}
        for name in ("w0", "w1"):
            workers[name] = start([sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file",
                                   str(scheduler_file), "--nworkers", "1", "--nthreads", "1", "--name", name,
                                   "--host", "127.0.0.1", "--no-dashboard", "--local-directory", str(tmp_path / name)],
                                  tmp_path / f"{name}.log")
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            names = {addr: info["name"] for addr, info in client.scheduler_info()["workers"].items()}
        log = tmp_path / "sweep.log"
        proc = start(shoal_cli("sweep", str(path), "--out", str(out), "--scheduler", address), log)
        # Killed only once it has finished a run, so it is known to take work and the kill lands mid-sweep
        # however the scheduler happened to share the first tasks.
        w0 = next(addr for addr, name in names.items() if name == "w0")
        wait_for(lambda: w0 in finished_by(out), 90, "a result from w0", proc, log)
        os.killpg(workers["w0"].pid, signal.SIGKILL)
        killed_at = n_results(out)
        assert proc.wait(timeout=120) == 0, log.read_text()
    assert killed_at < len(sweep.runs()), "the worker was not killed in the middle of the sweep"
    table = read_results(out)
    assert sorted(table["run_id"]) == sorted(r.id for r in sweep.runs())  # every run, exactly once
    assert n_results(out) == len(sweep.runs())
    assert (table["status"] == "ok").all()
    by = table["worker"].map(names)
    assert set(by) == {"w0", "w1"} and (by == "w1").sum() > (by == "w0").sum()  # w1 finished the sweep
    assert_metrics_as_alone(sweep, table)


@pytest.mark.parametrize(("runs", "threads"), [(0, 2), (1, 2), (16, 2), (200, 2), (1000, 2), (900, 8), (5, 1)])
def test_batches_cover_every_run_once_in_order_largest_first(runs, threads):
    from shoal.studies.sweep.cluster import MAX_BATCH, batches

    cut = batches(list(range(runs)), threads)
    assert [r for batch in cut for r in batch] == list(range(runs))  # every run once, in run order
    sizes = [len(b) for b in cut]
    assert all(1 <= s <= MAX_BATCH for s in sizes)
    assert sizes == sorted(sizes, reverse=True)
    if runs >= 8 * threads:
        assert sizes[-threads:] == [1] * threads  # the last tasks leave no worker waiting long
        assert len(cut) < runs  # shared: fewer tasks than runs
