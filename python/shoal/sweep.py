"""Parameter sweeps and Monte-Carlo studies: many runs of one base scenario, in parallel on Dask.

A sweep file (TOML) names a base scenario, fixed changes to it, the parameters to vary and a number of
repetitions::

    name = "radius-speed"            # the sweep's name (default output folder: sweeps/<name>)
    base = "paper"                   # a built-in scenario, or a TOML file relative to this file
    seed = 0                         # seed of the random draws of parameter values, ≥ 0
    repetitions = 20                 # runs per combination; repetition r runs with scenario seed + r

    [set]                            # fixed changes to the base, any scenario key
    "integrator.duration" = 200.0
    "agents.position_jitter" = 1.0   # m: Monte-Carlo starts (std of each coordinate's noise)

    [[parameters]]
    key = "obstacles[*].radius"      # any scenario key; [*] is every element of a list
    values = [5.0, 7.5, 10.0]        # a grid of values

    [[parameters]]
    key = "agents.speed_scale"
    uniform = [0.25, 1.0]            # or log_uniform = [low, high]: values drawn once, with `seed`
    draws = 4

    [[parameters]]
    key = "method"                   # the control law: a method of shoal.methods (methods.toml)
    values = ["exponential", "khatib"]

    [success]                        # what a successful run is: every AUV arrived and
    min_clearance_m = 0.0            # the closest approach to an obstacle surface > this (m)
    min_separation_m = 0.0           # the closest approach of two AUVs > this (m)

``linspace = [start, stop]`` with ``count = n`` gives an evenly spaced grid; a parameter's ``name`` sets
its column name (required when ``key`` is a list of keys that share one value). Every combination of the
parameters' values (in file order, the last varying fastest) is run ``repetitions`` times. Each run is:
base, then ``set``, then the method, then the parameters, then ``seed += repetition``.

Each run has a stable id, a hash of the base scenario (fully resolved, with ``set`` applied), the
method's terms, the parameter values and the repetition. Results go to ``<out>/results/<id>.parquet``,
one file per finished run, written atomically as the run finishes; re-running the same sweep into the
same folder runs only the ids that have no result yet. ``<out>`` also holds ``sweep.toml`` (a resolved
copy of the sweep: parameter values written out, ``base = "base.toml"``), ``base.toml``, ``summary.csv``
(per parameter value), ``combinations.csv`` (per combination) and the figures ``success`` and
``clearance`` (PNG and SVG). Units are SI: m, s, m/s.
"""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import json
import logging
import math
import os
import signal
import threading
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from shoal.errors import ScenarioError
from shoal.scenario import Scenario, get_key

if TYPE_CHECKING:
    import argparse

    import pandas as pd
    import pyarrow as pa
    from rich.console import Console

HELP = "run a parameter sweep or Monte-Carlo study, on a local or an existing Dask cluster"

BUILTIN_DIR = Path(__file__).parent / "sweeps"
METHOD_KEY = "method"

#: Columns that depend on where and how fast a run was computed, not on what was computed.
PROVENANCE_COLUMNS = ("wall_time_s", "worker")


# ---- the sweep file -----------------------------------------------------------------------------------


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, populate_by_name=True)


class ParameterSpec(_Model):
    """One varied parameter: a scenario key (or several sharing a value) and its values."""

    key: str | list[str] = Field(description="scenario key, [*] for every element of a list; or `method`")
    name: str | None = Field(None, description="column name in the results (default: the key)")
    values: list[Any] | None = Field(None, description="a grid of values")
    linspace: list[float] | None = Field(None, description="[start, stop]: `count` evenly spaced values")
    count: int | None = Field(None, description="number of linspace values, ≥ 1")
    uniform: list[float] | None = Field(None, description="[low, high]: `draws` values drawn uniformly")
    log_uniform: list[float] | None = Field(None, description="[low, high], 0 < low: `draws` log-uniform values")
    draws: int | None = Field(None, description="number of random draws, ≥ 1")


class Success(_Model):
    min_clearance_m: float = Field(0.0, description="a run succeeds only if its closest approach to an obstacle surface is larger (m)")
    min_separation_m: float = Field(0.0, description="… and its closest approach of two AUVs is larger (m)")


class SweepFile(_Model):
    name: str
    description: str = ""
    base: str = Field(description="built-in scenario name, or TOML file relative to the sweep file")
    seed: int = Field(0, ge=0, description="seed of the random draws of parameter values")
    repetitions: int = Field(1, ge=1, description="runs per combination; repetition r adds r to the scenario seed")
    set_: dict[str, Any] = Field(default_factory=dict, alias="set", description="fixed changes to the base")
    parameters: list[ParameterSpec] = []
    success: Success = Success()


