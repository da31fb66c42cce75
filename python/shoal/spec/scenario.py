"""Scenarios: a typed, validated description of one experiment, read from and written to TOML.

A scenario holds the initial swarm, the target, the obstacles, the control law (a list of terms, see
:mod:`shoal.terms`), the integrator and the provenance of its values. Units are SI: m, s, m/s, m/s².

Structure and types are checked here; value ranges are checked by the engine, whose error keys are
mapped back to the scenario's keys, so each range is defined once. A scenario never changes once
validated; the engine's compiled world of it (``Scenario.compiled``) is made once, and a gridded
current's or a bathymetry's file is read once.
"""

from __future__ import annotations

import copy
import copyreg
import functools
import json
import math
import re
import weakref
from functools import cached_property
from pathlib import Path
import types
import warnings
from typing import Annotated, Any, Literal, Union, get_args, get_origin

import numpy as np
import tomlkit
from pydantic import Field, ValidationError, field_validator, model_validator

from shoal._core import ParameterError, World, check_environment, schema, vehicle_capability
from shoal.errors import DockedWarning, ScenarioError, StepWarning, UnknownKey, did_you_mean
from shoal.extras import MissingExtra
from shoal.spec import defaults, formation_route
from shoal.spec.acoustic import Acoustic
from shoal.spec.currents import Current
from shoal.spec.environment import Environment
from shoal.spec.escape import Escape
from shoal.spec.estimates import Navigation
from shoal.spec.formations import Formation
from shoal.spec.guidance import Guidance
from shoal.spec.keys import dotted_keys, get_key, keys_for, set_key, split
from shoal.spec.limits import (DEFAULT_PROXIMITY_RANGE, MAX_AGENT_STEPS, MAX_AGENTS, MAX_CELL_AGENTS, MAX_FRAMES,
                               MAX_IN_FLIGHT, MAX_INTEGER, MAX_MAGNITUDE, MAX_OBSTACLES, MAX_STEPS, SEARCH_SKIN,
                               check_count, check_data, check_name, check_steps)
from shoal.spec.model import SpecModel, validation_error
from shoal.spec.obstacles import Obstacle, shape_data
from shoal.spec.ocean_data import DataError
from shoal.spec.safety import Safety
from shoal.spec.source import SCENARIOS_DIR, builtin_path, read_toml
from shoal.spec.source import builtin_names as _builtin_names
from shoal.spec.starts import COINCIDENT, closest_pair_within, crowded_cell
from shoal.spec.terms import Term
from shoal.spec.vehicles import DoubleIntegrator, Vehicle

BUILTIN_DIR = SCENARIOS_DIR
#: The built-in loaded last, by (path, modification time, size) of its file (see :meth:`Scenario.load`).
_BUILTINS: dict[tuple[str, int, int], Scenario] = {}

#: Where a value comes from: the paper, this project's assumption, tuning, derived from other values (each
#: explained in docs/paper.md), or Shoal's default derived from the rest of the scenario because the file
#: leaves it out (worked out again whenever the scenario is loaded or changed: shoal.spec.defaults).
Provenance = Literal["paper", "assumed", "tuned", "derived", "default"]


class Integrator(SpecModel):
    """Semi-implicit Euler: p += dt·u, optional cap ‖p‖ ≤ v_max, q += dt·p."""

    dt: float = Field(0.02, description="time step (s), > 0")
    duration: float | None = Field(None, description="simulated time (s), > 0; steps = round(duration / dt); "
                                   "default: derived from the distance to the goal (shoal.spec.defaults)")
    v_max: float | None = Field(None, description="speed cap (m/s), > 0, or none: the double integrator's (as vehicle.v_max)")
    record_every: int = Field(1, ge=1, le=MAX_STEPS, description="record every k-th step (steps), ≥ 1")

    @property
    def steps(self) -> int:
        """round(duration / dt) (held to shoal.spec.limits.MAX_STEPS when the scenario is checked)."""
        ratio = self.duration / self.dt
        return int(round(ratio)) if ratio < MAX_STEPS + 1 else MAX_STEPS + 1


class Target(SpecModel):
    position: list[float] = Field(description="target g (m), D coordinates")
    safe_radius: float | None = Field(None, description="radius of the safe area around g (m), > 0; default: "
                                      "derived from the swarm's size (shoal.spec.defaults)")
    settle_radius: float | None = Field(
        None, ge=0, description="radius of the region around g the attraction stops at (m), ≥ 0: the pull acts on "
        "the distance to its edge and vanishes inside, so that a swarm settles in a region its own size instead of "
        "pressing into one point; 0: the point g. Default: 0, or, for a target given by its position alone, derived "
        "from the swarm's size (shoal.spec.defaults)")


class Grid(SpecModel):
    """Agents on a rectangular grid, filled row by row: agent i at origin + spacing·(i mod columns, i // columns)."""

    origin: list[float] = Field(description="position of agent 0 (m)")
    spacing: float | None = Field(None, gt=0, description="grid spacing (m), > 0; default: the formation's spacing d")
    columns: int | None = Field(None, ge=1, description="agents per row, ≥ 1; default: ⌈√count⌉")
    count: int = Field(ge=1, le=MAX_AGENTS, description="number of agents, ≥ 1")


class Ring(SpecModel):
    """Agents evenly on a horizontal circle: agent i at centre + radius·(cos 2πi/count, sin 2πi/count, 0)."""

    centre: list[float] = Field(description="centre of the circle (m)")
    radius: float = Field(gt=0, description="radius of the circle (m), > 0")
    count: int = Field(ge=1, le=MAX_AGENTS, description="number of agents, ≥ 1")


class Agents(SpecModel):
    """The initial swarm: explicit positions, a grid or a ring; velocities (zero if absent) with optional speed
    changes; optionally each AUV's own goal."""

    positions: list[list[float]] | None = Field(None, description="initial positions (m), N × D")
    grid: Grid | None = None
    ring: Ring | None = None
    velocities: list[list[float]] | None = Field(None, description="initial velocities (m/s), N × D; zero if absent")
    goals: list[list[float]] | Literal["opposite"] | None = Field(
        None, description="each AUV's own goal (m), N × D: where its target terms pull and where it arrives (within "
        "target.safe_radius); \"opposite\": its start reflected through target.position; absent: target.position, "
        "for every AUV")
    assign_goals: bool = Field(
        False, description="assign the goals to the AUVs anew at the start, the sum of the squared lengths of their ways "
        "(the planner's with [guidance]) made least (CAPT's criterion, solved by the Hungarian method); needs goals")
    docked: bool = Field(
        False, description="allow starts within the required clearance of an obstacle (AUVs docked against a quay, "
        "outside it): the run warns instead of refusing, and a docked AUV's contact at its start is no collision "
        "(leaving and coming closer again is)")
    speed_offset: float = Field(
        0.0, description="added to every initial speed, direction kept, floored at 0 (m/s): -0.8 is the paper's deceleration"
    )
    speed_scale: float = Field(1.0, ge=0, description="multiplies every initial velocity, ≥ 0")
    position_jitter: float = Field(
        0.0, ge=0, description="std of a Gaussian added to each initial coordinate (m), ≥ 0; drawn from the scenario's seed"
    )
    velocity_jitter: float = Field(
        0.0,
        ge=0,
        description="std of a Gaussian added to each initial velocity component after speed_offset and speed_scale "
        "(m/s), ≥ 0; drawn from the scenario's seed",
    )

    @field_validator("positions")
    @classmethod
    def _not_empty(cls, positions: list[list[float]] | None) -> list[list[float]] | None:
        if positions is not None and not positions:
            raise ValueError("is empty: a scenario needs at least one agent")
        return positions

    @model_validator(mode="after")
    def _one_source(self) -> Agents:
        if sum(layout is not None for layout in (self.positions, self.grid, self.ring)) != 1:
            raise ValueError("give exactly one of agents.positions, agents.grid and agents.ring")
        return self

    @property
    def count(self) -> int:
        """N, the number of AUVs."""
        if self.positions is not None:
            return len(self.positions)
        return (self.grid or self.ring).count

    def initial_positions(self, dim: int, seed: int = 0) -> np.ndarray:
        """(N, D) positions in m, with ``position_jitter`` (m) noise drawn from ``seed`` when it is > 0."""
        if self.positions is not None:
            q = np.array(self.positions, dtype=float).reshape(len(self.positions), -1)
        elif self.ring is not None:
            r = self.ring
            angle = 2.0 * np.pi * np.arange(r.count) / r.count
            q = np.zeros((r.count, dim))
            q[:, 0], q[:, 1] = r.radius * np.cos(angle), r.radius * np.sin(angle)
            q = q + np.asarray(r.centre, dtype=float)
        else:
            g = self.grid
            i = np.arange(g.count)
            offsets = np.zeros((g.count, dim))
            offsets[:, 0] = i % g.columns
            offsets[:, 1] = i // g.columns
            q = np.asarray(g.origin, dtype=float) + g.spacing * offsets
        if self.position_jitter > 0.0:
            q = q + self.position_jitter * _jitter_noise(seed, q.shape)[0]
        return q

    def initial_velocities(self, n: int, dim: int, seed: int = 0) -> np.ndarray:
        """(N, D) velocities in m/s after the speed offset and scale, then ``velocity_jitter`` (m/s) noise
        drawn from ``seed`` when it is > 0."""
        p = np.zeros((n, dim)) if self.velocities is None else np.array(self.velocities, dtype=float)
        if self.speed_offset != 0.0:
            speed = np.linalg.norm(p, axis=1, keepdims=True)
            factor = np.divide(np.maximum(0.0, speed + self.speed_offset), speed, out=np.zeros_like(speed), where=speed > 0)
            p = p * factor
        p = p * self.speed_scale
        if self.velocity_jitter > 0.0:
            p = p + self.velocity_jitter * _jitter_noise(seed, p.shape)[1]
        return p


