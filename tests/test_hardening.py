"""Each class of hostile input or fault found against Shoal: refused cleanly (exit 2, one message naming
file, key, value and the name meant), stopped when it diverges (exit 3, strict JSON), never a lost run."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from shoal import Controller, Scenario, ScenarioError
from shoal._core import ParameterError
from shoal.cli import BAD_INPUT, DIVERGED, main
from shoal.errors import RunDiverged, StepWarning, UnknownKey
from shoal.running.driver import simulate
from shoal.spec.limits import MAX_RUNS, MAX_STEPS
from shoal.spec.scenario import BUILTIN_DIR
from shoal.studies.sweep import Sweep

PAPER_TEXT = (BUILTIN_DIR / "paper.toml").read_text(encoding="utf-8")
#: The issue's typo: a damping of 150/s at dt = 20 ms.
TYPO = ["--set", "integrator.duration=20", "--set", "controller.terms[4].c2_gamma=150"]


def strict_json(path: Path) -> object:
    """The JSON at ``path``, parsed by a strict parser: NaN, Infinity and -Infinity are refused."""
    def refuse(constant):
        raise AssertionError(f"{path} holds {constant}")

    return json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)


def one_error_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert "Traceback" not in err
    return lines[0]


# ---- divergence --------------------------------------------------------------------------------------------


def test_the_issues_typo_is_refused_before_it_runs(tmp_path, capsys):
    assert main(["run", "paper", *TYPO, "--out", str(tmp_path / "out")]) == BAD_INPUT
    line = one_error_line(capsys.readouterr().err)
    assert "controller.terms[4].c2_gamma = 150.0" in line and "unstable" in line and "dt below" in line
    assert not (tmp_path / "out").exists()


def pair_flown(dt: float, duration: float = 100.0) -> tuple[list[str], np.ndarray]:
    """Two AUVs 7.5 m apart at rest under the paper's formation and damping terms alone: the warnings said
    when the scenario is read, and their separation at each recorded step (m)."""
    data = Scenario.load("paper").to_dict()
    data["controller"]["terms"] = [t for t in data["controller"]["terms"] if t["type"] in ("formation", "damping")]
    data["agents"] = {"positions": [[0.0, 0.0], [7.5, 0.0]]}
    data["obstacles"], data["provenance"] = [], {}
    data["integrator"] = {"dt": dt, "duration": duration, "record_every": 1}
    data.pop("engine_tables", None)
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        scenario = Scenario.from_dict(data, source="pair.toml")
    run = simulate(scenario)
    return [str(w.message) for w in said if issubclass(w.category, StepWarning)], np.linalg.norm(run.positions[:, 1] - run.positions[:, 0], axis=1)


def test_a_step_too_coarse_for_the_formation_is_said_and_what_it_says_happens():
    """A user's dt = 5 s passed every check and flew into 14 collisions. A dt past the formation's bound is
    now said when the scenario is read, naming the bound; past it a pair does not settle at the spacing
    (7 m) but flies apart, and well within it the same pair settles (the bound is the step's stability
    test on the pair's relative motion, the simulation is the engine's)."""
    said, _ = pair_flown(5.0, duration=500.0)
    assert len(said) == 1 and "integrator.dt = 5 s is too coarse for the formation (controller.terms[0])" in said[0]
    limit = float(re.search(r"a dt below ([0-9.]+) s", said[0]).group(1))
    assert 0.3 < limit < 1.0, said[0]
    said, separation = pair_flown(1.15 * limit)
    assert said and abs(separation[-1] - 7.0) > 1.0, separation[-1]
    said, separation = pair_flown(0.5 * limit)
    assert not said and abs(separation[-1] - 7.0) < 1e-3, separation[-1]
    assert not pair_flown(0.02)[0]


def test_a_target_range_so_small_its_square_is_zero_is_refused_by_name():
    """L_g = 1e-300 squares to 0.0: the well's stiffness is infinite, refused naming l_g (it divided by zero)."""
    with pytest.raises(ScenarioError) as error:
        Scenario.load("paper").with_changes(**{"controller.terms[3].l_g": 1e-300})
    assert error.value.key == "controller.terms[3].l_g" and "infinite stiffness" in str(error.value)


@pytest.fixture
def unchecked_stability(monkeypatch):
    """The dt check off, so that the engine's own guard meets the divergence it exists for."""
    monkeypatch.setattr(Scenario, "_check_stability", lambda self, source: None)


def test_a_diverging_run_stops_at_once_with_exit_3_and_strict_json(tmp_path, capsys, unchecked_stability):
    out = tmp_path / "out"
    assert main(["run", "paper", *TYPO, "--out", str(out), "--no-figures"]) == DIVERGED
    captured = capsys.readouterr()
    line = one_error_line(captured.err)
    assert "diverged at step" in line and "AUV " in line and "likely cause" in line and "dt = 0.02" in line
    metrics = strict_json(out / "paper" / "metrics.json")
    diverged = metrics["diverged"]
    assert metrics["success"] is False and metrics["all_arrived"] is False
    assert 0 <= diverged["auv"] < 10 and 1 <= diverged["step"] < 1000
    assert metrics["steps"] == diverged["step"] - 1 < 1000
    for value in metrics["path_length_m"] + metrics["control_effort_m2_s3"]:
        assert math.isfinite(value)
    import pyarrow.parquet as pq

    trajectory = pq.read_table(out / "paper" / "trajectory.parquet").to_pandas()
    assert np.isfinite(trajectory.drop(columns=["agent", "step"]).to_numpy()).all()
    assert trajectory["step"].max() < diverged["step"]  # nothing recorded past the last sound step
    assert "diverged" in captured.out  # the summary says so instead of showing measures


def test_simulate_raises_naming_the_auv_and_the_step(unchecked_stability):
    scenario = Scenario.load("paper").with_changes(**{"controller.terms[4].c2_gamma": 150.0, "integrator.duration": 20.0})
    with pytest.raises(RunDiverged) as info:
        simulate(scenario, threads=1)
    d = info.value.divergence
    assert d["quantity"] in ("position", "velocity", "control") and d["step"] >= 1
    # The same step whatever the thread count: the guard is part of the deterministic loop.
    with pytest.raises(RunDiverged) as again:
        simulate(scenario, threads=2)
    assert again.value.divergence == d