@dataclass(frozen=True)
class Axis:
    """A varied parameter, resolved: its column, its scenario keys (none for the method) and its values."""

    column: str
    keys: tuple[str, ...]
    values: tuple[Any, ...]
    kind: str  # "method", "bool", "int", "float", "str" or "json"

    @property
    def is_method(self) -> bool:
        return self.kind == "method"

    @property
    def numeric(self) -> bool:
        return self.kind in ("int", "float")

    def cell(self, value: Any) -> Any:
        """The value as stored in its results column."""
        if self.kind == "json":
            return json.dumps(value, sort_keys=True)
        if self.kind == "float":
            return float(value)
        return value


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep."""

    id: str
    index: int
    repetition: int
    seed: int
    values: tuple[Any, ...]  # one per axis
    sweep: Sweep = field(repr=False, compare=False)

    def task(self) -> dict[str, Any]:
        """What a worker needs to compute this run (plain data, no Shoal objects)."""
        method = next((v for a, v in zip(self.sweep.axes, self.values) if a.is_method), None)
        changes = [(k, v) for a, v in zip(self.sweep.axes, self.values) if not a.is_method for k in a.keys]
        row = {"run_id": self.id, "repetition": self.repetition, "run_seed": self.seed}
        row |= {a.column: a.cell(v) for a, v in zip(self.sweep.axes, self.values)}
        return {"base": self.sweep.base_data, "method": method, "changes": changes, "seed": self.seed, "row": row}

    def scenario(self) -> Scenario:
        """This run's scenario (raises ScenarioError if this combination of values is invalid)."""
        task = self.task()
        return build_scenario(task["base"], task["method"], task["changes"], task["seed"])


class Sweep:
    """A validated sweep: ``Sweep.load("file.toml")`` or a built-in name; see the module's description."""

    def __init__(self, spec: SweepFile, source: str, base: Scenario, axes: list[Axis]):
        self.spec, self.source, self.base, self.axes = spec, source, base, axes
        self.base_toml = base.to_toml()
        self.base_data = base.model_dump(by_alias=True)
        self._runs: list[RunSpec] | None = None

    name = property(lambda self: self.spec.name)
    description = property(lambda self: self.spec.description)
    repetitions = property(lambda self: self.spec.repetitions)
    success = property(lambda self: self.spec.success)

    @property
    def columns(self) -> list[str]:
        return [a.column for a in self.axes]

    # ---- construction -------------------------------------------------------------------------------
    @classmethod
    def load(cls, source: str | Path) -> Sweep:
        """A built-in sweep by name, or a sweep file by path. Raises ScenarioError on bad input."""
        from shoal.scenario import read_toml

        path, _, data = read_toml(source, BUILTIN_DIR, "sweep")
        return cls.from_dict(data, source=str(path), root=path.parent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<sweep>", root: str | Path = ".") -> Sweep:
        """Checks everything that can be checked before running (see :func:`_resolve`)."""
        try:
            spec = SweepFile.model_validate(data)
        except ValidationError as e:
            raise ScenarioError.from_validation(source, e, data) from None
        if spec.name in ("", ".", "..") or "/" in spec.name or "\\" in spec.name:
            raise ScenarioError(source, "name", spec.name, "must be usable as a folder name: a sweep is written to sweeps/<name>")
        base = _load_base(spec, source, Path(root))
        base = _apply_set(spec, source, base)
        axes = [_resolve(spec, source, base, i, p) for i, p in enumerate(spec.parameters)]
        _check_axes(source, axes, spec.parameters)
        sweep = cls(spec, source, base, axes)
        _check_values(sweep)
        return sweep

    # ---- the runs ----------------------------------------------------------------------------------------
    def runs(self) -> list[RunSpec]:
        """Every run, in order: combinations in file order (the last parameter fastest), then repetitions."""
        if self._runs is None:
            seed_axis = next((k for k, a in enumerate(self.axes) if "seed" in a.keys), None)
            base_seed = self.base.seed
            runs = []
            combos = itertools.product(*(a.values for a in self.axes))
            for values, repetition in itertools.product(combos, range(self.repetitions)):
                seed = (values[seed_axis] if seed_axis is not None else base_seed) + repetition
                runs.append(RunSpec(self._run_id(values, repetition), len(runs), repetition, int(seed), values, self))
            self._runs = runs
        return self._runs

    def _run_id(self, values: tuple[Any, ...], repetition: int) -> str:
        from shoal.methods import method_terms

        parameters = []
        for axis, value in zip(self.axes, values):
            if axis.is_method:
                parameters.append([METHOD_KEY, value, method_terms(value)])
            else:
                parameters.append([list(axis.keys), value])
        payload = {"base": self.base_toml, "parameters": parameters, "repetition": repetition}
        text = json.dumps(payload, sort_keys=True, separators=(",", ":"), allow_nan=False)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]

    # ---- the results table ---------------------------------------------------------------------------
    def schema(self) -> pa.Schema:
        """The results table's schema: run columns, one column per parameter, metrics, provenance."""
        import pyarrow as pa

        kinds = {"method": pa.string(), "bool": pa.bool_(), "int": pa.int64(), "float": pa.float64(),
                 "str": pa.string(), "json": pa.string()}
        fields = [
            pa.field("run_id", pa.string(), nullable=False),
            pa.field("repetition", pa.int64(), nullable=False),
            pa.field("run_seed", pa.int64(), nullable=False, metadata={"description": "the scenario seed of the run"}),
        ]
        for axis in self.axes:
            meta = {"keys": json.dumps(list(axis.keys)) if axis.keys else METHOD_KEY}
            fields.append(pa.field(axis.column, kinds[axis.kind], metadata=meta))
        fields += [pa.field("status", pa.string(), nullable=False), pa.field("error", pa.string())]
        for name, kind, unit in METRIC_COLUMNS:
            fields.append(pa.field(name, _arrow_type(kind), metadata={"unit": unit} if unit else None))
        fields += [
            pa.field("wall_time_s", pa.float64(), metadata={"unit": "s"}),
            pa.field("worker", pa.string()),
        ]
        return pa.schema(fields, metadata={"shoal_sweep": self.name})

    def resolved_toml(self) -> str:
        """The sweep as a self-contained file beside ``base.toml`` (which holds the base with ``set``
        applied), the parameter values written out: it gives the same runs, with the same ids."""
        import tomlkit

        doc = tomlkit.document()
        doc.add(tomlkit.comment(f"Sweep '{self.name}', resolved by shoal sweep from {self.source}."))
        doc.add(tomlkit.comment("base.toml is its base scenario with [set] applied; the parameter values are written out."))
        doc.add("name", self.name)
        if self.description:
            doc.add("description", self.description)
        doc.add("base", "base.toml")
        doc.add("seed", self.spec.seed)
        doc.add("repetitions", self.repetitions)
        params = tomlkit.aot()
        for axis in self.axes:
            table = tomlkit.table()
            if axis.is_method:
                table.add("key", METHOD_KEY)
            else:
                table.add("key", axis.keys[0] if len(axis.keys) == 1 else list(axis.keys))
            table.add("name", axis.column)
            table.add("values", list(axis.values))
            params.append(table)
        if self.axes:
            doc.add("parameters", params)
        success = tomlkit.table()
        success.add("min_clearance_m", self.success.min_clearance_m)
        success.add("min_separation_m", self.success.min_separation_m)
        doc.add("success", success)
        return tomlkit.dumps(doc)