def _jitter_noise(seed: int, shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Standard normal noise for the positions and the velocities, in this order, from
    ``numpy.random.default_rng(seed)``: each is the same for a seed whatever the other's magnitude."""
    rng = np.random.default_rng(seed)
    return rng.standard_normal(shape), rng.standard_normal(shape)


class ControllerSpec(SpecModel):
    terms: list[Term] = Field(description="u_i = sum of the terms, in this order; default: the paper's law, "
                              "parameter set R1")
    escape: Escape | None = Field(None, description="see shoal.spec.escape: stall detection and escape from local minima; none: off")


def _stable_dt(c: float, k: float) -> float:
    """The largest dt (s) for which the semi-implicit Euler step of ẍ = −k·x − c·ẋ (k in 1/s², c in 1/s)
    is stable: c·dt < 2 and k·dt² + 2c·dt < 4 (Jury's test)."""
    by_damping = 2.0 / c if c > 0 else math.inf
    by_stiffness = (math.sqrt(c * c + 4.0 * k) - c) / k if k > 0 else math.inf
    return min(by_damping, by_stiffness)


class Scenario(SpecModel):
    """One experiment. ``Scenario.load("paper")`` reads a built-in; ``Scenario.load("my.toml")`` a file."""

    name: str
    description: str = ""
    dim: Literal[2, 3] = 2
    seed: int = Field(0, ge=0, le=MAX_INTEGER, description="seed of every random choice the scenario makes, ≥ 0")
    geo_origin: list[float] | None = Field(
        None, description="[longitude, latitude] (°, WGS 84) of the local frame's x = y = 0 (x east, y north, in m "
        "of a transverse Mercator projection there): needed by current and bathymetry files in longitude/latitude")
    integrator: Integrator = Field(default_factory=Integrator)
    target: Target
    obstacles: list[Obstacle] = Field([], description="see shoal.spec.obstacles: discs, boxes, polygons, walls (2-D); "
                                      "spheres, pillars, boxes, seabed, surface, bathymetry (3-D); fixed or moving")
    agents: Agents
    vehicle: Vehicle = Field(default_factory=DoubleIntegrator, description="see shoal.spec.vehicles; default: the paper's")
    controller: ControllerSpec = Field(description="the control law; default: the paper's (parameter set R1)")
    current: Current | None = Field(None, description="see shoal.spec.currents: uniform, shear, vortex or gridded; none: still water")
    acoustic: Acoustic | None = Field(None, description="see shoal.spec.acoustic: range, latency, loss, noise; none: perfect links")
    navigation: Navigation | None = Field(None, description="see shoal.spec.estimates: each AUV acts on its own "
                                          "estimate, dead reckoned and fixed acoustically; none: it knows its true state")
    safety: Safety | None = Field(None, description="see shoal.spec.safety: the separation and clearance a safe run "
                                  "keeps (default: from the hull radius) and the safety filter; none: measured, no filter")
    guidance: Guidance | None = Field(None, description="see shoal.spec.guidance: a way planned past walls and dead ends; "
                                      "none: the target terms pull straight toward the target")
    formation: Formation | None = Field(None, description="see shoal.spec.formations: a shape of slots kept round a "
                                        "reference point on waypoints; none: the law's own lattice")
    environment: Environment | None = Field(
        None, description="see shoal.spec.environment: observations, actions, reward as a reinforcement-learning "
        "environment; none: its defaults"
    )
    provenance: dict[str, Provenance] = Field(
        default_factory=dict,
        description="where each value comes from: the paper, this project's assumption, tuning, derived, or "
        "Shoal's default derived from the rest of the scenario",
    )
    engine_tables: dict[str, Any] = Field(
        default_factory=dict,
        description="tables of the engine's world description that this layer does not model, as written (in a "
        "file: top-level tables of their own names); the engine checks them and its errors name their keys",
    )

    @model_validator(mode="before")
    @classmethod
    def _engine_tables(cls, data: Any) -> Any:
        """Top-level tables the engine reads and this layer does not model go to ``engine_tables``."""
        if isinstance(data, dict) and any(key in engine_only_tables() for key in data):
            tables = {key: data[key] for key in data if key in engine_only_tables()}
            data = {**{k: v for k, v in data.items() if k not in tables}, "engine_tables": tables}
        return data

    @model_validator(mode="before")
    @classmethod
    def _disc_by_default(cls, data: Any) -> Any:
        """An obstacle without ``type`` is a disc (as before there were other shapes)."""
        if isinstance(data, dict) and isinstance(data.get("obstacles"), list):
            obstacles = [{"type": "disc", **o} if isinstance(o, dict) and "type" not in o else o for o in data["obstacles"]]
            data = {**data, "obstacles": obstacles}
        return data

    @field_validator("name")
    @classmethod
    def _folder_name(cls, name: str) -> str:
        return check_name(name, "a run is written to <out>/<name>")

    # ---- construction -------------------------------------------------------------------------------
    @classmethod
    def load(cls, source: str | Path) -> Scenario:
        """A built-in scenario by name, or a TOML file by path. Raises ScenarioError on bad input. A
        built-in is read and checked once in a process (a scenario never changes once validated): loaded
        again, while its file is unchanged, it is the same object."""
        builtin = builtin_path(source, BUILTIN_DIR) if isinstance(source, str | Path) else None
        if builtin is not None:
            stat = builtin.stat()
            key = (str(builtin), stat.st_mtime_ns, stat.st_size)
            if key in _BUILTINS:
                return _BUILTINS[key]
        path, _, data = read_toml(source, BUILTIN_DIR, "scenario")

        def beside(table: Any, kind: str) -> Any:  # a data file is relative to the scenario's
            if (isinstance(table, dict) and table.get("type") == kind and isinstance(table.get("file"), str)
                    and not Path(table["file"]).is_absolute()):
                return {**table, "file": str((path.parent / table["file"]).resolve())}
            return table

        if "name" not in data and source != path.stem:  # a file: named after it
            data["name"] = path.stem
        if "current" in data:
            data["current"] = beside(data["current"], "gridded")
        if isinstance(data.get("obstacles"), list):
            data["obstacles"] = [beside(o, "bathymetry") for o in data["obstacles"]]
        scenario = cls.from_dict(data, source=str(path))
        if builtin is not None:
            _BUILTINS.clear()  # only the last one: a sweep or notebook loads one built-in again and again
            _BUILTINS[key] = scenario
        return scenario

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<scenario>") -> Scenario:
        """A scenario from its data (as a TOML file's); raises ScenarioError on bad input. The data is held
        to :mod:`shoal.spec.limits` first, then to the tables' types, then to the checks of :meth:`check`."""
        if not isinstance(data, dict):
            raise ScenarioError(source, None, type(data).__name__, "a scenario is a table of keys")
        check_data(data, source)
        data = defaults.fill_before(data)
        try:
            scenario = cls.model_validate(data)
            derived = scenario._derived_values()
            if derived:
                data = copy.deepcopy(data)
                for key, value in derived.items():
                    _set_creating(data, key, value)
                data["provenance"] = {**data.get("provenance", {}), **{k: defaults.DEFAULT for k in derived}}
                scenario = cls.model_validate(data)
        except ValidationError as e:
            raise validation_error(source, e) from None
        scenario.check(source)
        return scenario

    def _derived_values(self) -> dict[str, Any]:
        """The values this scenario leaves out that Shoal derives from the rest (shoal.spec.defaults), by
        dotted key; a duration it cannot derive is left out (:meth:`check` says why)."""
        out: dict[str, Any] = {}
        d = defaults.lattice_spacing(self.controller.terms)
        agents = self.agents
        if agents.grid is not None:
            if agents.grid.spacing is None:
                out["agents.grid.spacing"] = d
            if agents.grid.columns is None:
                out["agents.grid.columns"] = math.isqrt(agents.grid.count - 1) + 1
        if self.target.safe_radius is None:
            out["target.safe_radius"] = defaults.safe_radius(agents.count, d)
            if self.target.settle_radius is None:
                out["target.settle_radius"] = defaults.settle_radius(agents.count, d)
        if self.integrator.duration is None:
            try:
                grid = None if agents.grid is None else agents.grid.model_copy(update={
                    "spacing": out.get("agents.grid.spacing", agents.grid.spacing),
                    "columns": out.get("agents.grid.columns", agents.grid.columns)})
                q = agents.model_copy(update={"grid": grid}).initial_positions(self.dim, self.seed)
                target = np.asarray(self.target.position, dtype=float)
                goals = (target if agents.goals is None else 2.0 * target - q if agents.goals == "opposite"
                         else np.asarray(agents.goals, dtype=float))
                farthest = float(np.max(np.linalg.norm(goals - q, axis=-1)))
                top = self.vehicle_limits[1] if self.integrator.v_max is None else self.integrator.v_max
            except (ValueError, ParameterError):  # bad positions or vehicle: check() names them
                return out
            if self.formation is not None:
                out["integrator.duration"] = self.formation_time(q)
                return out
            cruise = defaults.cruise(self.controller.terms, top)
            if cruise is not None and math.isfinite(farthest):
                out["integrator.duration"] = defaults.duration(farthest, *cruise)
        return out

    def formation_route(self, q: np.ndarray | None = None) -> tuple[float, float]:
        """(length in m, cruising speed in m/s) of this scenario's formation's route, estimated
        (shoal.spec.formation_route), from the swarm's start ``q`` (m; none: its initial positions)."""
        assert self.formation is not None
        if q is None:
            q = self.agents.initial_positions(self.dim, self.seed)
        return formation_route.route_length(self.formation, np.mean(q, axis=0), self.target.position, len(q),
                                            self.vehicle_capability)

    def formation_time(self, q: np.ndarray | None = None) -> float:
        """The duration (s) Shoal derives for this scenario's formation (shoal.spec.defaults)."""
        return defaults.formation_duration(*self.formation_route(q))

    def with_changes(self, **changes: Any) -> Scenario:
        """A copy with dotted keys replaced, e.g. ``with_changes(**{"obstacles[0].radius": 10.0})``;
        ``[*]`` stands for every element of a list (``obstacles[*].radius``). Raises
        :class:`shoal.errors.UnknownKey` (a ScenarioError and a KeyError) for a key the scenario does not
        have, naming the closest one, and ScenarioError for a value it cannot take."""
        data = self.to_dict()
        source = f"{self.name} (changed)"
        for key, value in changes.items():
            for k in scenario_keys(data, key, source, value, f"scenario '{self.name}'"):
                set_key(data, k, value)
                if data.get("provenance", {}).get(k) == defaults.DEFAULT:  # a value given is no longer derived
                    del data["provenance"][k]
        # A change that replaces a table (agents.grid by agents.positions, the terms) takes the
        # provenance of the keys it removed with it.
        data["provenance"] = {k: v for k, v in data.get("provenance", {}).items() if _has_key_in(data, k)}
        return Scenario.from_dict(data, source=source)

    # ---- checks -------------------------------------------------------------------------------------
    def check(self, source: str = "<scenario>") -> None:
        """Checks what types cannot: dimensions, ranges (through the engine) and the initial state."""
        d = self.dim
        if self.formation is not None:
            self._check_formation(source)
        for key, point in [("target.position", self.target.position)] + [
            (f"obstacles[{k}].centre", o.centre) for k, o in enumerate(self.obstacles) if o.type == "disc"
        ]:
            if len(point) != d:
                raise ScenarioError(source, key, point, f"must have {d} coordinates (dim = {d})")
        for key, layout, point in (("agents.grid.origin", self.agents.grid, "origin"),
                                   ("agents.ring.centre", self.agents.ring, "centre")):
            if layout is not None and len(getattr(layout, point)) != d:
                raise ScenarioError(source, key, getattr(layout, point), f"must have {d} coordinates")
        for name in ("positions", "velocities", "goals"):
            rows = getattr(self.agents, name)
            for i, row in enumerate(rows if isinstance(rows, list) else []):
                if len(row) != d:
                    raise ScenarioError(source, f"agents.{name}[{i}]", row, f"must have {d} coordinates")
        n = self.agents.count
        check_count(source, "agents.positions" if self.agents.positions is not None else "agents", n, MAX_AGENTS, "AUVs")
        check_count(source, "obstacles", len(self.obstacles), MAX_OBSTACLES, "obstacles")
        self._check_provenance(source)
        for name in ("velocities", "goals"):
            rows = getattr(self.agents, name)
            if isinstance(rows, list) and len(rows) != n:
                raise ScenarioError(source, f"agents.{name}", f"{len(rows)} rows", f"must have one row per agent ({n})")
        if self.seed < 0 and (self.agents.position_jitter > 0 or self.agents.velocity_jitter > 0):
            raise ScenarioError(source, "seed", self.seed, "must be ≥ 0 when agents.position_jitter or agents.velocity_jitter is set")
        if self.geo_origin is not None and not (len(self.geo_origin) == 2 and -180.0 <= self.geo_origin[0] <= 360.0
                                                and -90.0 < self.geo_origin[1] < 90.0):
            raise ScenarioError(source, "geo_origin", self.geo_origin,
                                "must be [longitude in [-180, 360], latitude in (-90, 90)] (°)")
        for key, table, read in [("current", self.current, lambda: self.current_grid)] + [
                (f"obstacles[{k}]", o, lambda k=k: self.bathymetry_grid(k))
                for k, o in enumerate(self.obstacles) if o.type == "bathymetry"]:
            if table is None or getattr(table, "file", None) is None:
                continue
            try:
                read()
            except MissingExtra:
                raise
            except DataError as e:
                value = e.value if e.field != "file" else table.file
                where = e.field if e.field == "geo_origin" else f"{key}.{e.field}"
                raise ScenarioError(source, where, value, f"{e.reason} (in {table.file})") from None
            except Exception as e:  # noqa: BLE001 - whatever a foreign file makes its reader raise is bad input
                raise ScenarioError(source, f"{key}.file", table.file, f"cannot be read: {e}") from None
        q, p = self.initial_state()
        if not (np.isfinite(q).all() and np.isfinite(p).all()):
            raise ScenarioError(source, "agents", None, "the initial positions or velocities overflow (they must be finite)")
        try:
            self.compiled.check_state(q, p)
        except ParameterError as e:
            _, key, value, reason = e.args
            raise self._engine_error(source, engine_key(key), q, p, value, reason) from None
        if self.integrator.duration is None:
            raise ScenarioError(source, "integrator.duration", None, "missing: Shoal derives it from the law's top speed "
                                "(an attraction's far-field force over the damping, ORCA's preferred speed, or the "
                                "vehicle's v_max), and this law and vehicle have none; give it (s)")
        self._check_starts(source, q)
        self._check_places(source, q)
        self._check_room(source)
        steps = check_steps(source, self.integrator.duration, self.integrator.dt)  # after the engine's, which need dt > 0
        if n * steps > MAX_AGENT_STEPS:
            raise ScenarioError(source, "integrator.duration", self.integrator.duration,
                                f"{n:,} AUVs × {steps:,} steps is more work than one run may ask ({MAX_AGENT_STEPS:.0e} "
                                "AUV-steps): a shorter duration or a larger dt")
        self._check_derived(source, steps)
        self._check_stability(source)
        if self.environment is not None:
            self.environment.check(self, source)
            try:
                check_environment(self.environment.engine_json(self))
            except ParameterError as e:
                _, key, value, reason = e.args
                raise ScenarioError(source, key, get_key(self.to_dict(), key) if _has_key(self, key) else value,
                                    reason) from None

    @property
    def environment_spec(self) -> Environment:
        """The scenario's ``[environment]`` table, or its defaults when it has none."""
        return self.environment or Environment()

    def _engine_error(self, source: str, key: str, q: np.ndarray, p: np.ndarray, engine_value: str,
                      reason: str) -> ScenarioError:
        """The engine's range error as the scenario's: the file's key and value. An initial position or
        velocity the file does not list (a grid, a ring, a jitter) is blamed on what made it, with the
        AUV and where it starts."""
        corner = re.match(r"^obstacles\[(\d+)\]\.(min|max)\b", key)
        if corner and getattr(self.obstacles[int(corner.group(1))], "centre", None) is not None \
                and self.obstacles[int(corner.group(1))].type == "box":  # a box written by centre and size
            key = f"obstacles[{corner.group(1)}].{'centre' if corner.group(2) == 'min' else 'size'}"
        agents = self.agents
        for name, state, jitter in (("positions", q, agents.position_jitter), ("velocities", p, agents.velocity_jitter)):
            if key.startswith(f"agents.{name}[") and (getattr(agents, name) is None or jitter > 0):
                i = int(key[len(f"agents.{name}["):].split("]")[0])
                maker = (f"agents.{name[:-3]}y_jitter" if name == "velocities" else "agents.position_jitter") if jitter > 0 \
                    else ("agents.grid" if agents.grid is not None else "agents.ring" if agents.ring is not None else f"agents.{name}")
                maker_value = get_key(self.to_dict(), maker) if _has_key(self, maker) else None
                where = "starts at" if name == "positions" else "starts with velocity"
                return ScenarioError(source, maker, maker_value,
                                     f"AUV {i} {where} {[round(float(x), 6) for x in state[i]]}: {reason}")
        try:
            value = get_key(self.to_dict(), key)
        except KeyError:
            value = engine_value
        for prefix, table in [("current.", self.current)] + [(f"obstacles[{k}].", o) for k, o in enumerate(self.obstacles)]:
            if key.startswith(prefix) and getattr(table, "file", None) is not None:  # the engine's data, read from a file
                reason = f"{reason} (from {table.file})"
        return ScenarioError(source, key, value, reason)

    def _check_formation(self, source: str) -> None:
        """A formation flies its own waypoints by its own law: refused beside escape and ORCA, named by the
        key that asks for them (with ``[guidance]`` its legs are planned round obstacles)."""
        why = "[formation] flies its own waypoints by its own law: give one or the other"
        if self.controller.escape is not None:
            raise ScenarioError(source, "controller.escape", "[controller.escape]",
                                f"{why} ([formation] or [controller.escape])")
        f, separation = self.formation, float(self.resolved_safety["separation"])
        spacings = [("formation.spacing", f.spacing), ("formation.layer_spacing", f.layer_spacing)] + [
            (f"formation.schedule[{k}].spacing", r.spacing) for k, r in enumerate(f.schedule)]
        if f.slots is not None and 1 < len(f.slots) and len({len(o) for o in f.slots}) == 1:
            o = np.array(f.slots)  # the closest pair, row by row (at most 2,000 slots: no n² array)
            gap, i, j = min((float(d.min()), int(d.argmin()), k) for k in range(1, len(o))
                            for d in [np.linalg.norm(o[:k] - o[k], axis=-1)])
            spacings.append((f"formation.slots[{j}]", gap))
        for key, spacing in spacings:
            if spacing is not None and spacing < separation:
                value = f.slots[j] if key.startswith("formation.slots") else spacing
                where = f" ({spacing:g} m from slots[{i}])" if key.startswith("formation.slots") else ""
                raise ScenarioError(source, key, value, f"puts neighbouring slots closer{where} than the required "
                                    f"separation {separation:g} m (twice the hull radius, or [safety] separation): "
                                    "the AUVs could not keep their slots without colliding")
        for k, term in enumerate(self.controller.terms):
            if term.type in ("orca", "vasarhelyi"):
                law = "ORCA" if term.type == "orca" else "Vásárhelyi's law"
                raise ScenarioError(source, f"controller.terms[{k}].type", term.type,
                                    "[formation] keeps the law's obstacle terms beside its own and does not take "
                                    f"{law}: give the paper's terms, or no [formation]")

    def _check_derived(self, source: str, steps: int) -> None:
        """Sizes that follow from several values, each within its own range: the frames recorded, the
        acoustic messages held in flight, and the safety filter's default lookahead."""
        every = self.integrator.record_every
        if steps // every + 1 > MAX_FRAMES:
            raise ScenarioError(source, "integrator.record_every", every,
                                f"{steps:,} steps recorded every {every} are {steps // every + 1:,} frames, more than one run "
                                f"may record ({MAX_FRAMES:,}): record every {-(-steps // (MAX_FRAMES - 1))} steps or more")
        if self.acoustic is not None:
            latency = round(self.acoustic.latency / self.integrator.dt)
            held = min(latency, steps) * self.n_agents
            if held > MAX_IN_FLIGHT:
                raise ScenarioError(source, "acoustic.latency", self.acoustic.latency,
                                    f"holds {min(latency, steps):,} steps of messages from {self.n_agents:,} AUVs in flight "
                                    f"({held:,} AUV-steps, at most {MAX_IN_FLIGHT:,}): a shorter latency, or fewer AUVs")
        resolved = self.resolved_safety.get("filter")
        if resolved is not None and self.safety.filter.lookahead is None and not resolved["lookahead"] <= MAX_MAGNITUDE:
            raise ScenarioError(source, "safety.filter.braking", resolved["braking"],
                                f"makes the default lookahead v²/braking = {resolved['lookahead']:.3g} m, beyond the largest "
                                f"magnitude Shoal takes ({MAX_MAGNITUDE:g}): a larger braking, or a lookahead")

    def _start_maker(self, i: int) -> tuple[str, Any]:
        """The key (and its value) that made AUV i's initial position: its row of the list, the grid or
        the ring, or the jitter when there is one."""
        agents = self.agents
        if agents.position_jitter > 0:
            return "agents.position_jitter", agents.position_jitter
        if agents.positions is not None:
            return f"agents.positions[{i}]", agents.positions[i]
        key = "agents.grid" if agents.grid is not None else "agents.ring"
        return key, get_key(self.to_dict(), key)

    def _check_starts(self, source: str, q: np.ndarray) -> None:
        """No two AUVs start closer than the required separation (``safety.separation``, by default twice the
        hull radius: the run would begin in a collision) or at one point (closer than
        :data:`shoal.spec.starts.COINCIDENT`, whatever the separation), and no cell of the engine's neighbour searches
        holds more AUVs than it takes (:data:`shoal.spec.limits.MAX_CELL_AGENTS`)."""
        separation = self.resolved_safety["separation"]
        given = self.safety is not None and self.safety.separation is not None
        limit = separation * (1.0 - 1e-9) if separation > 0 else COINCIDENT  # touching (rounded) is no overlap
        pair = closest_pair_within(q, limit)
        if pair is not None:
            i, j, d = pair
            at = f"(at {[round(float(x), 6) for x in q[i]]} and {[round(float(x), 6) for x in q[j]]})"
            which = "safety.separation" if given else "twice vehicle.hull_radius; safety.separation sets another"
            why = (f"closer than the required separation {separation:g} m ({which}): the run would begin in a collision"
                   if d >= min(COINCIDENT, 0.5 * separation) else "two AUVs cannot start at one point")
            key, value = self._start_maker(j)
            raise ScenarioError(source, key, value, f"AUVs {i} and {j} start {d:.6g} m apart {at}: {why}")
        ranges = [("the interaction range", self.compiled.interaction_range or DEFAULT_PROXIMITY_RANGE)]
        if self.acoustic is not None:
            ranges.append(("acoustic.range", self.acoustic.range))
        for what, r in ranges:
            side = r + SEARCH_SKIN * r  # the engine's search: cells of side r plus its skin
            crowd = crowded_cell(q, side, MAX_CELL_AGENTS)
            if crowd is not None:
                first, count, at = crowd
                key, value = self._start_maker(first)
                raise ScenarioError(source, key, value, f"{count:,} AUVs start in one cell of the neighbour search (a cube of "
                                    f"side {side:.4g} m, 1.2 × {what}, around {[round(float(x), 6) for x in at]}; AUV {first} "
                                    f"the first): at most {MAX_CELL_AGENTS} are taken, or each step's work would grow as "
                                    "the square of their number; spread them out")

    def _check_places(self, source: str, q: np.ndarray) -> None:
        """Refuses what cannot be flown before it flies (docs/planning.md, "Refused before flying"): a start
        within the required clearance of an obstacle (the run would begin in a collision; a start meant to
        be docked takes a smaller ``safety.clearance``), and a target or an AUV's own goal inside an
        obstacle that does not move or within the required clearance of it (no AUV could arrive there
        safely; the target only where the AUVs have no goals of their own). Moving obstacles are left out
        of the second: they pass."""
        if not self.obstacles:
            return
        clearance = float(self.resolved_safety["clearance"])
        world = self.compiled
        delta, which = world.nearest_obstacle(q, 0.0)
        close = np.flatnonzero(delta < clearance)
        inside = close[delta[close] <= 0.0] if self.agents.docked else close
        if inside.size:
            i, k = int(inside[0]), int(which[inside[0]])
            key, value = self._start_maker(i)
            where = "inside" if delta[i] <= 0.0 else f"{float(delta[i]):.3g} m from the surface of"
            raise ScenarioError(source, key, value, f"AUV {i} starts at {[round(float(x), 6) for x in q[i]]}, "
                                f"{where} obstacle {k} ({self.obstacles[k].type}), within the required clearance "
                                f"{clearance:g} m: the run would begin in a collision"
                                + ("" if delta[i] <= 0.0 else " (a start meant to be docked against it: agents.docked = true)"))
        if close.size:
            i, k = int(close[0]), int(which[close[0]])
            warnings.warn(f"{source}: {close.size} AUVs start docked, within the required clearance {clearance:g} m of an "
                          f"obstacle (agents.docked = true; AUV {i}, {float(delta[i]):.3g} m from obstacle {k}): their "
                          "contact at the start is no collision", DockedWarning, stacklevel=2)
        fixed = np.array([getattr(o, "velocity", None) is None and getattr(o, "waypoints", None) is None
                          for o in self.obstacles])
        goals = self.goals()
        places = [("target.position", np.asarray(self.target.position, dtype=float))]
        if goals is not None:  # the target is then no AUV's goal
            given = isinstance(self.agents.goals, list)
            places = [(f"agents.goals[{i}]" if given else "agents.goals", g) for i, g in enumerate(goals)]
        points = np.array([p for _, p in places])
        delta, _ = world.closest(points, 0.0)
        delta = np.where(fixed[None, :], delta, np.inf)
        for (key, point), row in zip(places, delta):
            k = int(np.argmin(row))
            if row[k] < clearance:
                where = "inside" if row[k] <= 0.0 else f"{float(row[k]):.3g} m from the surface of"
                value = point.tolist() if key != "agents.goals" else self.agents.goals
                raise ScenarioError(source, key, value, f"lies {where} obstacle {k} ({self.obstacles[k].type}), within the "
                                    f"required clearance {clearance:g} m: no AUV can arrive there safely")

    def _check_room(self, source: str) -> None:
        """Refuses a safe area too small to hold the AUVs bound for it (docs/planning.md, "Refused before
        flying"): k AUVs kept at least s apart have their centres in a disc (ball) of radius R only if the
        k discs of diameter s round them fit in one of radius R + s/2, by area (volume), so k ≤ ((R +
        s/2)/(s/2))^D; a bound no packing beats. For a shared target s is the formation's spacing d, at
        which its lattice holds the swarm; for goals of their own the required separation, counted per
        goal point (the formation yields to the goals there)."""
        n, radius = self.n_agents, self.target.safe_radius
        goals = self.goals()
        d = next((t.d for t in self.controller.terms if t.type == "formation"), None)
        if goals is None and d is not None:
            spacing, what, counts = d, f"the formation's spacing d = {d:g} m", [n]
        else:
            spacing = float(self.resolved_safety["separation"])
            what = f"the required separation {spacing:g} m"
            points = np.asarray([self.target.position]) if goals is None else goals
            counts = np.unique(np.round(points, 9), axis=0, return_counts=True)[1].tolist()
        most = max(counts)
        if spacing <= 0.0 or most < 2:
            return
        holds = ((radius + spacing / 2.0) / (spacing / 2.0)) ** self.dim
        if most <= holds * (1.0 + 1e-9):
            self._check_free_room(source, most, spacing, what, goals)
            return
        least = spacing / 2.0 * (most ** (1.0 / self.dim) - 1.0)
        whose = "the swarm" if goals is None else f"the {most} AUVs that share one goal"
        raise ScenarioError(source, "target.safe_radius", radius,
                            f"is too small for {whose}: {most} AUVs kept {what} apart cannot all be within {radius:g} m "
                            f"of their goal (at most {int(holds * (1.0 + 1e-9))} fit, by {'area' if self.dim == 2 else 'volume'}); "
                            f"at least {least:.3g} m, or fewer AUVs")

    def _check_free_room(self, source: str, most: int, spacing: float, what: str, goals: np.ndarray | None) -> None:
        """The bound of :meth:`_check_room` with the fixed obstacles taken out of the safe area: the discs
        (balls) of diameter s round the k AUVs' centres, each within R of the goal and at least the required
        clearance c from every obstacle, lie in the disc of radius R + s/2 where the signed distance to the
        obstacles is at least c − s/2, so k·V(s/2) ≤ the measure of that set. It is counted on a grid of
        cells of side h (s/4 or (R + s/2)/20, the smaller; at most 2·10⁵ cells), each cell that meets the
        set counted whole (its centre within the cell's half-diagonal of it): never short of the set, so
        never a refusal of a safe area that holds them."""
        fixed = [k for k, o in enumerate(self.obstacles)
                 if getattr(o, "velocity", None) is None and getattr(o, "waypoints", None) is None]
        if not fixed:
            return
        radius, dim, clearance = self.target.safe_radius, self.dim, float(self.resolved_safety["clearance"])
        if goals is None:
            centre = np.asarray(self.target.position, dtype=float)
        else:
            points, counts = np.unique(np.round(goals, 9), axis=0, return_counts=True)
            centre = points[int(np.argmax(counts))]
        outer = radius + spacing / 2.0
        h = max(min(spacing / 4.0, outer / 20.0), 2.0 * outer / (2e5 ** (1.0 / dim)))
        axis = np.arange(-outer + h / 2.0, outer + h / 2.0, h)
        cells = np.stack(np.meshgrid(*[axis] * dim, indexing="ij"), axis=-1).reshape(-1, dim)
        cells = cells[np.linalg.norm(cells, axis=1) <= outer + h * math.sqrt(dim) / 2.0] + centre
        if len(fixed) == len(self.obstacles):
            depth = self.compiled.nearest_obstacle(np.ascontiguousarray(cells), 0.0)[0]
        else:  # the moving ones left out: every obstacle's distances, in parts of at most 10^6 values
            rows = max(1, 1_000_000 // (len(self.obstacles) * (dim + 1)))
            depth = np.concatenate([np.min(self.compiled.closest(part, 0.0)[0][:, fixed], axis=1)
                                    for part in np.array_split(cells, -(-len(cells) // rows))])
        free = np.count_nonzero(depth >= clearance - spacing / 2.0 - h * math.sqrt(dim) / 2.0) * h**dim
        ball = math.pi * (spacing / 2.0) ** 2 if dim == 2 else 4.0 / 3.0 * math.pi * (spacing / 2.0) ** 3
        if most * ball <= free * (1.0 + 1e-9):
            return
        whose = "the swarm" if goals is None else f"the {most} AUVs that share one goal"
        raise ScenarioError(source, "target.safe_radius", radius,
                            f"is too small for {whose} beside the obstacles in it: {most} AUVs kept {what} apart and the "
                            f"required clearance {clearance:g} m from the obstacles cannot all be within {radius:g} m of "
                            f"{[round(float(x), 6) for x in centre]} (room for at most {int(free / ball)}, by "
                            f"{'area' if dim == 2 else 'volume'}); a larger safe area, a goal farther from the obstacles, "
                            "or fewer AUVs")

    def _check_provenance(self, source: str) -> None:
        """Every key given a provenance exists in the scenario."""
        data = self.to_dict()
        for key in self.provenance:
            if not _has_key_in(data, key):
                raise ScenarioError(source, f"provenance.{key}" if "." not in key else f'provenance."{key}"', None,
                                    "names a key the scenario does not have (correct it or remove it from [provenance])", did_you_mean(key, dotted_keys(data))) from None

    def _check_stability(self, source: str) -> None:
        """The semi-implicit Euler step of the double integrator under the law's absolute damping c
        (1/s: the damping and γ-agent terms' c2γ) and the stiffness k of the target's well (1/s²: the
        γ-agent's c1γ, the exponential attraction's λα_gβm/L_g², docs/model.md) is stable iff c·dt < 2
        and k·dt² + 2c·dt < 4 (Jury's test of its 2 × 2 step matrix); a dt beyond refuses the scenario,
        naming the gain that sets the bound. The formation's term is nonlinear and bounded, so a dt
        beyond the same test on a pair's relative motion, at the stiffest distance within its range,
        makes pairs overshoot their spacing and fly apart or oscillate rather than diverge: warned
        (:class:`StepWarning`), not refused. (The obstacles' terms have no bound that does not depend on
        the state; the engine's numeric guard stops a run they make diverge.)"""
        dt = self.integrator.dt
        terms = self.controller.terms
        damping = [(f"controller.terms[{k}].c2_gamma", t.c2_gamma) for k, t in enumerate(terms) if t.type in ("damping", "gamma_agent")]
        wells = [(f"controller.terms[{k}].c1_gamma", t.c1_gamma) for k, t in enumerate(terms) if t.type == "gamma_agent"]
        for k, t in enumerate(terms):
            if t.type == "exponential_attraction":
                # Divided twice: a tiny L_g (1e-300) squares to 0.0, and the stiffness is then infinite.
                stiffness = t.lambda_ * t.alpha_g * t.beta * t.m / t.l_g / t.l_g
                if not math.isfinite(stiffness):
                    raise ScenarioError(source, f"controller.terms[{k}].l_g", t.l_g, "gives the target's well an "
                                        "infinite stiffness λ·α_g·β·m/L_g²: a larger L_g (m) or smaller gains")
                wells.append((f"controller.terms[{k}].lambda", stiffness))
        c = sum(g for _, g in damping)
        stiffness = sum(g for _, g in wells)
        if c * dt < 2.0 and stiffness * dt**2 + 2.0 * c * dt < 4.0:
            self._check_lattice_step(source, c)
            return
        if c * dt >= 2.0:
            key, gain = max(damping, key=lambda kg: kg[1])
            what = f"damping c2γ·dt = {c * dt:.3g}, at most 2"
        else:
            key, gain = max(wells, key=lambda kg: kg[1])
            what = f"the target well's stiffness k·dt² + 2c·dt = {stiffness * dt**2 + 2 * c * dt:.3g}, at most 4"
        value = get_key(self.to_dict(), key)
        raise ScenarioError(source, key, value, f"with integrator.dt = {dt:g} s the step is unstable ({what}): the state "
                            f"would grow without bound; a dt below {_stable_dt(c, stiffness):.3g} s, or a smaller gain")

    def _check_lattice_step(self, source: str, c: float) -> None:
        """Warns when a pair's relative motion fails the step's stability test somewhere within the
        formation's range: each AUV has its absolute damping ``c`` (1/s) and feels the pair's local
        stiffness (the slope of ``Formation.pair_gains``' pull) and consensus damping, so their relative
        motion feels each twice."""
        if self.vehicle is not None and not isinstance(self.vehicle, DoubleIntegrator):
            return  # its autopilot, not the step, follows the law's acceleration
        dt = self.integrator.dt
        formations = [(k, t) for k, t in enumerate(self.controller.terms) if t.type == "formation"]
        if not formations:
            return
        x = np.linspace(0.0, max(t.r for _, t in formations), 2049)[1:]
        stiffness, damping = np.zeros_like(x), np.full_like(x, c)
        for _, t in formations:
            pull, consensus = t.pair_gains(x)
            stiffness += 2.0 * np.maximum(np.gradient(pull, x), 0.0)
            damping += 2.0 * consensus
        worst = int(np.argmax(stiffness * dt**2 + 2.0 * damping * dt))
        if damping[worst] * dt < 2.0 and stiffness[worst] * dt**2 + 2.0 * damping[worst] * dt < 4.0:
            return
        limit = min(_stable_dt(float(g), float(s)) for s, g in zip(stiffness, damping))
        warnings.warn(f"{source}: integrator.dt = {dt:g} s is too coarse for the formation (controller.terms"
                      f"[{formations[0][0]}]): two AUVs {x[worst]:.3g} m apart overshoot their spacing, and may fly "
                      f"apart or collide (their relative motion's k·dt² + 2c·dt = "
                      f"{stiffness[worst] * dt**2 + 2.0 * damping[worst] * dt:.3g} there, at most 4); a dt below "
                      f"{limit:.3g} s", StepWarning, stacklevel=2)

    # ---- what the engine consumes ---------------------------------------------------------------------
    def initial_state(self) -> tuple[np.ndarray, np.ndarray]:
        """(q, p), each (N, D): positions in m and velocities in m/s."""
        q = self.agents.initial_positions(self.dim, self.seed)
        p = self.agents.initial_velocities(len(q), self.dim, self.seed)
        return np.ascontiguousarray(q), np.ascontiguousarray(p)

    def goals(self) -> np.ndarray | None:
        """(N, D) each AUV's own goal in m, or None when every AUV's goal is the target."""
        goals = self.agents.goals
        if goals is None:
            return None
        if goals == "opposite":
            centre = np.asarray(self.target.position, dtype=float)
            return 2.0 * centre - self.agents.initial_positions(self.dim, self.seed)
        return np.array(goals, dtype=float)

    @cached_property
    def resolved_safety(self) -> dict[str, Any]:
        """``[safety]`` in the engine's form (see :meth:`Safety.resolved`): the required separation and
        clearance (m) and the filter's values, the defaults worked out from the vehicle and, for the
        braking and lookahead, from the fastest AUV's speed at the start."""
        safety = self.safety or Safety()
        start_speed = 0.0
        if safety.filter is not None and (safety.filter.lookahead is None or safety.filter.braking is None):
            start_speed = float(np.max(np.linalg.norm(self.initial_state()[1], axis=-1), initial=0.0))
        lattice = next((t.d for t in self.controller.terms if t.type == "formation"), None)
        return safety.resolved(self.vehicle.hull_radius, self.vehicle_capability, start_speed, lattice)

    @cached_property
    def current_grid(self) -> dict[str, Any] | None:
        """A gridded current's samples in the engine's form (see :meth:`GriddedCurrent.grid`), read from
        its file once; None for any other current. Raises OSError, KeyError or ValueError on a bad file."""
        if self.current is None or self.current.type != "gridded":
            return None
        return self.current.grid(self.dim, self.geo_origin)

    @cached_property
    def _seabeds(self) -> dict[int, dict[str, Any]]:
        return {}

    def bathymetry_grid(self, k: int) -> dict[str, Any]:
        """Bathymetry obstacle k's seabed in the engine's form (see :meth:`Bathymetry.grid`), read from its
        file once. Raises OSError, KeyError or ValueError on a bad file."""
        if k not in self._seabeds:
            self._seabeds[k] = self.obstacles[k].grid(self.geo_origin)
        return self._seabeds[k]

    @cached_property
    def compiled(self) -> World:
        """The engine's compiled world of this scenario (made once): it runs it and answers geometric
        queries about it (obstacle poses, distances, the current). Raises ParameterError on a bad value.
        It pickles and copies as this scenario, compiled again where it is loaded."""
        world = World(self.world_json())
        _WORLD_SOURCES[world] = weakref.ref(self)
        return world

    # ---- pickling and copying -----------------------------------------------------------------------
    def __reduce__(self) -> tuple[Any, ...]:
        """A scenario pickles as its data (what :meth:`to_dict` gives, the TOML it writes) and is validated
        and compiled again when loaded (its data files, a gridded current's or a bathymetry's, read again
        there), so it travels to other processes (a Dask worker, a vector environment's subprocess)."""
        return (_scenario_from_data, (self.to_dict(), self.name))

    def __deepcopy__(self, memo: dict[int, Any]) -> Scenario:
        return _scenario_from_data(copy.deepcopy(self.to_dict(), memo), self.name)

    def _vehicle(self) -> dict[str, Any]:
        """The vehicle table in the engine's form."""
        return self.vehicle.model_dump(exclude_none=True, exclude={"hull_radius"})

    @cached_property
    def vehicle_capability(self) -> dict[str, Any]:
        """What the vehicle can do as the engine compiles it (see :func:`shoal._core.vehicle_capability`):
        its braking, limits, lag and, for a vehicle that swims along its heading, its turn limits. Raises
        ParameterError on a bad vehicle."""
        return vehicle_capability(json.dumps(self._vehicle()), self.dim, self.integrator.v_max)

    @property
    def vehicle_limits(self) -> tuple[float | None, float | None]:
        """The vehicle's (braking in m/s², top speed in m/s), each None if it has none (a REMUS 100's are
        its guidance's a_ref and its top speed at n_max)."""
        c = self.vehicle_capability
        return c["braking"], c["v_max"]

    def world(self) -> dict[str, Any]:
        """The world description the engine consumes (a new dict at each call)."""
        world = {
            "dim": self.dim,
            "dt": self.integrator.dt,
            "v_max": self.integrator.v_max,
            "vehicle": self._vehicle(),
            "target": self.target.model_dump(exclude_defaults=True),
            "obstacles": [self.bathymetry_grid(k) if o.type == "bathymetry" else shape_data(o)
                          for k, o in enumerate(self.obstacles)],
            "terms": [self._resolved_term(t) for t in self.controller.terms],
        }
        if self.controller.escape is not None:
            world["escape"] = self.controller.escape.model_dump()
        if self.current is not None:
            if self.current.type == "gridded":
                world["current"] = self.current_grid
            else:
                world["current"] = self.current.model_dump()
        if self.acoustic is not None:
            world["acoustic"] = {**self.acoustic.model_dump(), "seed": self.seed}
        if self.navigation is not None:
            world["navigation"] = {**self.navigation.model_dump(), "seed": self.seed}
        goals = self.goals()
        if goals is not None:
            world["goals"] = goals.tolist()
            world["assign_goals"] = self.agents.assign_goals
        world["safety"] = dict(self.resolved_safety)
        if self.guidance is not None:
            # A vehicle that swims along its heading needs room to turn beside every planned way.
            heading = self.vehicle_capability["heading"]
            room = heading["radius"] if heading is not None else 0.0
            world["guidance"] = self.guidance.resolved(world["safety"]["clearance"] + room)
        if self.formation is not None:
            world["formation"] = self.formation.resolved()
        world |= copy.deepcopy(self.engine_tables)
        return world

    def _resolved_term(self, term: Any) -> dict[str, Any]:
        """A term in the engine's form: ORCA's radius, top speed and time constant default to the
        vehicle's hull radius and top speed (see :attr:`vehicle_limits`; for a vehicle without one, twice
        the preferred speed, as in RVO2's examples) and the integrator's dt; Vásárhelyi's v_max to the vehicle's top
        speed (7 m/s, SwarmLab's, for a vehicle without one) and v_flock to 6/7 of it (SwarmLab's 6 of 7 m/s)."""
        data = term.model_dump(by_alias=True)
        if data["type"] == "orca":
            top = self.vehicle_limits[1]
            defaults = {"radius": self.vehicle.hull_radius, "time_step": self.integrator.dt,
                        "max_speed": 2.0 * data["preferred_speed"] if top is None else top}
            data |= {k: v for k, v in defaults.items() if data.get(k) is None}
        elif data["type"] == "vasarhelyi":
            top = self.vehicle_limits[1]
            if data.get("v_max") is None:
                data["v_max"] = 7.0 if top is None else top
            if data.get("v_flock") is None:
                data["v_flock"] = 6.0 / 7.0 * data["v_max"]
        return data

    def world_json(self) -> str:
        return json.dumps(self.world(), allow_nan=False)

    @property
    def n_agents(self) -> int:
        return self.agents.count

    # ---- TOML out -------------------------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        data = self.model_dump(by_alias=True, exclude_none=True)
        # An obstacle reads best as its type, its shape, then its motion.
        data["obstacles"] = [
            {"type": o["type"], **{k: v for k, v in o.items() if k not in ("velocity", "waypoints")},
             **{k: o[k] for k in ("velocity", "waypoints") if k in o}}
            for o in data.get("obstacles", [])
        ]
        return {**data, **data.pop("engine_tables", {})}

    def to_toml(self) -> str:
        """The scenario as TOML, every value with a known provenance marked by a trailing comment."""
        data = self.to_dict()
        provenance = data.pop("provenance", {})
        doc = tomlkit.document()
        doc.add(tomlkit.comment(f"Shoal scenario '{self.name}'. SI units: m, s, m/s, m/s²."))
        if provenance:
            doc.add(tomlkit.comment("Trailing comments give each value's source: the paper, or Shoal's own choice"))
            doc.add(tomlkit.comment("(assumed, tuned or derived); docs/paper.md explains each."))
        if defaults.DEFAULT in provenance.values():
            doc.add(tomlkit.comment("[default]: left out of the file and worked out from the rest of the scenario, again"))
            doc.add(tomlkit.comment("whenever what it depends on changes (python/shoal/spec/defaults.py)."))
        _fill(doc, data, "", provenance)
        if provenance:
            table = tomlkit.table()
            for key, value in provenance.items():
                table.add(key, value)
            doc.add("provenance", table)
        return tomlkit.dumps(doc)

    def assumed_keys(self) -> list[str]:
        return [k for k, v in self.provenance.items() if v != "paper"]


def scenario_keys(data: dict[str, Any], key: str, source: str, value: Any, what: str) -> list[str]:
    """The concrete keys ``key`` stands for in scenario ``data`` (see :func:`shoal.spec.keys.keys_for`),
    including a key the data does not hold yet but a scenario may (a value left to its default, an optional
    table such as ``environment.max_steps``): the tables on its way are added to ``data``, empty, and the key
    set to None, so that the value given replaces it. Raises UnknownKey for a key no scenario has."""
    try:
        return keys_for(data, key, source, value, what)
    except UnknownKey as e:
        if _open(data, key, source):
            return [key]
        raise e from None


def _models(annotation: Any) -> list[type[SpecModel]]:
    """The tables (SpecModel classes) a field's annotation may hold."""
    origin = get_origin(annotation)
    if origin is Annotated:
        return _models(get_args(annotation)[0])
    if origin is Union or origin is types.UnionType:
        return [m for a in get_args(annotation) for m in _models(a)]
    return [annotation] if isinstance(annotation, type) and issubclass(annotation, SpecModel) else []


def _element(annotation: Any) -> Any:
    """The annotation of a list field's elements (None if it is not a list)."""
    for a in (get_args(annotation) if get_origin(annotation) in (Union, types.UnionType) else (annotation,)):
        if get_origin(a) is list:
            return get_args(a)[0]
    return None


def _open(data: dict[str, Any], key: str, source: str) -> bool:
    """Adds to ``data`` the tables on the way to ``key`` and the key itself (None) if a scenario's schema
    has it; False if it does not (or ``key`` has a wildcard or an index beyond its list)."""
    try:
        parts = split(key)
    except ValueError:
        return False
    node: Any = data
    annotation: Any = Scenario
    for k, part in enumerate(parts):
        if part == "*":
            return False
        if isinstance(part, int):
            element = _element(annotation)
            if element is None or not isinstance(node, list) or not 0 <= part < len(node):
                return False
            node, annotation = node[part], element
            continue
        models = _models(annotation)
        if not isinstance(node, dict) or not models:
            return False
        model = models[0] if len(models) == 1 else next(
            (m for m in models if m.model_fields["type"].default == node.get("type")), None)
        if model is None:
            if part != "type":
                prefix = key[: key.index(part)].rstrip(".")
                kinds = ", ".join(sorted(m.model_fields["type"].default for m in models))
                raise UnknownKey(source, key, None, f"{prefix} has no type yet: set {prefix}.type first (one of {kinds}), "
                                 "or the whole table")
            node[part] = None
            return True
        field = next(((name, f) for name, f in model.model_fields.items() if part in (name, f.alias)), None)
        if field is None:
            return False
        if k == len(parts) - 1:
            node.setdefault(part, None)
            return True
        if node.get(part) is None:
            node[part] = [] if _element(field[1].annotation) is not None else {}
        node, annotation = node[part], field[1].annotation
    return False


def _scenario_from_data(data: dict[str, Any], name: str) -> Scenario:
    """A pickled or copied scenario, rebuilt (see :meth:`Scenario.__reduce__`)."""
    return Scenario.from_dict(data, source=f"{name} (copied)")


#: Each compiled world's scenario, so that a world pickles as it: a weak reference (the scenario holds its
#: world), or the data of the scenario a loaded world was rebuilt from (which does not hold it).
_WORLD_SOURCES: weakref.WeakKeyDictionary[World, Any] = weakref.WeakKeyDictionary()


def _compiled_world(data: dict[str, Any], name: str) -> World:
    """A pickled or copied world, compiled again from its scenario's data (see :func:`_reduce_world`)."""
    world = _scenario_from_data(data, name).compiled
    _WORLD_SOURCES[world] = (data, name)
    return world


def _reduce_world(world: World) -> tuple[Any, ...]:
    """``shoal._core.World`` pickles and copies as the data of the scenario it was compiled from."""
    source = _WORLD_SOURCES.get(world)
    if isinstance(source, weakref.ref):
        scenario = source()
        source = None if scenario is None else (scenario.to_dict(), scenario.name)
    if source is None:
        raise TypeError("this shoal._core.World was not compiled from a Scenario (Scenario.compiled), or its scenario "
                        "is gone: pickle the Scenario instead")
    return (_compiled_world, source)


copyreg.pickle(World, _reduce_world)


def _fill(container: Any, data: dict[str, Any], prefix: str, provenance: dict[str, str]) -> None:
    for key, value in data.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            table = tomlkit.table()
            if path in provenance:
                table.comment(f"[{provenance[path]}]")
            _fill(table, value, f"{path}.", provenance)
            container.add(key, table)
        elif isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
            array = tomlkit.aot()
            for k, item in enumerate(value):
                table = tomlkit.table()
                _fill(table, item, f"{path}[{k}].", provenance)
                array.append(table)
            container.add(key, array)
        else:
            item = tomlkit.item(value)
            if path in provenance:
                item.comment(f"[{provenance[path]}]")
            container.add(key, item)


def _set_creating(data: dict[str, Any], key: str, value: Any) -> None:
    """Sets dotted key ``key`` (names only, no indexes), creating the tables on its way."""
    *tables, last = key.split(".")
    for table in tables:
        data = data.setdefault(table, {})
    data[last] = value


def _has_key(scenario: Scenario, key: str) -> bool:
    return _has_key_in(scenario.to_dict(), key)


def _has_key_in(data: dict[str, Any], key: str) -> bool:
    try:
        get_key(data, key)
    except KeyError:
        return False
    return True


#: The engine's tables that the scenario layer models under other names.
_RENAMED = {"terms": "controller.terms", "dt": "integrator.dt", "v_max": "integrator.v_max",
            "escape": "controller.escape", "goals": "agents.goals", "assign_goals": "agents.assign_goals"}


@functools.cache
def engine_only_tables() -> frozenset[str]:
    """The top-level tables of the engine's world description (its schema) that the scenario layer does not
    model: a scenario hands them to the engine as written."""
    engine = json.loads(schema())["world"]["properties"]
    return frozenset(engine) - set(Scenario.model_fields) - set(_RENAMED)


def engine_key(key: str) -> str:
    """Maps an engine error key (world description) to the scenario key it came from."""
    for engine, scenario in _RENAMED.items():
        if key == engine or key.startswith(engine + "[") or key.startswith(engine + "."):
            return scenario + key[len(engine) :]
    return key


def builtin_names() -> list[str]:
    """The built-in scenarios' names."""
    return _builtin_names(BUILTIN_DIR)
