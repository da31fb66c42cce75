"""A fuzzing harness: scenario files, sweep files and command lines, valid, mutated and hostile (types,
sizes, nesting, encodings, numbers at the edges), each held to the contract: either it is accepted and
gives finite outputs (or a divergence stopped by the engine, exit 3, strict JSON), or it is refused with
exit 2, one clean message and nothing written; never a traceback, never unbounded memory or time.

Most cases run in process (the fast path: the validation layer and short runs); a sample runs the
``shoal`` command in a child process held to memory and CPU limits (``resource.setrlimit``). A few
thousand cases take a minute or two; ``SHOAL_FUZZ=20 python -m pytest tests/test_fuzz.py`` runs twenty
times as many (a longer hunt, for a release or after a change to the validation).
"""

from __future__ import annotations

import copy
import json
import math
import os
import resource
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from shoal import Scenario, ScenarioError
from shoal.cli import BAD_INPUT, DIVERGED, main
from shoal.errors import RunDiverged, StepWarning
from shoal.running.driver import simulate
from shoal.spec.keys import dotted_keys, get_key
from shoal.spec.limits import MAX_RUNS
from shoal.spec.scenario import BUILTIN_DIR
from shoal.studies.sweep import Sweep

SCALE = float(os.environ.get("SHOAL_FUZZ", "1"))
#: Small built-ins of every kind (point, surge-yaw and REMUS vehicles, 3-D, acoustic links, moving
#: obstacles, escape), as the valid files the mutations start from.
BASES = ["paper", "paper-3d", "paper-acoustic", "paper-surge-yaw", "paper-remus", "ship-crossing", "wall-trap",
         "pillars", "paper-limited"]
DATA = {name: tomllib.loads((BUILTIN_DIR / f"{name}.toml").read_text(encoding="utf-8")) for name in BASES}
TEXT = {name: (BUILTIN_DIR / f"{name}.toml").read_text(encoding="utf-8") for name in BASES}
#: The largest run a fuzz case flies in process (AUVs × steps).
MAX_FLOWN = 20_000


def examples(n: int) -> settings:
    return settings(max_examples=max(1, int(n * SCALE)), deadline=None, derandomize=SCALE == 1,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much,
                                           HealthCheck.function_scoped_fixture])  # capsys is read at each case's start


# ---- values at the edges ------------------------------------------------------------------------------------------

EDGE_FLOATS = [0.0, -0.0, 1e-300, 5e-324, -1e-12, 1e9, 1e10, -1e9, 1e300, 1.7976931348623157e308, math.inf, -math.inf,
               math.nan, 0.5, 2.0, 1e-3]
EDGE_INTS = [0, 1, -1, 2, 7, 2**31, 2**53 + 1, 2**63 - 1, 2**63, 2**64, -(2**63) - 1, 10**12, 10**30]
EDGE_TEXT = ["", ".", "..", "a/b", "x\x00y", "\u202e", "[red]x[/red]", "paper", "😀" * 10, " ", "\n", "a" * 300]


def nested(depth: int) -> Any:
    value: Any = 1.0
    for k in range(depth):
        value = [value] if k % 2 else {"k": value}
    return value


scalars = st.one_of(
    st.booleans(), st.sampled_from(EDGE_INTS), st.integers(-10**6, 10**6), st.sampled_from(EDGE_FLOATS),
    st.floats(allow_nan=True, allow_infinity=True), st.floats(-1e3, 1e3), st.sampled_from(EDGE_TEXT), st.text(max_size=12),
)
hostile = st.one_of(
    scalars,
    st.lists(scalars, max_size=4),
    st.lists(st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=4), max_size=4),
    st.dictionaries(st.sampled_from(["type", "radius", "x", "dt", "count"]), scalars, max_size=3),
    st.integers(1, 60).map(nested),
)


def typo(word: str, draw) -> str:
    """A plausible misspelling: a letter dropped, doubled or two swapped."""
    if len(word) < 2:
        return word + "x"
    i = draw(st.integers(0, len(word) - 2))
    kind = draw(st.sampled_from(["drop", "double", "swap"]))
    if kind == "drop":
        return word[:i] + word[i + 1:]
    if kind == "double":
        return word[:i] + word[i] + word[i:]
    return word[:i] + word[i + 1] + word[i] + word[i + 2:]