def builtin_sweeps() -> list[str]:
    return sorted(p.stem for p in BUILTIN_DIR.glob("*.toml"))


# ---- checks: everything is refused before anything runs --------------------------------------------------


def _load_base(spec: SweepFile, source: str, root: Path) -> Scenario:
    candidate = root / spec.base
    if candidate.is_file():
        return Scenario.load(candidate)  # errors in the base name the base file and its key
    from shoal.scenario import BUILTIN_DIR as SCENARIOS, builtin_names

    if not Path(spec.base).suffix and (SCENARIOS / f"{spec.base}.toml").exists():
        return Scenario.load(spec.base)
    raise ScenarioError(source, "base", spec.base,
                        f"no such scenario file (relative to {root}) or built-in scenario (built-ins: {', '.join(builtin_names())})")


def expand_key(data: Any, key: str) -> list[str]:
    """The concrete keys a key with ``[*]`` wildcards stands for (KeyError if a part does not exist;
    ValueError if the key is malformed)."""
    if "[*]" not in key:
        get_key(data, key)
        return [key]
    head, tail = key.split("[*]", 1)
    items = get_key(data, head) if head else data
    if not isinstance(items, list):
        raise KeyError(key)
    return [k for i in range(len(items)) for k in expand_key(data, f"{head}[{i}]{tail}")]


def _set(data: dict[str, Any], key: str, value: Any) -> None:
    """Sets an existing key and drops the provenance of what it replaced (the value is the sweep's now)."""
    from shoal.scenario import set_key

    set_key(data, key, value)
    provenance = data.get("provenance") or {}
    for k in [k for k in provenance if k == key or k.startswith(key + ".") or k.startswith(key + "[")]:
        del provenance[k]


def _keys(data: Any, key: str, source: str, where: str, value: Any, scenario: str) -> list[str]:
    try:
        keys = expand_key(data, key)
    except (KeyError, ValueError, IndexError):
        raise ScenarioError(source, where, value, f"no such key in scenario '{scenario}'") from None
    if not keys:
        raise ScenarioError(source, where, value, f"matches nothing in scenario '{scenario}' (an empty list)")
    return keys