def test_a_stiff_target_well_is_refused_by_the_dt_check():
    with pytest.raises(ScenarioError) as info:
        Scenario.load("paper").with_changes(**{"controller.terms[3].lambda": 1e9, "controller.terms[3].l_g": 1.0})
    assert info.value.key == "controller.terms[3].lambda" and "unstable" in info.value.reason


# ---- limits: unbounded work from a small file ----------------------------------------------------------------


@pytest.mark.parametrize("changes, key", [
    ({"integrator.dt": 1e-300}, "integrator.duration"),
    ({"integrator.duration": 1e308}, "integrator.duration"),
    ({"integrator.record_every": 2**64}, "integrator.record_every"),
    ({"agents.grid.count": 10**12}, "agents.grid.count"),
    ({"seed": 2**63}, "seed"),
    ({"name": "pa\x00per"}, "name"),
    ({"name": ".hidden"}, "name"),
    ({"target.safe_radius": 1e300}, "target.safe_radius"),
])
def test_sizes_steps_and_numbers_beyond_the_limits_are_refused(changes, key):
    with pytest.raises(ScenarioError) as info:
        Scenario.load("paper-acoustic").with_changes(**changes)
    assert info.value.key == key


def test_a_sweep_too_large_is_refused_before_it_is_listed(tmp_path, capsys):
    for extra in ("repetitions = 1000000000\n", "[[parameters]]\nkey = \"agents.speed_scale\"\nuniform = [0.1, 1.0]\ndraws = 100000000\n",
                  "repetitions = 1000\n[[parameters]]\nkey = \"agents.speed_scale\"\nlinspace = [0.1, 1.0]\ncount = 1000\n"):
        path = tmp_path / "big.toml"
        path.write_text('name = "big"\nbase = "paper"\n' + extra, encoding="utf-8")
        assert main(["sweep", str(path), "--dry-run"]) == BAD_INPUT
        assert "Traceback" not in capsys.readouterr().err
    assert MAX_RUNS < 10**6


# ---- strict types and clean refusals -------------------------------------------------------------------------------


@pytest.mark.parametrize("old, new, key", [
    ("dt = 0.02", "dt = true", "integrator.dt"),
    ("dt = 0.02", 'dt = "0.02"', "integrator.dt"),
    ("radius = 5.0", "radius = true", "obstacles[0].radius"),
    ("record_every = 1", "record_every = true", "integrator.record_every"),
    ("seed = 0", "seed = false", "seed"),
])
def test_no_bool_or_string_becomes_a_number(tmp_path, old, new, key):
    assert old in PAPER_TEXT
    path = tmp_path / "s.toml"
    path.write_text(PAPER_TEXT.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        Scenario.load(path)
    assert info.value.key == key


@pytest.mark.parametrize("content", [b"name = \"\xff\xfe\"\n", b"a = " + b"[" * 3000 + b"]" * 3000 + b"\n",
                                     b"[a]\n" + b"".join(b"[a" + b".b" * k + b"]\n" for k in range(1, 40)),
                                     b"x = " + b"[" * 100 + b"1" + b"]" * 100 + b"\n"])
def test_encodings_and_nesting_are_refused_cleanly(tmp_path, capsys, content):
    path = tmp_path / "s.toml"
    path.write_bytes(content)
    assert main(["validate", str(path)]) == BAD_INPUT
    assert str(path) in one_error_line(capsys.readouterr().err)


@pytest.mark.parametrize("argv", [
    ["run", "swarm", "--n", "0"], ["run", "swarm", "--n", "-5"], ["run", "swarm", "--obstacles", "-1"],
    ["run", "swarm", "--seed", "-1"], ["run", "paper", "--threads", "0"], ["run", "paper", "--threads", "-1"],
    ["run", "paper", "--threads", "1000000"], ["bench", "--n", "0"],
])
def test_out_of_range_arguments_exit_2(argv, tmp_path):
    with pytest.raises(SystemExit) as info:
        main(argv + ["--out", str(tmp_path / "out")] if argv[0] == "run" else argv)
    assert info.value.code == BAD_INPUT
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("item, key", [("=1", "--set"), ("integrator.dt", "--set"), ("obstacles[x].radius=1", "obstacles[x].radius"),
                                      ("obstacles[0].radious=1", "obstacles[0].radious"), ("integrator.dt=[[[", "--set integrator.dt")])
def test_bad_set_items_are_refused_cleanly(item, key, tmp_path, capsys):
    assert main(["run", "paper", "--set", item, "--out", str(tmp_path / "out")]) == BAD_INPUT
    assert key in one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "out").exists()


def test_set_takes_the_readmes_wildcards():
    changed = Scenario.load("paper").with_changes(**{"obstacles[*].radius": 4.0})
    assert {o.radius for o in changed.obstacles} == {4.0}


def test_with_changes_raises_scenario_errors_with_the_key_meant():
    paper = Scenario.load("paper")
    with pytest.raises(UnknownKey) as info:  # also a KeyError, as a missing key of a mapping
        paper.with_changes(**{"integrator.durtion": 3.0})
    assert isinstance(info.value, ScenarioError) and isinstance(info.value, KeyError)
    assert info.value.suggestion == "integrator.duration" and "did you mean 'integrator.duration'?" in str(info.value)
    for key in ("", "a..b", "obstacles[", "[*]"):
        with pytest.raises(ScenarioError):
            paper.with_changes(**{key: 1.0})


# ---- messages that name what was meant ------------------------------------------------------------------------------