def _parent(data: Any, key: str) -> tuple[Any, str | int]:
    """The container holding a dotted key's value, and its last part."""
    from shoal.spec.keys import split

    parts = split(key)
    parent = data
    for part in parts[:-1]:
        parent = parent[part]
    return parent, parts[-1]


@st.composite
def scenario_data(draw) -> dict[str, Any]:
    """A built-in's data with 0 to 3 mutations: a value replaced by a hostile one, a key removed, a key
    misspelt, an unknown key added, a list made long."""
    data = copy.deepcopy(DATA[draw(st.sampled_from(BASES))])
    for _ in range(draw(st.integers(0, 3))):
        keys = sorted(k for k in dotted_keys(data) if not k.startswith("provenance"))
        key = draw(st.sampled_from(keys))
        parent, last = _parent(data, key)
        op = draw(st.sampled_from(["value", "value", "value", "remove", "typo", "extra", "long"]))
        if op == "value":
            parent[last] = draw(hostile)
        elif op == "remove":
            del parent[last]
        elif op == "typo" and isinstance(last, str):
            parent[typo(last, draw)] = parent.pop(last)
        elif op == "extra" and isinstance(parent, dict):
            parent[draw(st.sampled_from(["colour", typo(str(last), draw), "type_", "radius"]))] = draw(scalars)
        elif op == "long" and isinstance(parent[last], list):
            parent[last] = parent[last] * draw(st.sampled_from([2, 100, 10_000]))
    return data


def finite_tree(value: Any) -> bool:
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, dict):
        return all(finite_tree(v) for v in value.values())
    if isinstance(value, list):
        return all(finite_tree(v) for v in value)
    return True


def check_scenario(data: dict[str, Any]) -> str:
    """The contract for scenario data, in process: accepted and flown (shortened) with finite outputs or
    a divergence the engine names, or refused with a ScenarioError naming the source. Returns which. A
    step too coarse for the formation is said (a StepWarning naming the source) and the run flies."""
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always", StepWarning)
        verdict = _check_scenario(data)
    assert all(str(w.message).startswith("fuzz.toml") for w in said if issubclass(w.category, StepWarning)), said
    return verdict


def _check_scenario(data: dict[str, Any]) -> str:
    try:
        scenario = Scenario.from_dict(data, source="fuzz.toml")
    except ScenarioError as e:
        assert str(e).startswith("fuzz.toml") and e.reason, e
        return "refused"
    steps = min(scenario.integrator.steps, max(1, MAX_FLOWN // scenario.n_agents))
    if scenario.n_agents > MAX_FLOWN:
        return "accepted"
    try:
        short = scenario.with_changes(**{"integrator.duration": steps * scenario.integrator.dt})
    except ScenarioError:
        return "accepted"  # the run shortened to a few steps is another scenario; the full one was accepted
    try:
        run = simulate(short, threads=1)
    except RunDiverged as e:
        assert e.divergence["auv"] < short.n_agents and e.divergence["step"] >= 0 and finite_tree(e.raw["series"]["t"].tolist())
        return "diverged"
    except ScenarioError as e:  # found when flown: an unreachable start under guidance
        assert e.reason
        return "refused"
    for array in (run.positions, run.velocities, run.controls):
        assert np.isfinite(array).all()
    json.dumps(run.metrics, allow_nan=False)  # strict JSON: no NaN, no infinity
    return "flown"


@examples(2000)
@given(scenario_data())
def test_mutated_scenarios_are_refused_cleanly_or_fly_finite(data):
    event(check_scenario(data))


@examples(500)
@given(base=st.sampled_from(BASES), edits=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), min_size=1, max_size=6),
       cut=st.booleans())
def test_mutated_bytes_are_refused_cleanly(tmp_path_factory, base, edits, cut):
    """A file with bytes replaced (encodings, syntax) or cut short."""
    raw = bytearray(TEXT[base].encode("utf-8"))
    for at, byte in edits:
        raw[at % len(raw)] = byte
    if cut:
        raw = raw[: edits[0][0] % len(raw)]
    path = tmp_path_factory.mktemp("bytes") / "fuzz.toml"
    path.write_bytes(bytes(raw))
    try:
        Scenario.load(path)
    except ScenarioError as e:
        assert str(e).startswith(str(path)), e