def _apply_set(spec: SweepFile, source: str, base: Scenario) -> Scenario:
    if not spec.set_:
        return base
    data = base.model_dump(by_alias=True)
    owner: dict[str, str] = {}
    for key, value in spec.set_.items():
        if key == METHOD_KEY:
            from shoal.methods import apply_method_data, check_method

            check_method(value, source, f'set."{key}"')
            data = apply_method_data(data, value)
            continue
        for k in _keys(data, key, source, f'set."{key}"', key, base.name):
            _set(data, k, value)
            owner[k] = key
    try:
        return Scenario.from_dict(data, source=f"{base.name} with the sweep's [set]")
    except ScenarioError as e:
        key = owner.get(e.key or "")
        if key is not None:
            raise ScenarioError(source, f'set."{key}"', e.value, e.reason) from None
        raise ScenarioError(source, "set", None, f"gives {e.key} = {e.value!r}: {e.reason}") from None


def _resolve(spec: SweepFile, source: str, base: Scenario, i: int, p: ParameterSpec) -> Axis:
    where = f"parameters[{i}]"
    given = [k for k in ("values", "linspace", "uniform", "log_uniform") if getattr(p, k) is not None]
    if len(given) != 1:
        raise ScenarioError(source, where, given or None, "give exactly one of values, linspace, uniform, log_uniform")
    kind = given[0]
    if kind != "linspace" and p.count is not None:
        raise ScenarioError(source, f"{where}.count", p.count, "goes with linspace only")
    if kind not in ("uniform", "log_uniform") and p.draws is not None:
        raise ScenarioError(source, f"{where}.draws", p.draws, "goes with uniform or log_uniform only")
    keys = [p.key] if isinstance(p.key, str) else list(p.key)
    if not keys:
        raise ScenarioError(source, f"{where}.key", p.key, "is empty: give a scenario key")
    if isinstance(p.key, list) and p.name is None:
        raise ScenarioError(source, f"{where}.name", None, "missing: a parameter with several keys needs a name")
    column = p.name if p.name is not None else keys[0]
    if not column:
        raise ScenarioError(source, f"{where}.name", p.name, "is empty")

    if METHOD_KEY in keys:
        if len(keys) != 1:
            raise ScenarioError(source, f"{where}.key", p.key, "`method` cannot share a parameter with scenario keys")
        if kind != "values":
            raise ScenarioError(source, f"{where}.{kind}", getattr(p, kind), "a method takes `values`: a list of method names")
        values = _nonempty(p.values, source, f"{where}.values")
        from shoal.methods import check_method

        for j, v in enumerate(values):
            check_method(v, source, f"{where}.values[{j}]")
        _unique(values, source, f"{where}.values")
        return Axis(column, (), tuple(values), "method")

    if kind == "values":
        values = _nonempty(p.values, source, f"{where}.values")
        _unique(values, source, f"{where}.values")
    elif kind == "linspace":
        start, stop = _pair(p.linspace, source, f"{where}.linspace")
        if p.count is None:
            raise ScenarioError(source, f"{where}.count", None, "missing: linspace needs a count")
        if p.count < 1:
            raise ScenarioError(source, f"{where}.count", p.count, "must be ≥ 1")
        if p.count > 1 and start == stop:
            raise ScenarioError(source, f"{where}.linspace", p.linspace, "is an empty range: start = stop")
        values = [float(v) for v in np.linspace(start, stop, p.count)]
    else:
        low, high = _pair(getattr(p, kind), source, f"{where}.{kind}")
        if not low < high:
            raise ScenarioError(source, f"{where}.{kind}", [low, high], "is an empty range: low must be < high")
        if kind == "log_uniform" and low <= 0:
            raise ScenarioError(source, f"{where}.{kind}", [low, high], "must be > 0 for a log-uniform range")
        if p.draws is None:
            raise ScenarioError(source, f"{where}.draws", None, f"missing: {kind} needs a number of draws")
        if p.draws < 1:
            raise ScenarioError(source, f"{where}.draws", p.draws, "must be ≥ 1")
        rng = np.random.default_rng([spec.seed, i])
        if kind == "uniform":
            drawn = rng.uniform(low, high, p.draws)
        else:
            drawn = np.exp(rng.uniform(math.log(low), math.log(high), p.draws))
        values = [float(v) for v in drawn]
    return Axis(column, tuple(keys), tuple(values), _kind(values))


def _nonempty(values: list[Any] | None, source: str, where: str) -> list[Any]:
    if not values:
        raise ScenarioError(source, where, values, "is empty: give at least one value")
    return values


def _unique(values: list[Any], source: str, where: str) -> None:
    seen: dict[str, int] = {}
    for j, v in enumerate(values):
        text = json.dumps(v, sort_keys=True)
        if text in seen:
            raise ScenarioError(source, f"{where}[{j}]", v, f"repeats {where}[{seen[text]}]: each run would be made twice")
        seen[text] = j


def _pair(pair: list[float], source: str, where: str) -> tuple[float, float]:
    if len(pair) != 2:
        raise ScenarioError(source, where, pair, "must be a pair [low, high]")
    return float(pair[0]), float(pair[1])