def test_a_misspelt_required_key_is_named_with_the_key_meant(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(PAPER_TEXT.replace("radius = 5.0", "raduis = 5.0", 1), encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        Scenario.load(path)
    assert (info.value.key, info.value.suggestion) == ("obstacles[0].raduis", "radius")
    path.write_text(PAPER_TEXT.replace("duration = ", "durration = ", 1), encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        Scenario.load(path)
    assert (info.value.key, info.value.suggestion) == ("integrator.durration", "duration")


def test_a_misspelt_builtin_is_named(capsys):
    assert main(["validate", "papr"]) == BAD_INPUT
    assert "did you mean 'paper'?" in one_error_line(capsys.readouterr().err)
    with pytest.raises(ScenarioError) as info:
        Sweep.load("paper-method")
    assert info.value.suggestion == "paper-methods"


@pytest.mark.parametrize("source", [5, None, b"paper", {"name": "paper"}])
def test_a_source_that_is_not_a_name_or_path_is_a_scenario_error(source):
    with pytest.raises(ScenarioError, match="a built-in name or a file path, not a value of type") as e:
        Scenario.load(source)
    assert e.value.value == source
    assert ("Scenario.from_dict" in str(e.value)) == isinstance(source, dict)
    with pytest.raises(ScenarioError, match="a sweep is loaded from a built-in name or a file path"):
        Sweep.load(source)


def test_a_name_too_long_for_the_file_system_is_a_scenario_error():
    # Longer than any file name may be (255 bytes here): the folder check must not raise OSError.
    for load in (Scenario.load, Sweep.load):
        with pytest.raises(ScenarioError, match="cannot be read: File name too long") as e:
            load("x" * 10_000)
        assert e.value.source == "x" * 10_000
        assert len(str(e.value)) < 1_000, "the message repeats the whole name"


def test_a_huge_unknown_key_is_named_cut_short():
    data = Scenario.load("paper").to_dict()
    data["k" * 5_000] = 1
    with pytest.raises(ScenarioError) as e:
        Scenario.from_dict(data)
    assert "k" * 100 in str(e.value) and "unknown key" in str(e.value) and len(str(e.value)) < 1_000


def test_validate_checks_every_file(tmp_path, capsys):
    bad1, bad2, good = tmp_path / "a.toml", tmp_path / "b.toml", tmp_path / "c.toml"
    bad1.write_text(PAPER_TEXT.replace("dt = 0.02", "dt = -1.0"), encoding="utf-8")
    bad2.write_text(PAPER_TEXT.replace("radius = 5.0", "raduis = 5.0", 1), encoding="utf-8")
    good.write_text(PAPER_TEXT, encoding="utf-8")
    assert main(["validate", str(bad1), str(good), str(bad2)]) == BAD_INPUT
    captured = capsys.readouterr()
    assert str(bad1) in captured.err and str(bad2) in captured.err and str(good) in captured.out


def test_provenance_of_a_key_that_does_not_exist_is_refused():
    data = tomllib.loads(PAPER_TEXT)
    data["provenance"]["integrator.dtt"] = "assumed"
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data)
    assert info.value.suggestion == "integrator.dt" and "provenance" in info.value.key


def test_repeated_sweep_values_are_refused():
    with pytest.raises(ScenarioError) as info:
        Sweep.from_dict({"name": "s", "base": "paper", "parameters": [{"key": "obstacles[0].radius", "values": [5, 5.0]}]})
    assert info.value.key == "parameters[0].values[1]"


def test_console_markup_in_descriptions_is_shown_as_written(capsys):
    assert main(["scenarios", "--details"]) == 0
    assert "[controller.escape]" in capsys.readouterr().out


# ---- science: currents and the controller ---------------------------------------------------------------------------


def cf_current(path: Path, units: str, raw_times: list[float], values: np.ndarray | None = None) -> Path:
    xs, ys = np.array([-1000.0, 1000.0]), np.array([-1000.0, 1000.0])
    speeds = np.array([0.0, 1.0, 2.0])[: len(raw_times)]
    data = np.zeros((len(raw_times), 2, 2)) + speeds[:, None, None] if values is None else values
    ds = xr.Dataset({"u": (["time", "x", "y"], data), "v": (["time", "x", "y"], np.zeros_like(data))},
                    coords={"x": xs, "y": ys, "time": ("time", np.asarray(raw_times, dtype=float), {"units": units})})
    ds.to_netcdf(path, engine="scipy")
    return path


def with_current(path: Path) -> Scenario:
    return Scenario.from_dict({**Scenario.load("paper").to_dict(), "current": {"type": "gridded", "file": str(path)}})


@pytest.mark.parametrize("units, raw, seconds", [("seconds since 2000-01-01", [0.0, 60.0, 120.0], [0.0, 60.0, 120.0]),
                                                  ("hours since 2000-01-01 00:00:00", [0.0, 1.0, 2.0], [0.0, 3600.0, 7200.0]),
                                                  ("minutes", [0.0, 2.0, 4.0], [0.0, 120.0, 240.0])])
def test_a_cf_encoded_time_axis_is_read_in_seconds(tmp_path, units, raw, seconds):
    path = cf_current(tmp_path / "c.nc", units, raw)
    scenario = with_current(path)
    assert scenario.current_grid["times"] == seconds
    q = np.zeros((1, 2))
    # The field changes in time (it is not frozen at its first slice): 1 m/s at the second sample.
    assert scenario.compiled.current(q, seconds[1])[0, 0] == pytest.approx(1.0)
    assert scenario.compiled.current(q, 0.5 * seconds[1])[0, 0] == pytest.approx(0.5)


def test_a_current_with_infinity_or_a_time_in_months_is_refused(tmp_path):
    values = np.zeros((3, 2, 2))
    values[1, 0, 1] = np.inf  # (NaN is land: still water, docs/currents.md)
    for path in (cf_current(tmp_path / "inf.nc", "seconds", [0.0, 1.0, 2.0], values),
                 cf_current(tmp_path / "months.nc", "months since 2000-01-01", [0.0, 1.0, 2.0])):
        with pytest.raises(ScenarioError) as info:
            with_current(path)
        assert info.value.key.startswith("current.")  # the variables or the time axis, with the file named
        assert str(path.name) in str(info.value)


def test_the_controller_refuses_a_state_that_is_not_finite():
    controller = Controller("paper")
    q, p = Scenario.load("paper").initial_state()
    q[3, 1] = np.nan
    with pytest.raises(ParameterError, match=r"q\[3\]"):
        controller.control(q, p)
    with pytest.raises(ParameterError, match="p_i"):
        controller.control_one(q[0], np.array([np.inf, 0.0]), q[1:3], p[1:3])
    with pytest.raises(ParameterError, match=r"neighbour_q\[2\]"):
        controller.control_one(q[0], p[0], q[1:4], p[1:4])


def test_auvs_are_numbered_from_0_in_metrics_figures_and_replay():
    from shoal.seeing.figures import tracks_figure
    from shoal.seeing.replay import _asset

    run = simulate(Scenario.load("paper").with_changes(**{"integrator.duration": 1.0}))
    labels = [line.get_label() for line in tracks_figure(run).axes[0].get_lines() if line.get_label().startswith("AUV")]
    assert labels[:2] == ["AUV 0", "AUV 1"] and "AUV 10" not in labels
    viewer = _asset("viewer.js")
    assert '"AUV " + id;' in viewer and "(id + 1)" not in viewer


# ---- run folders ------------------------------------------------------------------------------------------------------


def run_paper(out: Path, *args: str) -> int:
    return main(["run", *args, "--out", str(out), "--no-figures", "--set", "integrator.duration=1"])


def test_a_copy_of_paper_never_replaces_runs_paper(tmp_path, capsys):
    out = tmp_path / "runs"
    assert run_paper(out, "paper") == 0
    kept = (out / "paper" / "metrics.json").read_bytes()
    (out / "paper" / "notes.txt").write_text("mine")
    mine = tmp_path / "mine.toml"
    capsys.readouterr()
    main(["show", "paper"])
    mine.write_text(capsys.readouterr().out, encoding="utf-8")
    assert run_paper(out, str(mine)) == 0
    assert "holds a run of another scenario or source" in capsys.readouterr().out
    assert (out / "paper" / "notes.txt").read_text() == "mine" and (out / "paper" / "metrics.json").read_bytes() == kept
    assert strict_json(out / "paper-2" / "run.json")["source"] == f"file {mine.resolve()} --set integrator.duration=1"
    assert run_paper(out, str(mine)) == 0  # the same file again: its own folder is replaced
    assert sorted(p.name for p in out.iterdir()) == ["paper", "paper-2"]
    assert run_paper(out, "paper") == 0  # the built-in again: its own folder, replaced, the user's file kept
    assert (out / "paper" / "notes.txt").read_text() == "mine"
    assert run_paper(out, str(mine), "--overwrite") == 0
    assert strict_json(out / "paper" / "run.json")["source"].startswith(f"file {mine.resolve()}")
    assert (out / "paper" / "notes.txt").read_text() == "mine"


def test_a_file_in_the_way_is_never_moved(tmp_path, capsys):
    out = tmp_path / "runs"
    out.mkdir()
    (out / "paper").write_text("not a run")
    assert run_paper(out, "paper") == 0
    assert (out / "paper").read_text() == "not a run" and (out / "paper-2" / "metrics.json").is_file()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    assert run_paper(out, "paper", "--overwrite") == BAD_INPUT
    assert (out / "paper").read_text() == "not a run"


def test_a_dead_scheduler_writes_nothing(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert main(["sweep", "paper-methods", "--out", str(out), "--scheduler", "tcp://127.0.0.1:9"]) == BAD_INPUT
    assert "--scheduler" in capsys.readouterr().err
    assert not out.exists()


def test_workers_beyond_the_limits_are_refused(capsys):
    for workers in ("0", "-3", "100000"):
        assert main(["sweep", "paper-methods", "--workers", workers, "--out", "/nonexistent/never"]) == BAD_INPUT
        assert "--workers" in one_error_line(capsys.readouterr().err)


def test_record_every_zero_is_refused_not_replaced():
    with pytest.raises(ScenarioError):
        simulate("paper", record_every=0)
    with pytest.raises(ScenarioError):
        simulate("paper", threads=0)
    assert MAX_STEPS >= 10**8 and os.cpu_count()


# ---- round two: integers, arithmetic before range checks, derived values ---------------------------------------


LONG = "9" * 5000  # beyond Python's 4,300-digit conversion limit


def test_an_integer_literal_too_long_to_convert_is_bad_input_everywhere(tmp_path, capsys):
    scenario = tmp_path / "s.toml"
    scenario.write_text(PAPER_TEXT.replace("seed = 0", f"seed = {LONG}", 1), encoding="utf-8")
    sweep = tmp_path / "w.toml"
    sweep.write_text(f'name = "w"\nbase = "paper"\n[set]\n"seed" = {LONG}\n', encoding="utf-8")
    for argv, where in ((["validate", str(scenario)], f"{scenario}: seed"), (["sweep", str(sweep), "--dry-run"], f"{sweep}: seed"),
                        (["run", "paper", "--set", f"seed={LONG}", "--out", str(tmp_path / "o")], "--set seed")):
        assert main(argv) == BAD_INPUT
        line = one_error_line(capsys.readouterr().err)
        assert where in line and "digits" in line, line
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("changes, key", [
    ({"safety": {"filter": {"braking": 0.0}}}, "safety.filter.braking"),  # once divided before its range check
    ({"safety": {"filter": {"braking": -2.0}}}, "safety.filter.braking"),
    ({"safety": {"filter": {"braking": 1e-300}}}, "safety.filter.braking"),  # a default lookahead of 1e302 m
    ({"current": {"type": "shear", "velocity": [0.1, 0.0], "gradient": [0.0, 1e-3], "axis": -1}}, "current.axis"),
    ({"current": {"type": "shear", "velocity": [0.1, 0.0], "gradient": [0.0, 1e-3], "axis": 2}}, "current.axis"),
    ({"integrator": {"dt": 0.02, "duration": 250.0, "record_every": 1}, "seed": 0,
      "acoustic": {"range": 30.0, "latency": 1e7}}, None),  # held to the run's length: accepted
])
def test_values_once_used_before_their_range_check_are_refused_naming_them(changes, key):
    data = {**Scenario.load("paper").to_dict(), **changes}
    if key is None:
        Scenario.from_dict(data)
        return
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data, source="s.toml")
    assert info.value.key == key and info.value.reason


def test_orca_counts_are_held_to_their_range(tmp_path, capsys):
    from shoal.spec.methods import apply_method

    data = apply_method(Scenario.load("paper"), "orca").to_dict()
    k = next(i for i, t in enumerate(data["controller"]["terms"]) if t["type"] == "orca")
    data["controller"]["terms"][k]["max_neighbours"] = -3
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data, source="s.toml")
    assert info.value.key == f"controller.terms[{k}].max_neighbours"


def test_derived_sizes_are_held_to_the_limits():
    from shoal.spec.limits import MAX_FRAMES

    paper = Scenario.load("paper")
    with pytest.raises(ScenarioError) as info:  # 10^8 frames: a dozen measures each, in memory
        paper.with_changes(**{"integrator.duration": 1e6, "integrator.dt": 0.01})
    assert info.value.key == "integrator.record_every" and f"{MAX_FRAMES:,}" in info.value.reason
    paper.with_changes(**{"integrator.duration": 1e6, "integrator.dt": 0.01, "integrator.record_every": 11})
    with pytest.raises(ScenarioError) as info:  # messages held in flight for 10^5 AUVs
        Scenario.load("paper-acoustic").with_changes(**{"acoustic.latency": 100.0, "agents.grid.count": 100_000,
                                                        "agents.grid.columns": 300, "agents.velocities": None})
    assert info.value.key in ("acoustic.latency", "provenance.\"agents.velocities\"")


def test_an_in_memory_run_too_large_to_keep_is_refused_before_it_runs():
    scenario = Scenario.load("circle").with_changes(**{"integrator.record_every": 1})
    with pytest.raises(ScenarioError) as info:  # 30,000 frames of 250 AUVs fit: 3·10^4 × 250 × 6 < 2^28
        simulate(scenario.with_changes(**{"integrator.duration": 1e5}), record_every=1)
    assert info.value.key == "record_every" and "shoal run" in info.value.reason


def test_the_engine_refuses_an_advance_too_large_for_memory_instead_of_aborting():
    from shoal._core import Simulation

    scenario = Scenario.load("paper")
    sim = Simulation(scenario.compiled, *scenario.initial_state())
    for steps, every in ((10**12, 1), (2**64 - 1, 1), (10**7, 1)):
        with pytest.raises(ParameterError):
            sim.advance(steps, every)
    assert len(sim.advance(10, 1)["t"]) == 11  # and it goes on as before


def test_a_sweep_whose_seed_plus_repetition_overflows_is_refused_by_its_dry_run(tmp_path, capsys):
    base = tmp_path / "base.toml"
    base.write_text(PAPER_TEXT.replace("seed = 0", f"seed = {2**63 - 1}", 1), encoding="utf-8")
    for text in ('name = "s"\nbase = "base.toml"\nrepetitions = 3\n',
                 f'name = "s"\nbase = "paper"\nrepetitions = 2\n[[parameters]]\nkey = "seed"\nvalues = [0, {2**63 - 1}]\n'):
        path = tmp_path / "s.toml"
        path.write_text(text, encoding="utf-8")
        for extra in (["--dry-run"], ["--workers", "1"]):
            assert main(["sweep", str(path), "--out", str(tmp_path / "out"), *extra]) == BAD_INPUT
            assert "repetitions" in one_error_line(capsys.readouterr().err)
    assert not (tmp_path / "out").exists()


def test_an_absurd_every_is_refused_and_one_beyond_the_frames_writes_the_first(tmp_path, capsys):
    out = tmp_path / "runs"
    assert run_paper(out, "paper") == 0
    with pytest.raises(SystemExit) as info:
        main(["export", str(out / "paper"), "--mcap", "--every", "9" * 30])
    assert info.value.code == BAD_INPUT
    assert main(["export", str(out / "paper"), "--mcap", "--every", "100000000", "--out", str(tmp_path / "one.mcap")]) == 0
    assert "wrote" in capsys.readouterr().out and (tmp_path / "one.mcap").stat().st_size > 0


def test_an_output_folder_that_is_a_file_is_bad_input(tmp_path, capsys):
    path = tmp_path / "results"
    path.write_text("mine")
    for argv in (["run", "paper", "--out", str(path), *RUN_ARGS], ["run", "paper", "--out", str(path / "sub"), *RUN_ARGS],
                 ["sweep", "paper-methods", "--out", str(path), "--dry-run"],
                 ["compare", "paper", "--methods", "exponential", "--out", str(path)]):
        assert main(argv) == BAD_INPUT, argv
        assert str(path) in one_error_line(capsys.readouterr().err)
    assert path.read_text() == "mine"


@pytest.mark.parametrize("make, says", [
    (lambda tmp: Path(os.devnull), "is not a regular file"),
    (lambda tmp: (tmp / "a.toml").symlink_to(tmp / "b.toml") or (tmp / "b.toml").symlink_to(tmp / "a.toml") or tmp / "a.toml",
     "cannot be read: Too many levels of symbolic links"),
    (lambda tmp: (tmp / "gone.toml").symlink_to(tmp / "nowhere.toml") or tmp / "gone.toml",
     "is a symbolic link to"),
])
def test_a_scenario_path_that_is_no_regular_file_says_what_it_is(tmp_path, capsys, make, says):
    """A user's /dev/null and loop of links were each said to be "no such file or built-in scenario"."""
    path = make(tmp_path)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-figures"]) == BAD_INPUT
    line = one_error_line(capsys.readouterr().err)
    assert says in line and "no such file" not in line and str(path) in line
    assert not (tmp_path / "out").exists()


def test_an_index_past_a_list_s_end_says_how_long_the_list_is_and_a_misspelt_choice_the_one_meant(capsys):
    """A user's obstacles[7] was answered with "did you mean 'obstacles[5].radius'"; a shape 'wegde' listed
    the shapes without the one meant."""
    assert main(["run", "paper", "--set", "obstacles[7].radius=3", *RUN_ARGS]) == BAD_INPUT
    line = one_error_line(capsys.readouterr().err)
    assert "obstacles has 6 entries, obstacles[0] to obstacles[5]" in line and "did you mean" not in line
    with pytest.raises(ScenarioError, match=r"formation.shape = 'wegde': .*; did you mean 'wedge'\?"):
        Scenario.from_dict({"name": "w", "target": {"position": [100.0, 0.0]}, "agents": {"positions": [[0.0, 0.0], [0.0, 8.0]]},
                            "formation": {"shape": "wegde", "spacing": 8.0}})


RUN_ARGS = ["--no-figures", "--set", "integrator.duration=1"]


# ---- round two: NetCDF files counted as stored, NaN in any axis ------------------------------------------------------


def deep_current(path: Path, levels: int, n: int = 20, geographic: bool = False) -> Path:
    """A current of ``levels`` depth levels of which only the top one is written: the file stores little and
    declares much (HDF5 keeps no room for chunks never written)."""
    import h5netcdf

    names = ("lon", "lat") if geographic else ("x", "y")
    with h5netcdf.File(path, "w") as f:
        f.dimensions = {"depth": levels, names[0]: n, names[1]: n}
        depth = f.create_variable("depth", ("depth",), "f8")
        depth[:] = np.arange(levels, dtype=float)
        depth.attrs["positive"] = "down"
        axes = (np.linspace(-4.0, -3.9, n), np.linspace(50.0, 50.1, n)) if geographic else (np.linspace(-1e3, 1e3, n),) * 2
        for name, values, unit in zip(names, axes, ("degrees_east", "degrees_north")):
            axis = f.create_variable(name, (name,), "f8")
            axis[:] = values
            if geographic:
                axis.attrs["units"] = unit
        for v in ("u", "v"):
            var = f.create_variable(v, ("depth", *names), "f8", chunks=(1, n, n), compression="gzip", fillvalue=0.0)
            var[0, :, :] = 0.25
    return path


def test_a_2d_scenario_reads_only_the_layer_it_flies_of_a_file_of_60000_levels(tmp_path):
    path = deep_current(tmp_path / "deep.nc", 60_000)
    assert path.stat().st_size < 2_000_000
    scenario = tmp_path / "deep.toml"
    data = {**Scenario.load("paper").to_dict(), "current": {"type": "gridded", "file": str(path)}}
    import tomli_w

    scenario.write_text(tomli_w.dumps(data), encoding="utf-8")
    # The whole file would be 48 MB of values per component; a child held to little memory reads one layer.
    done = subprocess.run([sys.executable, "-c", LIMITED_VALIDATE, str(scenario)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0 and "ok" in done.stdout, done.stderr
    loaded = Scenario.load(scenario)
    assert loaded.compiled.current(np.zeros((1, 2)), 0.0)[0, 0] == pytest.approx(0.25)  # the top layer
    three = {**data, "dim": 3}
    with pytest.raises(ScenarioError) as info:  # a 3-D scenario reads every level: counted first, refused
        Scenario.from_dict(Scenario.load("paper-3d").to_dict() | {"current": three["current"]}, source="s.toml")
    assert info.value.key.startswith("current.") and "72,000,000 values" in info.value.reason


#: ``shoal validate FILE`` under an address-space limit (bytes) that a file read whole would exceed.
LIMITED_VALIDATE = """
import resource, sys
resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))
from shoal.cli import main
sys.exit(main(["validate", sys.argv[1]]))
"""


def test_declared_sizes_are_counted_before_anything_is_read(tmp_path):
    import h5netcdf

    path = tmp_path / "huge-axis.nc"
    with h5netcdf.File(path, "w") as f:  # a coordinate of 3·10^8 values never written: a few kB on disk
        f.dimensions = {"x": 300_000_000, "y": 2}
        f.create_variable("x", ("x",), "f8", chunks=(1 << 20,), compression="gzip")
        f.create_variable("y", ("y",), "f8")[:] = [0.0, 1.0]
        for v in ("u", "v"):
            f.create_variable(v, ("x", "y"), "f8", chunks=(1 << 20, 2), compression="gzip")
    with pytest.raises(ScenarioError) as info:
        with_current(path)
    assert "as stored" in info.value.reason and info.value.key == "current.file"
    lonlat = deep_current(tmp_path / "wide.nc", 1, n=5000, geographic=True)  # 2.5·10^7 nodes before resampling
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict({**Scenario.load("paper").to_dict(), "geo_origin": [-3.95, 50.05],
                            "current": {"type": "gridded", "file": str(lonlat)}})
    assert "nodes" in str(info.value.value) and "as stored" in info.value.reason


@pytest.mark.parametrize("axis", ["time", "x", "depth"])
def test_nan_in_any_axis_of_a_netcdf_file_is_refused_naming_it(tmp_path, axis):
    import xarray as xr

    coords = {"time": ("time", np.array([0.0, 60.0, 120.0]), {"units": "seconds"}), "x": np.array([-1e3, 1e3]),
              "y": np.array([-1e3, 1e3]), "depth": ("depth", np.array([0.0, 10.0]), {"positive": "down"})}
    bad = dict(coords)
    name, values, *attrs = bad[axis] if isinstance(bad[axis], tuple) else (axis, bad[axis])
    values = values.copy()
    values[1] = np.nan
    bad[axis] = (name, values, *attrs)
    zeros = np.zeros((3, 2, 2, 2))
    ds = xr.Dataset({v: (["time", "depth", "x", "y"], zeros) for v in ("u", "v")}, coords=bad)
    path = tmp_path / "nan.nc"
    ds.to_netcdf(path, engine="scipy")
    with pytest.raises(ScenarioError) as info:
        with_current(path)
    assert info.value.key.startswith("current.") and "nan.nc" in str(info.value)
    assert axis in str(info.value.value) or axis in info.value.reason


def test_a_missing_date_in_a_cf_time_axis_is_refused(tmp_path):
    path = cf_current(tmp_path / "nat.nc", "hours since 2000-01-01", [0.0, np.nan, 2.0])
    with pytest.raises(ScenarioError) as info:
        with_current(path)
    assert info.value.key == "current.time" and "not a finite time" in info.value.reason


# ---- round two: starts, crowds, the minimum separation ----------------------------------------------------------


def positions_scenario(positions: list[list[float]], **extra) -> dict:
    data = Scenario.load("paper").to_dict()
    data["agents"] = {"positions": positions}
    data["provenance"] = {}
    return {**data, **extra}


def test_coincident_starts_are_refused_naming_the_auvs():
    row = [[10.0 + 7 * k, 10.0] for k in range(8)]
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(positions_scenario(row + [[31.0, 10.0], [50.0, 50.0]]), source="s.toml")
    assert info.value.key == "agents.positions[8]" and "AUVs 3 and 8" in info.value.reason
    with pytest.raises(ScenarioError) as info:  # within a tiny distance is at one point too
        Scenario.from_dict(positions_scenario(row + [[10.0, 10.0 + 1e-7], [50.0, 50.0]]), source="s.toml")
    assert "AUVs 0 and 8" in info.value.reason
    grid = Scenario.load("paper").to_dict()
    grid["agents"]["grid"]["spacing"] = 1e-9
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(grid, source="s.toml")
    assert info.value.key == "agents.grid" and "one point" in info.value.reason


def test_overlapping_starts_are_refused_naming_the_separation():
    """Starts closer than the required separation are a collision at t = 0: refused, by default at twice
    the hull radius, and at [safety]'s separation where it gives one (a smaller one takes them)."""
    close = [[10.0 + 7 * k, 10.0] for k in range(9)] + [[10.5, 11.0]]
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(positions_scenario(close), source="s.toml")
    assert info.value.key == "agents.positions[9]" and "AUVs 0 and 9 start 1.11803 m apart" in info.value.reason
    assert "required separation 1.6 m (twice vehicle.hull_radius" in info.value.reason
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(positions_scenario(close, safety={"separation": 1.2}), source="s.toml")
    assert info.value.key == "agents.positions[9]" and "AUVs 0 and 9" in info.value.reason
    assert "required separation 1.2 m (safety.separation)" in info.value.reason
    Scenario.from_dict(positions_scenario(close, safety={"separation": 1.0}))  # 1.1 m apart: taken at 1 m


def test_a_million_auvs_at_one_point_are_refused_at_once():
    import time

    data = positions_scenario([[5.0, 5.0]])
    data["agents"] = {"grid": {"origin": [0.0, 0.0], "spacing": 1e-12, "columns": 1000, "count": 1_000_000}}
    data["integrator"]["duration"] = 1.0
    started = time.process_time()
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data, source="s.toml")
    assert info.value.key == "agents.grid" and "one point" in info.value.reason
    assert time.process_time() - started < 120  # O(N log N): seconds, where a pairwise search would take days


def crowd(count: int, spacing: float, **grid) -> dict:
    """count AUVs on a grid of ``spacing`` m, heard acoustically 100 m away: the acoustic neighbour
    search's cells (120 m) hold far more AUVs kept the required separation apart than it takes."""
    data = positions_scenario([[0.0, 0.0]])
    data["agents"] = {"grid": {"origin": [0.0, 0.0], "spacing": spacing, "columns": 45, "count": count, **grid}}
    data["acoustic"] = {"range": 100.0}
    data["integrator"]["duration"] = 1.0
    data["target"]["safe_radius"] = 200.0  # room for the swarm's lattice, so that only the crowd is at issue
    return data


def test_a_start_crowded_beyond_the_neighbour_search_is_refused():
    from shoal.spec.limits import MAX_CELL_AGENTS

    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(crowd(2000, 2.0), source="s.toml")
    assert info.value.key == "agents.grid" and f"at most {MAX_CELL_AGENTS}" in info.value.reason
    assert "acoustic.range" in info.value.reason
    Scenario.from_dict(crowd(MAX_CELL_AGENTS, 2.0))  # at the limit: taken


def test_the_engine_stops_a_crowd_the_start_check_did_not_see():
    """A start crowded beyond the search (the scenario check bypassed) stops at step 0, a swarm that
    collapses onto itself at the step it does: a divergence, with what was recorded until then."""
    from shoal._core import Simulation

    scenario = Scenario.from_dict(positions_scenario([[0.0, 0.0]]))
    q = np.array([[0.05 * (k % 45), 0.05 * (k // 45)] for k in range(600)])
    sim = Simulation(scenario.compiled, q, np.zeros_like(q))
    frames = sim.advance(10, 1)
    assert len(frames["t"]) == 0 and sim.divergence["quantity"] == "crowding" and sim.divergence["step"] == 0
    data = Scenario.load("paper").to_dict()
    data["controller"]["terms"] = [t for t in data["controller"]["terms"] if t["type"] != "formation"]
    data["agents"] = {"grid": {"origin": [-13.7, -13.7], "spacing": 1.7, "columns": 23, "count": 520}}
    data.update(obstacles=[], provenance={}, target={"position": [5.0, 5.0], "safe_radius": 1.0})
    data["integrator"].update(duration=30.0, dt=0.05)
    with pytest.raises(RunDiverged) as info:
        simulate(Scenario.from_dict(data))
    d = info.value.divergence
    assert d["quantity"] == "crowding" and 0 < d["step"] < 600 and "520 AUVs" in d["value"]


def test_the_controller_refuses_a_crowd_rather_than_work_as_n_squared():
    controller = Controller("paper")
    q = np.zeros((600, 2))
    with pytest.raises(ParameterError, match="crowded"):
        controller.control(q, q)


def test_the_minimum_separation_is_measured_for_a_layout_wider_than_the_range():
    data = Scenario.load("paper").to_dict()
    data["agents"] = {"ring": {"centre": [0.0, 0.0], "radius": 30.0, "count": 16}}
    data["controller"]["terms"] = [t for t in data["controller"]["terms"] if t["type"] != "formation"]
    data["integrator"].update(duration=2.0)
    data["provenance"] = {}
    run = simulate(Scenario.from_dict(data), record_every=1)
    q = run.positions
    pairwise = np.linalg.norm(q[:, :, None] - q[:, None, :], axis=-1) + np.where(np.eye(16, dtype=bool), np.inf, 0)
    k, i, j = np.unravel_index(np.argmin(pairwise), pairwise.shape)
    assert run.metrics["min_separation_m"] == pytest.approx(pairwise.min(), abs=0, rel=1e-12)
    assert run.metrics["min_separation_m"] > 11.0  # beyond the range of 10 m without a formation term
    assert run.metrics["min_separation_pair"] == sorted([int(i), int(j)])
    assert run.metrics["min_separation_time_s"] == pytest.approx(run.t[k])


# ---- round two: which scenario a name means ---------------------------------------------------------------------


def test_a_bare_builtin_name_is_the_builtin_whatever_file_is_here(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    mine = Scenario.load("paper").with_changes(name="paper", **{"target.position": [200.0, 200.0]})
    Path("paper").write_text(mine.to_toml(), encoding="utf-8")
    assert main(["run", "paper", "--out", "runs", *RUN_ARGS]) == 0
    assert "is the built-in scenario" in capsys.readouterr().err
    record = strict_json(Path("runs/paper/run.json"))
    assert record["source"].startswith("built-in paper")
    assert Scenario.load("runs/paper/scenario.toml").target.position == [300.0, 300.0]  # what flew is what is recorded
    assert main(["run", "./paper", "--out", "runs", *RUN_ARGS]) == 0  # written as a path: the file
    flown = strict_json(Path("runs/paper-2/run.json"))
    assert flown["source"].startswith(f"file {(tmp_path / 'paper').resolve()}")
    assert Scenario.load("runs/paper-2/scenario.toml").target.position == [200.0, 200.0]


# ---- round two: sweeps ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("address", ["not a url", "tcp://", "tcp://host", "host:99999", "http://x:1/", "tcp://a b:8786", ""])
def test_a_scheduler_address_that_is_not_one_is_refused_before_any_connection(tmp_path, capsys, address):
    out = tmp_path / "sweep"
    for extra in ([], ["--dry-run"]):
        assert main(["sweep", "paper-methods", "--out", str(out), "--scheduler", address, *extra]) == BAD_INPUT
        line = one_error_line(capsys.readouterr().err)
        assert "--scheduler" in line and "not the address of a Dask scheduler" in line
    assert not out.exists()


def test_a_scheduler_address_is_taken_in_its_usual_forms():
    from shoal.studies.sweep.cluster import check_scheduler

    for address in ("tcp://10.0.0.5:8786", "127.0.0.1:8786", "tls://scheduler.example.org:8786", "tcp://[::1]:8786"):
        assert check_scheduler(address) == address


SMALL_SWEEP = 'name = "twin"\nbase = "paper"\n[set]\n"integrator.duration" = 0.5\n[[parameters]]\nkey = "agents.speed_scale"\nvalues = VALUES\n'


def test_two_sweeps_of_one_name_never_share_a_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    first, second = tmp_path / "a.toml", tmp_path / "b.toml"
    first.write_text(SMALL_SWEEP.replace("VALUES", "[0.5, 1.0]"), encoding="utf-8")
    second.write_text(SMALL_SWEEP.replace("VALUES", "[0.25]"), encoding="utf-8")
    assert main(["sweep", str(first), "--workers", "1", "--no-figures"]) == 0
    capsys.readouterr()  # its progress lines (on a slow machine), which are not the refusal's
    mine = Path("sweeps/twin/sweep.toml").read_bytes()
    # The other sweep of that name, into the same folder: refused, its sweep.toml untouched.
    for extra in ([], ["--dry-run"]):
        assert main(["sweep", str(second), "--out", "sweeps/twin", "--workers", "1", *extra]) == BAD_INPUT
        assert "another sweep" in one_error_line(capsys.readouterr().err)
    assert Path("sweeps/twin/sweep.toml").read_bytes() == mine
    # By default it goes beside it, and says so; the first sweep run again resumes in its own folder.
    assert main(["sweep", str(second), "--workers", "1", "--no-figures"]) == 0
    assert "sweeps/twin-2" in capsys.readouterr().out
    assert Path("sweeps/twin/sweep.toml").read_bytes() == mine and Path("sweeps/twin-2/sweep.toml").is_file()
    assert main(["sweep", str(first), "--workers", "1", "--no-figures"]) == 0
    assert "2 of 2 runs already had a result in sweeps/twin" in capsys.readouterr().out
    # A folder of the user's own files is never a sweep's.
    Path("mine").mkdir()
    (Path("mine") / "summary.csv").write_text("my own summary")
    assert main(["sweep", str(first), "--out", "mine", "--workers", "1"]) == BAD_INPUT
    assert (Path("mine") / "summary.csv").read_text() == "my own summary"


def test_a_sweep_waiting_for_workers_says_so_and_goes_on_when_one_joins(tmp_path):
    """A scheduler with no worker: the sweep says it is waiting (every few seconds, on standard error),
    and runs when a worker joins."""
    import time

    from distributed import LocalCluster

    path = tmp_path / "s.toml"
    path.write_text(SMALL_SWEEP.replace("VALUES", "[0.5]"), encoding="utf-8")
    with LocalCluster(n_workers=0, processes=False, protocol="tcp", host="127.0.0.1", dashboard_address=None) as cluster:
        child = subprocess.Popen([sys.executable, "-m", "shoal.cli", "sweep", str(path), "--out", str(tmp_path / "out"),
                                  "--scheduler", cluster.scheduler_address, "--no-figures"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        lines: list[str] = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and sum("waiting for workers" in line for line in lines) < 2:
            line = child.stderr.readline()
            if not line:
                break
            lines.append(line)
        assert sum("waiting for workers" in line for line in lines) >= 2, lines
        cluster.scale(1)
        out, err = child.communicate(timeout=240)
    assert child.returncode == 0, err
    assert "Traceback" not in err and (tmp_path / "out" / "summary.csv").is_file()


def test_a_run_folder_is_counted_as_stored_before_it_is_read(tmp_path, monkeypatch, capsys):
    """What `shoal view`, `export` and `animate` read of a run folder is counted from the trajectory's
    metadata first (a compressed Parquet file can hold far more rows than its size says)."""
    import shoal.running.folder as folder

    out = tmp_path / "runs"
    assert run_paper(out, "paper") == 0  # 51 frames of 10 AUVs, 9 columns: 4,590 values
    monkeypatch.setattr(folder, "MAX_RECORDED_VALUES", 4589)
    for argv in (["view", str(out / "paper")], ["export", str(out / "paper"), "--mcap"]):
        assert main(argv) == BAD_INPUT
        assert "trajectory.parquet" in one_error_line(capsys.readouterr().err)
    monkeypatch.setattr(folder, "MAX_RECORDED_VALUES", 4590)
    assert main(["view", str(out / "paper")]) == 0