# ---- sweep files --------------------------------------------------------------------------------------------------


@st.composite
def sweep_data(draw) -> dict[str, Any]:
    keys = ["obstacles[*].radius", "obstacles[0].radius", "agents.speed_scale", "integrator.dt", "seed", "method",
            "controller.terms[4].c2_gamma", "obstacles[9].radius", "agents.grid.count", "nope", "", "obstacles[x]"]
    parameters = []
    for _ in range(draw(st.integers(0, 3))):
        p: dict[str, Any] = {"key": draw(st.one_of(st.sampled_from(keys), scalars))}
        kind = draw(st.sampled_from(["values", "linspace", "uniform", "log_uniform", "two"]))
        if kind == "values":
            p["values"] = draw(st.one_of(st.lists(st.one_of(st.floats(0.1, 10.0), scalars), max_size=5), hostile))
        elif kind == "two":
            p["values"], p["linspace"] = [1.0], [0.0, 1.0]
        else:
            p[kind] = draw(st.one_of(st.lists(st.floats(-2.0, 12.0), min_size=2, max_size=2), hostile))
            p["count" if kind == "linspace" else "draws"] = draw(st.one_of(st.integers(1, 5), st.sampled_from(EDGE_INTS), scalars))
        parameters.append(p)
    data = {"name": draw(st.one_of(st.just("fuzz"), st.sampled_from(EDGE_TEXT))), "base": draw(st.sampled_from(["paper", "papr", "paper-3d"])),
            "repetitions": draw(st.one_of(st.integers(1, 3), st.sampled_from(EDGE_INTS), scalars)),
            "set": {"integrator.duration": 1.0}, "parameters": parameters}
    for key in draw(st.lists(st.sampled_from(["repetitions", "set", "seed", "extra"]), max_size=2)):
        data[key] = draw(hostile)
    return data


@examples(400)
@given(sweep_data())
def test_mutated_sweeps_are_refused_cleanly_or_bounded(data):
    try:
        sweep = Sweep.from_dict(data, source="fuzz-sweep.toml")
    except ScenarioError as e:
        assert str(e).startswith(("fuzz-sweep.toml", "paper", "papr", "family")) and e.reason, e
        return
    assert math.prod(len(a.values) for a in sweep.axes) * sweep.repetitions <= MAX_RUNS
    assert len(sweep.runs()) <= MAX_RUNS


# ---- command lines ---------------------------------------------------------------------------------------------------

NUMBERS = ["0", "-1", "1", "2", "3", "1e9", "nan", "inf", "2.5", "x", "", "99999999999999999999", "-0"]


@st.composite
def command_line(draw, out: str) -> list[str]:
    command = draw(st.sampled_from(["run", "run", "run", "validate", "show", "sweep", "scenarios"]))
    source = draw(st.sampled_from(["paper", "swarm", "maze", "papr", "paper-3d", "wall-trap", "", "x\x00", "-"]))
    if command == "scenarios":
        return ["scenarios"]
    if command == "show":
        return ["show", source]
    if command == "validate":
        return ["validate", *draw(st.lists(st.sampled_from(["paper", "papr", "paper-3d", "/nonexistent.toml"]), min_size=1, max_size=3))]
    if command == "sweep":
        return ["sweep", draw(st.sampled_from(["paper-methods", "paper-monte-carlo", "none"])), "--dry-run", "--out", out]
    argv = ["run", source, "--out", out, "--no-figures", "--set", "integrator.duration=0.2"]
    for _ in range(draw(st.integers(0, 3))):
        option = draw(st.sampled_from(["--threads", "--n", "--obstacles", "--seed", "--size", "--set", "--fields", "--overwrite"]))
        if option == "--set":
            key = draw(st.sampled_from(["integrator.dt", "obstacles[*].radius", "obstacles[0].radious", "seed", "", "[*]",
                                        "controller.terms[4].c2_gamma", "agents.grid.count", "name"]))
            value = draw(st.sampled_from(NUMBERS + ['"x"', "true", "[1.0, 2.0]", "[[[[", "{a = 1}"]))
            argv += ["--set", f"{key}={value}"]
        elif option == "--fields":
            argv += ["--fields", draw(st.sampled_from(["positions", "velocities", "nope"]))]
        elif option == "--overwrite":
            argv.append(option)
        else:
            argv += [option, draw(st.sampled_from(NUMBERS))]
    return argv