def _kind(values: list[Any]) -> str:
    if all(isinstance(v, bool) for v in values):
        return "bool"
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return "int"
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return "float"
    if all(isinstance(v, str) for v in values):
        return "str"
    return "json"


RESERVED = {"run_id", "repetition", "run_seed", "status", "error", "success", *PROVENANCE_COLUMNS}


def _check_axes(source: str, axes: list[Axis], specs: list[ParameterSpec]) -> None:
    columns: dict[str, int] = {}
    methods = [i for i, a in enumerate(axes) if a.is_method]
    if len(methods) > 1:
        raise ScenarioError(source, f"parameters[{methods[1]}].key", METHOD_KEY, f"the method is already varied by parameters[{methods[0]}]")
    metric_names = {name for name, _, _ in METRIC_COLUMNS}
    for i, axis in enumerate(axes):
        where = f"parameters[{i}].name" if specs[i].name is not None else f"parameters[{i}].key"
        if axis.column in RESERVED or axis.column in metric_names:
            raise ScenarioError(source, where, axis.column, "is a column of the results table already: give the parameter another name")
        if axis.column in columns:
            raise ScenarioError(source, where, axis.column, f"is the column of parameters[{columns[axis.column]}] already: give it a name")
        columns[axis.column] = i


def _variants(sweep: Sweep) -> list[tuple[str | None, dict[str, Any]]]:
    """The base's data under each method the sweep varies (or the base alone)."""
    from shoal.methods import apply_method_data

    method = next((a for a in sweep.axes if a.is_method), None)
    if method is None:
        return [(None, sweep.base_data)]
    return [(m, apply_method_data(sweep.base_data, m)) for m in method.values]


def _check_values(sweep: Sweep) -> None:
    """Each key exists (under every method) and each value, alone, gives a valid scenario."""
    owner: dict[str, int] = {}
    for i, axis in enumerate(sweep.axes):
        if axis.is_method:
            continue
        spec = sweep.spec.parameters[i]
        kind = next(k for k in ("values", "linspace", "uniform", "log_uniform") if getattr(spec, k) is not None)
        for method, data in _variants(sweep):
            scenario = sweep.base.name + (f"' under method '{method}" if method else "")
            concrete = [k for key in axis.keys for k in _keys(data, key, sweep.source, f"parameters[{i}].key", key, scenario)]
            for k in concrete:
                if owner.get(k, i) != i:
                    raise ScenarioError(sweep.source, f"parameters[{i}].key", k, f"is varied by parameters[{owner[k]}] already")
                owner[k] = i
            for j, value in enumerate(axis.values):
                trial = json.loads(json.dumps(data))
                for k in concrete:
                    _set(trial, k, value)
                try:
                    Scenario.from_dict(trial, source=scenario)
                except ScenarioError as e:
                    where = f"parameters[{i}].values[{j}]" if kind == "values" else f"parameters[{i}].{kind}"
                    under = f" (under method '{method}')" if method else ""
                    raise ScenarioError(sweep.source, where, value, f"gives {e.key} = {e.value!r}{under}: {e.reason}") from None


# ---- one run, on a worker ------------------------------------------------------------------------------


class RunDiverged(RuntimeError):
    """The state of a run became non-finite."""


def build_scenario(base: dict[str, Any], method: str | None, changes: list[tuple[str, Any]], seed: int) -> Scenario:
    """A run's scenario: base data, then the method, then the changes (wildcards expanded), then its seed."""
    data = json.loads(json.dumps(base))
    if method is not None:
        from shoal.methods import apply_method_data

        data = apply_method_data(data, method)
    for key, value in changes:
        for k in expand_key(data, key):
            _set(data, k, value)
    data["seed"] = seed
    return Scenario.from_dict(data, source=f"{data['name']} (sweep run)")


def checked_simulate(scenario: Scenario, threads: int | None = 1):
    """:func:`shoal.simulate`, raising :class:`RunDiverged` if the state became non-finite."""
    from shoal.run import simulate

    run = simulate(scenario, threads=threads)
    finite = np.isfinite(run.positions).all(axis=(1, 2)) & np.isfinite(run.velocities).all(axis=(1, 2))
    if not finite.all():
        first = int(np.argmin(finite))
        raise RunDiverged(f"the state became non-finite (first recorded at t = {float(run.t[first]):.6g} s)")
    return run