def held_to_the_contract(code: int, err: str, out: Path) -> None:
    """exit 0 (finite outputs), 2 (one clean message, nothing written) or 3 (a divergence, strict JSON)."""
    assert "Traceback" not in err, err
    assert code in (0, BAD_INPUT, DIVERGED), (code, err)
    if code == BAD_INPUT:
        assert not out.exists() or not any(out.iterdir()), f"bad input wrote {list(out.rglob('*'))}"
        lines = [line for line in err.splitlines() if line.strip()]
        assert lines and (lines[0].startswith("error: ") or lines[0].startswith("usage: ")), err
    for metrics in out.rglob("metrics.json"):
        data = json.loads(metrics.read_text(encoding="utf-8"), parse_constant=lambda c: pytest.fail(f"{metrics}: {c}"))
        assert finite_tree(data) and (code != DIVERGED or "diverged" in data)


@examples(150)
@given(data=st.data())
def test_command_lines_in_process(tmp_path_factory, capsys, data):
    out = tmp_path_factory.mktemp("cli") / "out"
    argv = data.draw(command_line(str(out)))
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own refusal: usage and one error line, exit 2
        code = e.code
    held_to_the_contract(code, capsys.readouterr().err, out)


#: The child's limits: address space (bytes) and CPU time (s).
CHILD_MEMORY = 6 * 2**30
CHILD_CPU = 120


def limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (CHILD_MEMORY, CHILD_MEMORY))
    resource.setrlimit(resource.RLIMIT_CPU, (CHILD_CPU, CHILD_CPU))


def shoal_child(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "shoal.cli", *argv], cwd=cwd, capture_output=True, text=True,
                          timeout=2 * CHILD_CPU, preexec_fn=limited, env={**os.environ, "COLUMNS": "200"})


@pytest.mark.parametrize("case", range(int(6 * SCALE)))
def test_hostile_files_in_a_limited_child(tmp_path, case):
    """The whole command, in a child held to memory and CPU limits, on a mutated file and a hostile one."""
    rng = np.random.default_rng(case)
    data = copy.deepcopy(DATA[BASES[case % len(BASES)]])
    keys = sorted(k for k in dotted_keys(data) if not k.startswith("provenance"))
    key = keys[int(rng.integers(len(keys)))]
    parent, last = _parent(data, key)
    parent[last] = [[1e308, -1e308], True, "x\x00", 2**63, [[[[[[1.0]]]]]], 1e-300][case % 6]
    data.setdefault("integrator", {})["duration"] = 0.5 if isinstance(data.get("integrator"), dict) else None
    path = tmp_path / "hostile.toml"
    try:
        path.write_text(tomli_w.dumps(data), encoding="utf-8")
    except (TypeError, ValueError):
        path.write_bytes(b"\xff\xfe" + b"[" * 5000)
    out = tmp_path / "out"
    for argv in (["validate", str(path)], ["run", str(path), "--out", str(out), "--no-figures"]):
        done = shoal_child(argv, tmp_path)
        held_to_the_contract(done.returncode, done.stderr, out)


@pytest.mark.parametrize("argv", [
    ["run", "paper", "--threads", "1000000"],
    ["run", "swarm", "--n", "1000000000"],
    ["run", "paper", "--set", "integrator.dt=1e-300"],
    ["run", "paper", "--set", "agents.grid.count=1000000000000"],
    ["run", "paper", "--set", "integrator.record_every=18446744073709551616"],
])
def test_unbounded_requests_are_refused_in_a_limited_child(tmp_path, argv):
    out = tmp_path / "out"
    done = shoal_child([*argv, "--out", str(out), "--no-figures"], tmp_path)
    assert done.returncode == BAD_INPUT, done.stderr
    held_to_the_contract(done.returncode, done.stderr, out)


def test_a_huge_sweep_dry_run_is_refused_in_a_limited_child(tmp_path):
    path = tmp_path / "huge.toml"
    path.write_text('name = "huge"\nbase = "paper"\nrepetitions = 1000000000\n', encoding="utf-8")
    done = shoal_child(["sweep", str(path), "--dry-run"], tmp_path)
    assert done.returncode == BAD_INPUT and "repetitions" in done.stderr and "Traceback" not in done.stderr


def test_the_harness_finds_both_outcomes():
    """The strategies reach both sides of the contract (a harness that only ever refuses tests nothing)."""
    paper = copy.deepcopy(DATA["paper"])
    assert check_scenario(paper) == "flown"
    paper["integrator"]["dt"] = True
    assert check_scenario(paper) == "refused"
    assert get_key(DATA["paper"], "integrator.dt") == 0.02


# ---- generated NetCDF files: sizes, axes, NaN ------------------------------------------------------------------------


@st.composite
def netcdf_current(draw) -> dict[str, Any]:
    """A current file's layout: a time and a depth axis or not, axes in any order and direction, NaN or
    infinity where they may be, time units of every kind, local metres or longitude/latitude, and a
    variable that declares far more than it stores."""
    geographic = draw(st.booleans())
    sizes = {"x": draw(st.sampled_from([2, 3, 5, 1])), "y": draw(st.sampled_from([2, 4, 1])),
             "time": draw(st.sampled_from([None, 1, 2, 3])), "depth": draw(st.sampled_from([None, 1, 2, 4, 70_000]))}
    return {
        "geographic": geographic, "sizes": sizes,
        "order": draw(st.permutations(["x", "y", "time", "depth"])),
        "direction": draw(st.sampled_from(["up", "up", "down", "down", "shuffled", "repeated"])),
        "nan_in": draw(st.sampled_from([None, None, None, None, "x", "y", "time", "depth", "values"])),
        "inf_in_values": draw(st.booleans()) and draw(st.booleans()),
        "time_units": draw(st.sampled_from(["seconds", "hours since 2000-01-01", "minutes", "months since 2000-01-01",
                                            "furlongs", "days since 1999-12-31 23:00:00"])),
        "dim": draw(st.sampled_from([2, 3])),
        "depth_asked": draw(st.sampled_from([None, None, 0.0, 1.5, 1e6, -3.0])),
        "resolution": draw(st.sampled_from([None, None, 1e-300, 50.0])),
        "engine": draw(st.sampled_from(["scipy", "h5netcdf"])),
    }