#: (column, kind, unit) of the metrics in the results table; see :func:`shoal.metrics.summarize`.
METRIC_COLUMNS: list[tuple[str, str, str | None]] = [
    ("n_agents", "int", None),
    ("duration_s", "float", "s"),
    ("steps", "int", None),
    ("all_arrived", "bool", None),
    ("arrived", "int", None),
    ("last_arrival_s", "float", "s"),
    ("mean_arrival_s", "float", "s"),
    ("min_clearance_m", "float", "m"),
    ("min_clearance_auv", "int", None),
    ("min_clearance_obstacle", "int", None),
    ("min_clearance_time_s", "float", "s"),
    ("min_separation_m", "float", "m"),
    ("min_separation_time_s", "float", "s"),
    ("max_components", "int", None),
    ("final_components", "int", None),
    ("final_deviation_energy_m2", "float", "m²"),
    ("mean_path_length_m", "float", "m"),
    ("total_control_effort_m2_s3", "float", "m²/s³"),
    ("arrival_time_s", "float_list", "s"),
    ("metrics_json", "str", None),
]


def _arrow_type(kind: str) -> pa.DataType:
    import pyarrow as pa

    if kind == "float_list":
        return pa.list_(pa.field("element", pa.float64()))  # named as Parquet names list items
    return {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "str": pa.string()}[kind]


def metric_cells(metrics: dict[str, Any]) -> dict[str, Any]:
    """The metrics of one run as results-table cells."""
    arrivals = [a for a in metrics["arrival_time_s"] if a is not None]
    cells = {name: metrics.get(name) for name, _, _ in METRIC_COLUMNS}
    cells["mean_arrival_s"] = float(np.mean(arrivals)) if arrivals else None
    cells["mean_path_length_m"] = float(np.mean(metrics["path_length_m"])) if metrics["path_length_m"] else None
    cells["total_control_effort_m2_s3"] = float(np.sum(metrics["control_effort_m2_s3"]))
    cells["arrival_time_s"] = list(metrics["arrival_time_s"])
    cells["metrics_json"] = json.dumps(metrics, sort_keys=True)
    return cells


def execute_run(task: dict[str, Any]) -> dict[str, Any]:
    """Computes one run (on a Dask worker) and returns its results row. An exception of the run is
    recorded in the row (``status = "failed"``, ``error``), never raised."""
    start = time.perf_counter()
    row = dict(task["row"])
    row |= {name: None for name, _, _ in METRIC_COLUMNS}
    try:
        scenario = build_scenario(task["base"], task["method"], task["changes"], task["seed"])
        run = checked_simulate(scenario, threads=1)
        row |= metric_cells(run.metrics)
        row |= {"status": "ok", "error": None}
    except Exception as e:  # noqa: BLE001 - any failure of a run is a result of the sweep
        row |= {"status": "failed", "error": f"{type(e).__name__}: {e}"}
    row["wall_time_s"] = time.perf_counter() - start
    row["worker"] = _worker_name()
    return row


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return "local"


def _probe() -> dict[str, str]:
    """What a worker runs: the version of Shoal it imports."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return {"shoal": version("shoal")}
    except PackageNotFoundError:
        return {"shoal": "unknown"}


# ---- the results folder ------------------------------------------------------------------------------


def results_dir(out: Path) -> Path:
    return Path(out) / "results"


def write_row(out: Path, row: dict[str, Any], schema: pa.Schema) -> Path:
    """Writes one run's row as ``results/<run_id>.parquet``, atomically (temp name, fsync, rename)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from shoal.atomic import atomic_path

    table = pa.Table.from_pylist([row], schema=schema)
    path = results_dir(out) / f"{row['run_id']}.parquet"
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return path


def read_table(out: str | Path, sweep: Sweep) -> pd.DataFrame:
    """This sweep's results in ``out``, one row per run that has a result, in run order.

    Every part file is read as one dataset (pyarrow.dataset); rows of other sweeps are ignored, and if a
    run id appears twice (it cannot, unless files were copied in by hand) its first successful row is kept.
    A ``success`` column is added from the sweep's ``[success]`` criteria.
    """
    import pandas as pd
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.dataset as ds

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
    """A run succeeds if it completed, every AUV arrived, and it kept the clearance and separation."""
    ok = frame["status"] == "ok"
    arrived = frame["all_arrived"].fillna(False).astype(bool)
    clearance = frame["min_clearance_m"]
    separation = frame["min_separation_m"]
    clear = clearance.isna() | (clearance > success.min_clearance_m)  # no obstacles: nothing to hit
    apart = separation.isna() | (separation > success.min_separation_m)  # no pair ever within range
    return (ok & arrived & clear & apart).astype(bool)


def read_results(out: str | Path) -> pd.DataFrame:
    """The results table of the sweep written to ``out`` (from its resolved ``sweep.toml``)."""
    return read_table(out, Sweep.load(Path(out) / "sweep.toml"))