def write_current(path: Path, layout: dict[str, Any]) -> None:
    import h5netcdf

    sizes = {k: v for k, v in layout["sizes"].items() if v is not None}
    dims = [d for d in layout["order"] if d in sizes]
    lon = layout["geographic"]
    names = {"x": "lon" if lon else "x", "y": "lat" if lon else "y", "time": "time", "depth": "depth"}
    rng = np.random.default_rng(len(dims) + sizes["x"])

    def axis(d: str) -> np.ndarray:
        n = sizes[d]
        base = {"x": np.linspace(-4.0, -3.9, n) if lon else np.linspace(-500.0, 500.0, n),
                "y": np.linspace(50.0, 50.1, n) if lon else np.linspace(-500.0, 500.0, n),
                "time": np.arange(n, dtype=float), "depth": np.arange(n, dtype=float) * 3.0}[d]
        if layout["direction"] == "down":
            base = base[::-1].copy()
        elif layout["direction"] == "shuffled" and n > 2:
            base = rng.permutation(base)
        elif layout["direction"] == "repeated" and n > 1:
            base[1] = base[0]
        if layout["nan_in"] == d:
            base[n // 2] = np.nan
        return base

    attrs = {"x": {"units": "degrees_east"} if lon else {}, "y": {"units": "degrees_north"} if lon else {},
             "time": {"units": layout["time_units"]}, "depth": {"positive": "down", "units": "m"}}
    shape = tuple(sizes[d] for d in dims)
    declared = int(np.prod(shape))
    with h5netcdf.File(path, "w") if layout["engine"] == "h5netcdf" or declared > 10**5 else _scipy_file(path) as f:
        f.dimensions = {names[d]: sizes[d] for d in dims}
        for d in dims:
            var = f.create_variable(names[d], (names[d],), "f8")
            var[:] = axis(d)
            for k, v in attrs[d].items():
                var.attrs[k] = v
        for v in ("u", "v"):
            if declared > 10**5:  # stored as one chunk of the first slice: the rest declared, never written
                var = f.create_variable(v, tuple(names[d] for d in dims), "f8", chunks=(1,) * (len(dims) - 2) + shape[-2:],
                                        compression="gzip", fillvalue=0.0)
                var[(0,) * (len(dims) - 2)] = 0.1
                continue
            values = np.full(shape, 0.1)
            if layout["nan_in"] == "values" and values.size:
                values.flat[0] = np.nan
            if layout["inf_in_values"] and values.size:
                values.flat[-1] = np.inf
            var = f.create_variable(v, tuple(names[d] for d in dims), "f8")
            var[...] = values


class _scipy_file:
    """A NetCDF3 writer with h5netcdf's few calls used above (dimensions, create_variable, attrs)."""

    def __init__(self, path: Path):
        from scipy.io import netcdf_file

        self.f = netcdf_file(path, "w")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.f.close()

    @property
    def dimensions(self):
        return self.f.dimensions

    @dimensions.setter
    def dimensions(self, sizes):
        for name, n in sizes.items():
            self.f.createDimension(name, n)

    def create_variable(self, name, dims, kind, **_):
        return _ScipyVariable(self.f.createVariable(name, "d", dims))


class _ScipyVariable:
    def __init__(self, var):
        self.var, self.attrs = var, _ScipyAttributes(var)

    def __setitem__(self, where, values):
        self.var[where] = values


class _ScipyAttributes:
    def __init__(self, var):
        self.var = var

    def __setitem__(self, key, value):
        setattr(self.var, key, value)


@examples(150)
@given(layout=netcdf_current())
def test_generated_current_files_are_read_or_refused_naming_the_key(tmp_path_factory, layout):
    """Every generated file is read into a finite field or refused with the scenario's key (current.…, or
    geo_origin) and the file named; never another error, never the whole of what it only declares."""
    folder = tmp_path_factory.mktemp("netcdf")
    path = folder / "current.nc"
    write_current(path, layout)
    base = copy.deepcopy(DATA["paper-3d" if layout["dim"] == 3 else "paper"])
    base["current"] = {"type": "gridded", "file": str(path)}
    for key, value in (("depth", layout["depth_asked"]), ("resolution", layout["resolution"])):
        if value is not None:
            base["current"][key] = value
    if layout["geographic"]:
        base["geo_origin"] = [-3.95, 50.05]
    try:
        scenario = Scenario.from_dict(base, source="fuzz.toml")
    except ScenarioError as e:
        assert e.key is not None and (e.key.startswith("current.") or e.key == "geo_origin"), e
        assert str(e).startswith("fuzz.toml") and (e.key == "geo_origin" or str(path) in str(e)), e
        event(f"refused: {e.key}: {e.reason[:50]}")
        return
    grid = scenario.current_grid
    assert np.isfinite(grid["values"]).all() and np.isfinite(grid["times"]).all()
    assert len(grid["values"]) <= 20_000_000
    event("read")


# ---- run folders holding foreign files --------------------------------------------------------------------------------

#: Names a user's files may have: Shoal's own, hidden, non-ASCII, nested.
FOREIGN_NAMES = ["notes.txt", ".hidden", "metrics.json", "run.json", "trajectory.parquet", "view.html", "animation.gif",
                 "run.mcap", "tracks.png", "xy.svg", "obstacles.parquet", "données é.csv", "a b", "-rf", "scenario.toml"]


@st.composite
def foreign_tree(draw) -> dict[str, bytes]:
    files: dict[str, bytes] = {}
    for _ in range(draw(st.integers(1, 6))):
        depth = draw(st.integers(0, 2))
        parts = [draw(st.sampled_from(["sub", "analysis", ".cache", "deep é"])) for _ in range(depth)]
        rel = "/".join([*parts, draw(st.sampled_from(FOREIGN_NAMES))])
        if not any(rel.startswith(f"{other}/") or other.startswith(f"{rel}/") for other in files):
            files[rel] = draw(st.binary(min_size=0, max_size=40))
    return files


@pytest.fixture(scope="module")
def run_folder_of_paper(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("runs") / "runs"
    assert main(["run", "paper", "--out", str(out), "--no-figures", "--set", "integrator.duration=0.2"]) == 0
    return out


@examples(40)
@given(files=foreign_tree(), overwrite=st.booleans())
def test_run_folders_holding_foreign_files_keep_every_one(tmp_path_factory, run_folder_of_paper, capsys, files, overwrite):
    """A re-run of the same source (or --overwrite) into a run folder holding foreign files anywhere keeps
    each of them, byte for byte: it replaces the folder keeping them, or, when one of them is named like a
    file the run writes at its top level, writes beside it (--overwrite: refuses)."""
    import shutil

    from shoal.running.folder import RUN_OUTPUTS

    out = tmp_path_factory.mktemp("rerun") / "runs"
    shutil.copytree(run_folder_of_paper, out)
    folder = out / "paper"
    planted = {}
    for rel, content in files.items():
        path = folder / rel
        if path.exists() and "/" not in rel:
            continue  # the run's own file: a user's copy of it is tried below, changed
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)
        planted[rel] = content
    clash = any("/" not in rel and rel in RUN_OUTPUTS for rel in planted)
    argv = ["run", "paper", "--out", str(out), "--no-figures", "--set", "integrator.duration=0.2"]
    code = main(argv + (["--overwrite"] if overwrite else []))
    capsys.readouterr()
    assert code == (BAD_INPUT if overwrite and clash else 0)
    assert all((folder / rel).read_bytes() == content for rel, content in planted.items())
    assert (out / ("paper-2" if clash and not overwrite else "paper") / "metrics.json").is_file()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]
    event("beside" if clash else "kept in place")


# ---- sizes at and beyond every limit ---------------------------------------------------------------------------------


def paper_data(**updates: Any) -> dict[str, Any]:
    data = copy.deepcopy(DATA["paper"])
    data["provenance"] = {}
    for key, value in updates.items():
        parent, last = _parent(data, key)
        if value is None:
            parent.pop(last, None)
        else:
            parent[last] = value
    return data


def limit_cases() -> list[tuple[str, Any, Any]]:
    """(name, the data at the limit, the data one beyond): each at is accepted, each beyond refused."""
    from shoal.spec import limits as L

    def grid(count: int, spacing: float = 7.0, duration: float = 0.02) -> dict[str, Any]:
        data = paper_data(**{"integrator.duration": duration, "target.safe_radius": 1e4}, obstacles=[])  # room for them all
        return data | {"agents": {"grid": {"origin": [0.5, 0.5], "spacing": spacing, "columns": 1000, "count": count}}}

    def crowd(count: int) -> dict[str, Any]:  # 2 m apart (no overlap), all in one cell of the 100 m acoustic search
        data = grid(count, spacing=2.0)
        data["agents"]["grid"]["columns"] = 45
        return data | {"acoustic": {"range": 100.0}}

    def agent_steps(steps: int) -> dict[str, Any]:
        return grid(10_000) | {"integrator": {"dt": 0.02, "duration": steps * 0.02, "record_every": 100}}

    def discs(count: int) -> dict[str, Any]:
        return paper_data(obstacles=[{"type": "disc", "centre": [1e5 + 3.0 * k, -1e5], "radius": 1.0} for k in range(count)])

    def steps(n: int, every: int = 1) -> dict[str, Any]:
        return paper_data(**{"integrator.duration": n * 0.02, "integrator.record_every": every})

    def acoustic(latency_steps: int, count: int) -> dict[str, Any]:
        data = grid(count, duration=L.MAX_IN_FLIGHT // count * 0.02 + 1.0)
        return data | {"acoustic": {"range": 30.0, "latency": latency_steps * 0.02}}

    n_in_flight = 1000
    return [
        ("agents", grid(L.MAX_AGENTS, spacing=2.0), grid(L.MAX_AGENTS + 1, spacing=2.0)),
        ("obstacles", discs(L.MAX_OBSTACLES), discs(L.MAX_OBSTACLES + 1)),
        ("steps", steps(L.MAX_STEPS, every=20), steps(L.MAX_STEPS + 1, every=20)),
        ("frames", steps((L.MAX_FRAMES - 1) * 2, every=2), steps((L.MAX_FRAMES - 1) * 2 + 2, every=2)),
        ("agent-steps", agent_steps(L.MAX_AGENT_STEPS // 10_000), agent_steps(L.MAX_AGENT_STEPS // 10_000 + 1)),
        ("in flight", acoustic(L.MAX_IN_FLIGHT // n_in_flight, n_in_flight), acoustic(L.MAX_IN_FLIGHT // n_in_flight + 1, n_in_flight)),
        ("one cell", crowd(L.MAX_CELL_AGENTS), crowd(L.MAX_CELL_AGENTS + 1)),
        ("seed", paper_data(seed=L.MAX_INTEGER), paper_data(seed=L.MAX_INTEGER + 1)),
        ("magnitude", paper_data(**{"target.safe_radius": L.MAX_MAGNITUDE}), paper_data(**{"target.safe_radius": L.MAX_MAGNITUDE * 1.0000001})),
        ("name", paper_data(name="n" * L.MAX_NAME), paper_data(name="n" * (L.MAX_NAME + 1))),
        ("text", paper_data(description="d" * L.MAX_TEXT), paper_data(description="d" * (L.MAX_TEXT + 1))),
    ]


LIMIT_CASES = limit_cases()


@pytest.mark.parametrize("name, at, beyond", LIMIT_CASES, ids=[c[0] for c in LIMIT_CASES])
def test_sizes_at_a_limit_are_taken_and_one_beyond_is_refused(name, at, beyond):
    Scenario.from_dict(at, source="at.toml")
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(beyond, source="beyond.toml")
    assert str(info.value).startswith("beyond.toml") and info.value.reason


def test_nesting_at_and_beyond_the_limit():
    from shoal.spec.limits import MAX_DEPTH, check_data

    check_data(nested(MAX_DEPTH), "at.toml")  # tables and arrays 16 deep
    with pytest.raises(ScenarioError):
        check_data(nested(MAX_DEPTH + 1), "beyond.toml")


def test_grid_values_read_at_and_beyond_the_limit(tmp_path, monkeypatch):
    """A file of two components of 4 × 5 nodes (40 values) under a limit of 40 is read, under 39 refused
    (the limit lowered, so that the boundary is tried without reading 2·10^7 values)."""
    from shoal.spec import ocean_data
    from shoal.spec.currents import write_netcdf

    path = write_netcdf(tmp_path / "c.nc", [np.linspace(0.0, 30.0, 4), np.linspace(0.0, 40.0, 5)], np.zeros((4, 5, 2)))
    data = {**copy.deepcopy(DATA["paper"]), "current": {"type": "gridded", "file": str(path)}}
    monkeypatch.setattr(ocean_data, "MAX_GRID_VALUES", 40)
    Scenario.from_dict(data, source="at.toml")
    monkeypatch.setattr(ocean_data, "MAX_GRID_VALUES", 39)
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data, source="beyond.toml")
    assert info.value.key.startswith("current.") and "39" in info.value.reason


@pytest.mark.parametrize("argv, ok", [
    (["--threads", "256"], True), (["--threads", "257"], False),
    (["--set", f"seed={2**63 - 1}"], True), (["--set", f"seed={2**63}"], False),
    (["--set", "integrator.record_every=100000000"], True), (["--set", "integrator.record_every=100000001"], False),
])
def test_command_line_sizes_at_and_beyond_their_limits(tmp_path, capsys, argv, ok):
    out = tmp_path / "out"
    try:
        code = main(["run", "paper", "--out", str(out), "--no-figures", "--set", "integrator.duration=0.1", *argv])
    except SystemExit as e:
        code = e.code
    held_to_the_contract(code, capsys.readouterr().err, out)
    assert (code == 0) == ok


@pytest.mark.parametrize("repetitions, ok", [(1, True), (2, False)])
def test_sweep_seeds_at_and_beyond_the_limit(tmp_path, capsys, repetitions, ok):
    base = tmp_path / "base.toml"
    base.write_text(TEXT["paper"].replace("seed = 0", f"seed = {2**63 - 1}", 1), encoding="utf-8")
    path = tmp_path / "s.toml"
    path.write_text(f'name = "s"\nbase = "base.toml"\nrepetitions = {repetitions}\n', encoding="utf-8")
    assert main(["sweep", str(path), "--dry-run", "--out", str(tmp_path / "out")]) == (0 if ok else BAD_INPUT)
    held_to_the_contract(0 if ok else BAD_INPUT, capsys.readouterr().err, tmp_path / "out")