@contextlib.contextmanager
def _locked(out: Path) -> Iterator[None]:
    """Holds ``out/.lock`` so that two sweeps never write to one folder at once."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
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
    """Removes temporary files that an interrupted sweep left (we hold the folder's lock)."""
    from shoal.atomic import PARTIAL_GLOB

    for p in results_dir(out).glob(PARTIAL_GLOB):
        with contextlib.suppress(FileNotFoundError):
            p.unlink()


# ---- running a sweep ---------------------------------------------------------------------------------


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


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _connect(scheduler: str | None, workers: int | None, console: Console | None):
    """A Dask client: to the scheduler at ``scheduler``, or to a local cluster started here."""
    from distributed import Client

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="15s", set_as_default=False)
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
    from distributed import LocalCluster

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
    from importlib.metadata import PackageNotFoundError, version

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
    if workers is not None and workers < 1:
        raise ScenarioError("command line", "--workers", workers, "must be ≥ 1")
    if workers is not None and scheduler is not None:
        raise ScenarioError("command line", "--workers", workers, "applies to the local cluster only, not with --scheduler")
    from shoal.atomic import write_text

    out = Path(out)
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
            _run_all(sweep, out, todo, outcome, scheduler, workers, console, progress)
            outcome.table = read_table(out, sweep)
        from shoal.sweep_report import write_report

        outcome.written = write_report(sweep, outcome.table, out, figures=figures)
    return outcome


def _count_other(out: Path, runs: list[RunSpec]) -> int:
    ids = {r.id for r in runs}
    return sum(1 for p in results_dir(out).glob("*.parquet") if not p.name.startswith(".") and p.stem not in ids)


def _run_all(sweep: Sweep, out: Path, todo: list[RunSpec], outcome: Outcome, scheduler: str | None,
             workers: int | None, console: Console | None, progress: bool) -> None:
    from distributed.client import FutureCancelledError
    from distributed.scheduler import KilledWorker
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    schema = sweep.schema()
    queue = deque(todo)
    pending: dict[Any, RunSpec] = {}
    client, cluster = _connect(scheduler, workers, console)
    try:
        _check_workers(client, console)
        bar = Progress(
            TextColumn("{task.description}"),
            BarColumn(bar_width=24),
            MofNCompleteColumn(),
            TextColumn("[red]{task.fields[failed]} failed[/red]"),
            TextColumn("{task.fields[running]} running"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(compact=True),
            console=console,
            disable=not progress or console is None,
        )
        if progress and console is not None:
            where = f"the Dask cluster at {scheduler}" if scheduler else f"a local cluster of {len(client.nthreads())} workers"
            console.print(f"sweep '{sweep.name}': running {len(todo)} of {outcome.total} runs on {where}")
        with bar:
            task = bar.add_task(sweep.name, total=outcome.total, completed=outcome.skipped,
                                failed=0, running=0)
            nthreads, polled = 1, 0.0
            while queue or pending:
                try:
                    now = time.monotonic()
                    if now - polled > 0.5:
                        nthreads = max(1, sum(client.nthreads().values()))
                        ours = {f.key for f in pending}
                        running = sum(1 for keys in client.processing().values() for k in keys if k in ours)
                        bar.update(task, running=running)
                        polled = now
                    while queue and len(pending) < max(8, 4 * nthreads):
                        spec = queue.popleft()
                        future = client.submit(execute_run, spec.task(), key=f"shoal-run-{spec.id}", pure=False)
                        pending[future] = spec
                except (OSError, TimeoutError) as e:  # the scheduler is gone: what is left stays to do
                    why = f"lost the connection to the Dask scheduler ({type(e).__name__}: {e})"
                    outcome.unfinished += [(s.id, why) for s in [*pending.values(), *queue]]
                    pending.clear()
                    break
                finished = [f for f in pending if f.done()]
                if not finished:
                    time.sleep(0.05)
                    continue
                for future in finished:
                    spec = pending.pop(future)
                    if future.status == "finished":
                        row = future.result()
                    else:
                        try:
                            error = future.exception()
                        except FutureCancelledError as e:
                            error = e
                        if not isinstance(error, KilledWorker):  # lost, not a result: a re-run runs it again
                            outcome.unfinished.append((spec.id, f"{type(error).__name__}: {error}"))
                            future.release()
                            continue
                        row = _failed_row(spec, f"KilledWorker: every worker that ran it died ({error})")
                    write_row(out, row, schema)
                    future.release()
                    outcome.ran += 1
                    if row["status"] != "ok":
                        outcome.failed += 1
                    bar.update(task, advance=1, failed=outcome.failed, running=min(len(pending), nthreads))
            bar.update(task, running=0)
    finally:
        for future in pending:
            future.cancel()
        client.close()
        if cluster is not None:
            cluster.close()


def _failed_row(spec: RunSpec, error: str) -> dict[str, Any]:
    row = spec.task()["row"]
    row |= {name: None for name, _, _ in METRIC_COLUMNS}
    return row | {"status": "failed", "error": error, "wall_time_s": None, "worker": None}


# ---- from Python -----------------------------------------------------------------------------------------


def sweep(
    spec: str | Path | Sweep | dict[str, Any],
    out: str | Path | None = None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    figures: bool = True,
) -> pd.DataFrame:
    """Runs a sweep (a file, a built-in name, a :class:`Sweep` or the file's content as a dict) and
    returns its results as a pandas DataFrame, one row per run in run order.

    ``out`` (default ``sweeps/<name>``) holds the results; runs already there are not run again.
    ``scheduler`` is the address of a Dask scheduler (default: a local cluster of ``workers`` processes,
    one per core). Runs that failed are rows with ``status = "failed"`` and their ``error``.
    """
    from rich.console import Console

    if isinstance(spec, dict):
        spec = Sweep.from_dict(spec)
    elif not isinstance(spec, Sweep):
        spec = Sweep.load(spec)
    out = Path(out) if out is not None else Path("sweeps") / spec.name
    outcome = execute(spec, out, scheduler=scheduler, workers=workers, retry_failed=retry_failed,
                      console=Console(stderr=True), progress=progress, figures=figures)
    return outcome.table


# ---- the command line ------------------------------------------------------------------------------


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", nargs="?", metavar="FILE", help="sweep file (TOML) or built-in sweep name")
    parser.add_argument("--out", metavar="DIR", help="results folder (default: sweeps/<name>); re-running resumes")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of a running Dask scheduler, e.g. tcp://host:8786 (default: start a local cluster)")
    parser.add_argument("--workers", type=int, metavar="N", help="worker processes of the local cluster (default: one per core)")
    parser.add_argument("--retry-failed", action="store_true", help="run again the runs recorded as failed")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG/SVG figures")
    parser.add_argument("--dry-run", action="store_true", help="check the file and count the runs, without running")
    parser.add_argument("--list", action="store_true", help="list the built-in sweeps")


def run(args: argparse.Namespace, console: Console) -> int:
    from rich.table import Table

    from shoal.sweep_report import summary_table

    if args.list:
        table = Table(title="Built-in sweeps")
        for column in ("name", "runs", "description"):
            table.add_column(column, justify="right" if column == "runs" else "left")
        for name in builtin_sweeps():
            s = Sweep.load(name)
            table.add_row(name, str(len(s.runs())), s.description)
        console.print(table)
        return 0
    if args.file is None:
        raise ScenarioError("command line", "FILE", None, "missing: give a sweep file or a built-in sweep name (--list shows them)")
    sweep_ = Sweep.load(args.file)
    out = Path(args.out) if args.out else Path("sweeps") / sweep_.name
    if args.dry_run:
        runs = sweep_.runs()
        done = read_table(out, sweep_) if results_dir(out).is_dir() else None
        console.print(f"[green]ok[/green] {sweep_.source}: sweep '{sweep_.name}' of scenario '{sweep_.base.name}', "
                      f"{len(runs)} runs ({' × '.join(str(len(a.values)) for a in sweep_.axes) or '1'} combinations "
                      f"× {sweep_.repetitions} repetitions)")
        for axis in sweep_.axes:
            console.print(f"  {axis.column}: {', '.join(map(str, axis.values))}")
        if done is not None:
            console.print(f"  {len(done)} of them already have a result in {out}")
        return 0
    outcome = execute(sweep_, out, scheduler=args.scheduler, workers=args.workers, retry_failed=args.retry_failed,
                      console=console, progress=True, figures=not args.no_figures)
    if outcome.skipped:
        console.print(f"{outcome.skipped} of {outcome.total} runs already had a result in {out}: not run again")
    if outcome.other_rows:
        console.print(f"{out / 'results'} also holds {outcome.other_rows} results of runs not in this sweep: kept, not shown")
    console.print(summary_table(sweep_, outcome.table))
    for path in outcome.written:
        console.print(f"[green]wrote[/green] {path}")
    failed = outcome.table[outcome.table["status"] != "ok"]
    for run_id, error in zip(failed["run_id"][:5], failed["error"][:5]):
        console.print(f"[red]failed[/red] {run_id}: {error}", soft_wrap=True, highlight=False)
    if len(failed) > 5:
        console.print(f"[red]… and {len(failed) - 5} more failed runs[/red] (column `error` of the results)")
    if outcome.unfinished:
        console.print(f"[red]{len(outcome.unfinished)} runs did not finish[/red] (e.g. {outcome.unfinished[0][1]}); "
                      "run the same command again to run them", soft_wrap=True, highlight=False)
    from shoal.cli import RUN_FAILED

    return RUN_FAILED if len(failed) or outcome.unfinished else 0


# ---- ``shoal.sweep`` is this module, and calling it runs a sweep --------------------------------------


class _SweepModule(type(json)):  # types.ModuleType
    """This module, callable: ``shoal.sweep(...)`` is :func:`sweep`, and ``shoal.sweep.Sweep``,
    ``import shoal.sweep`` and ``from shoal.sweep import ...`` all still name the module's contents."""

    __call__ = staticmethod(sweep)


import sys as _sys  # noqa: E402

_sys.modules[__name__].__class__ = _SweepModule
