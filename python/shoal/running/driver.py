"""The one loop that runs a scenario: it advances the engine's simulation chunk by chunk and hands each
chunk of recorded frames to a sink: in-memory arrays (:func:`simulate`), a streamed run folder
(:class:`shoal.running.folder.ParquetSink`) or a user's own function.

A chunk of frames is a dict of arrays: ``step`` (F,), ``t`` (F,) s, ``q`` (F, N, D) m, ``p`` (F, N, D)
m/s, ``u`` (F, N, D) m/s², and ``obstacles`` (F, M, D) m (every obstacle's anchor) when some obstacle
moves.

The engine's numeric guard stops a run at the first step whose state is not finite (or beyond every
physical scale): :func:`drive` hands over the frames recorded until then and raises
:class:`shoal.errors.RunDiverged`, naming the AUV, the step and the likely cause.
"""

from __future__ import annotations

import json
import math
import warnings
import weakref
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np

from shoal._core import Simulation, World
from shoal.errors import AgainstTheCurrent, CurrentWarning, RunDiverged, ScenarioError, Unreachable
from shoal.progress import task
from shoal.running.metrics import summarize
from shoal.running.run import Run
from shoal.spec.guidance import Guidance
from shoal.spec.limits import MAX_RECORDED_VALUES, MAX_STEPS, check_threads
from shoal.spec.scenario import Scenario

Frames = dict[str, np.ndarray]

#: Frames are handed over in chunks of about this many bytes of state.
CHUNK_BYTES = 128 * 2**20
#: ... and of at most this many steps (more only to reach one recorded frame): the engine runs a chunk
#: without the interpreter, so this bounds how long a Ctrl-C waits (a small swarm's chunk: a second or so).
CHUNK_STEPS = 2**17
#: With a progress bar shown, a run is advanced in at least this many chunks, so the bar moves.
PROGRESS_CHUNKS = 200


def check_reachable(scenario: Scenario) -> None:
    """Raises :class:`shoal.errors.Unreachable` if some start has no way to the target's safe area (or its
    own goal's): with ``[guidance]``, the guidance's: the simulation that will fly the run is made here, its
    plans with it, and :func:`drive` flies that one (the engine plans once); without, among obstacles that
    do not move and with one target for all, a plan that keeps only the required clearance (see
    :func:`unguided_plan`); in a current, see :func:`check_current`."""
    if scenario.guidance is None:
        plan = unguided_plan(scenario)
        if plan is not None and not plan["reachable"].all():
            raise Unreachable(scenario.name, plan, guided=False, starts=scenario.initial_state()[0])
    elif scenario.formation is None:  # a formation's legs are planned, a leg without a way refused, when read
        q, p = scenario.initial_state()
        sim = Simulation(scenario.compiled, q, p)
        plan = sim.guidance()  # the plans of the run: one per goal region with goals of their own
        if not plan["reachable"].all():
            raise Unreachable(scenario.name, plan, starts=q, unflyable=held_back_only(scenario, plan))
        _FRESH[id(scenario)] = (weakref.ref(scenario), sim)
        weakref.finalize(scenario, _FRESH.pop, id(scenario), None)
    check_current(scenario)


#: The simulations :func:`check_reachable` made, not yet flown, for each scenario alive (by id, with a weak
#: reference to it): :func:`drive` flies the one made for its scenario instead of planning again.
_FRESH: dict[int, tuple[weakref.ref, Simulation]] = {}


def fresh_simulation(scenario: Scenario) -> Simulation:
    """The simulation of ``scenario`` at its start: the one :func:`check_reachable` made (taken, so it is
    flown once), or a new one."""
    known = _FRESH.pop(id(scenario), None)
    if known is not None and known[0]() is scenario:
        return known[1]
    return Simulation(scenario.compiled, *scenario.initial_state())


def held_back_only(scenario: Scenario, plan: dict[str, Any]) -> bool:
    """Whether every start the guidance's ``plan`` gives no way has one when the ways the law cannot fly
    are kept (``guidance.flyable`` off): the passages keep the clearance, but the law's push from the
    obstacles would hold the AUVs back in them. Planned again only for a refusal, with one target."""
    if not scenario.guidance.flyable or scenario.agents.goals is not None:
        return False
    world = scenario.world()
    world["guidance"] = world["guidance"] | {"flyable": False}
    loose = World(json.dumps(world, allow_nan=False)).plan(scenario.initial_state()[0])
    return bool(np.all(np.asarray(loose["reachable"])[~np.asarray(plan["reachable"])]))


def check_current(scenario: Scenario) -> dict[str, Any] | None:
    """In a current, for a vehicle with a top speed: what the current allows each AUV on its way
    (``shoal._core.World.headway``). Raises :class:`shoal.errors.AgainstTheCurrent` if some AUV cannot
    reach its goal at all; warns (:class:`shoal.errors.CurrentWarning`) when somewhere on a way the current
    leaves no headway, or a way takes longer than the run at the best speed made good. None without a
    current."""
    if scenario.current is None or scenario.vehicle_limits[1] is None:
        return None
    headway = _once(_HEADWAY, scenario, lambda: scenario.compiled.headway(scenario.initial_state()[0]))
    if np.any(headway["no_way"]):
        raise AgainstTheCurrent(scenario.name, headway)
    made_good, time = np.asarray(headway["made_good_m_s"]), np.asarray(headway["time_s"])
    duration = scenario.integrator.duration
    if np.any(made_good <= 0.0):
        i = int(np.argmin(made_good))
        at = np.round(np.asarray(headway["at_m"][i]), 1).tolist()
        warnings.warn(f"{scenario.name}: {int(np.sum(made_good <= 0.0))} of {len(made_good)} AUVs meet a current they "
                      f"cannot make good on their way (AUV {i} at {at} m: {headway['current_m_s'][i]:.3g} m/s against "
                      f"a top speed of {headway['top_speed_m_s']:.3g} m/s); the current will carry them off it",
                      CurrentWarning, stacklevel=3)
    elif np.any(time > duration):
        i = int(np.argmax(time))
        cruise = headway.get("cruise_m_s")
        # A governed vehicle (a REMUS through the filter) makes good no more than its cruise speed.
        speed = (f"the best speed they can make good, within the filter's cruise speed of {cruise:.3g} m/s over the "
                 f"ground" if cruise is not None else "the best speed they can make good")
        warnings.warn(f"{scenario.name}: in the current {int(np.sum(time > duration))} of {len(time)} AUVs need longer "
                      f"than the run ({duration:g} s) to fly their way at {speed} (AUV {i}: {time[i]:.4g} s; "
                      f"{made_good[i]:.3g} m/s at its slowest, against {headway['current_m_s'][i]:.3g} m/s at a top "
                      f"speed of {headway['top_speed_m_s']:.3g} m/s)", CurrentWarning, stacklevel=3)
    return headway


#: The most cells, in 2-D and 3-D, of the plan that checks a scenario without guidance for a way (about
#: 0.1 s of planning per 10^5 cells in 2-D, 0.5 s in 3-D): a larger region is checked on coarser cells.
PROBE_CELLS = {2: 10**6, 3: 2 * 10**5}
#: The most cells of the plan that says again, on finer cells, that a start has no way before it is refused.
CONFIRM_CELLS = 4 * 10**6
#: The side (m) of the cells of the first, coarse plan that measures the region.
PROBE_COARSE = 8.0


#: :func:`unguided_plan`'s and the current's headway (:func:`check_current`) for each scenario alive (by id,
#: with a weak reference to it), as they never change once it is validated.
_UNGUIDED: dict[int, tuple[weakref.ref, dict[str, Any] | None]] = {}
_HEADWAY: dict[int, tuple[weakref.ref, dict[str, Any]]] = {}


def _once(cache: dict[int, tuple[weakref.ref, Any]], scenario: Scenario, make: Callable[[], Any]) -> Any:
    """``make()`` for ``scenario``, made once while it lives (the same answer, found again for nothing)."""
    known = cache.get(id(scenario))
    if known is not None and known[0]() is scenario:
        return known[1]
    value = make()
    cache[id(scenario)] = (weakref.ref(scenario), value)
    weakref.finalize(scenario, cache.pop, id(scenario), None)
    return value


def unguided_plan(scenario: Scenario) -> dict[str, Any] | None:
    """:func:`plan_unguided`, made once per scenario."""
    return _once(_UNGUIDED, scenario, lambda: plan_unguided(scenario))


def plan_unguided(scenario: Scenario) -> dict[str, Any] | None:
    """For a scenario without ``[guidance]`` (2-D or 3-D) with one target for every AUV, among its obstacles
    that do not move: the plan of a guidance at its defaults that keeps the required clearance c and
    nothing more (ways the law could not fly are not taken out), whose ``reachable`` says which starts have
    a way at all; None for any other scenario. Its cells are 1 m, or coarser where the region would hold
    more than :data:`PROBE_CELLS` (side h, the region's measure over that many), and its clearance is then
    lowered by what the coarser cell's diagonal adds, c − √D·(h − 1) (at least c/10), so that it finds
    every way that keeps c plus a 1 m cell's diagonal until that floor; a start it gives no way is looked
    at again on cells as fine as :data:`CONFIRM_CELLS` allow before it is refused."""
    if scenario.guidance is not None or not scenario.obstacles or scenario.agents.goals is not None:
        return None
    q = scenario.initial_state()[0]
    clearance = float(scenario.resolved_safety["clearance"])
    world = scenario.world()
    # Obstacles that move are left out: they pass, and what walls a start in for good is what stays.
    world["obstacles"] = [o for o in world["obstacles"] if o.get("velocity") is None and o.get("waypoints") is None]
    if not world["obstacles"]:
        return None
    spec = Guidance().resolved(clearance) | {"flyable": False}

    def probe(h: float, c: float) -> World:
        world["guidance"] = spec | {"resolution": h, "clearance": c}
        world["safety"] = world["safety"] | {"clearance": min(c, clearance)}  # the probe's own, for its plan alone
        return World(json.dumps(world, allow_nan=False))

    def on_cells(limit: float) -> dict[str, Any]:
        h = max(1.0, (measure / limit) ** (1.0 / scenario.dim))
        fine = probe(h, max(0.1 * clearance, clearance - math.sqrt(scenario.dim) * (h - 1.0)))
        # A way found from every start is the plan's answer too: the field is then not computed.
        if fine.surely_reachable(q):
            return {"reachable": np.ones(len(q), dtype=bool), "resolution_m": h}
        return fine.plan(q)

    try:
        measure = probe(PROBE_COARSE, clearance).plan_cells(q) * PROBE_COARSE**scenario.dim  # the region's, m^D
        found = on_cells(PROBE_CELLS[scenario.dim])
        if not (found["reachable"].all() or found["resolution_m"] <= 1.0):
            found = on_cells(CONFIRM_CELLS)  # a start without a way, said again on finer cells before it is refused
        return {**found, "required_clearance_m": clearance}  # the probe's own clearance may be less
    except ValueError:  # a grid the engine will not make: no check, the run still flies
        return None


class Sink(Protocol):
    """Receives the recorded frames of a run, in order, a chunk at a time."""

    def write(self, frames: Frames) -> None: ...


def chunk_steps(scenario: Scenario, every: int, values_per_agent: int = 9, chunks: int = 1) -> int:
    """Steps per chunk, so that a chunk's frames hold about CHUNK_BYTES, it is at most CHUNK_STEPS steps
    long unless one recording interval is longer, and the run takes at least ``chunks`` chunks (a
    multiple of ``every``)."""
    frame_bytes = scenario.n_agents * values_per_agent * 8
    frames = min(CHUNK_BYTES // frame_bytes, CHUNK_STEPS // every, -(-scenario.integrator.steps // (every * chunks)))
    return max(1, frames) * every


def drive(
    scenario: Scenario,
    sink: Sink | Callable[[Frames], Any],
    *,
    threads: int | None = None,
    record_every: int | None = None,
) -> dict[str, Any]:
    """Runs ``scenario`` to its end, handing every chunk of recorded frames to ``sink`` (an object with
    ``write(frames)``, or a function of the frames), and returns the engine's measures
    (``shoal._core.Simulation.metrics``). ``threads``: the engine's thread count (default: all cores; the
    result is the same for any); ``record_every``: recording interval in steps (default: the scenario's).
    Raises :class:`shoal.errors.Unreachable` before the first step if some start has no way to the
    target's safe area (see :func:`check_reachable`), and in a current :class:`shoal.errors.AgainstTheCurrent`
    if the current leaves some AUV none (warning where it leaves a way no headway, see :func:`check_current`).
    Raises :class:`shoal.errors.RunDiverged` (its ``raw`` the measures
    up to the last sound step) when the engine's numeric guard stops the run, after handing ``sink`` the
    frames recorded until then; ScenarioError for a ``threads`` or ``record_every`` out of range.
    """
    check_threads(threads, scenario.name, "threads")
    if record_every is not None and (isinstance(record_every, bool) or not isinstance(record_every, int)
                                     or not 1 <= record_every <= MAX_STEPS):
        raise ScenarioError(scenario.name, "record_every", record_every, f"must be a whole number from 1 to {MAX_STEPS:,} (steps)")
    write = sink.write if hasattr(sink, "write") else sink
    sim = fresh_simulation(scenario)
    q = scenario.initial_state()[0]
    plan = sim.guidance()
    if plan is not None and not plan["reachable"].all():
        raise Unreachable(scenario.name, plan, starts=q, unflyable=held_back_only(scenario, plan))
    plan = unguided_plan(scenario)
    if plan is not None and not plan["reachable"].all():
        raise Unreachable(scenario.name, plan, guided=False, starts=q)
    check_current(scenario)
    every = scenario.integrator.record_every if record_every is None else record_every
    remaining = scenario.integrator.steps
    with task(f"{scenario.name} ({scenario.n_agents:,} AUVs)", remaining, "steps") as bar:
        step = chunk_steps(scenario, every, chunks=PROGRESS_CHUNKS if bar.shown else 1)
        while remaining > 0:
            k = min(step, remaining)
            frames = sim.advance(k, every, threads)
            remaining -= k
            bar.advance(k)
            if len(frames["t"]):
                write(frames)
            if sim.divergence is not None:
                error = RunDiverged(scenario.name, sim.divergence)
                error.raw = sim.metrics()
                raise error
    return sim.metrics()


class MemorySink:
    """Keeps every chunk; ``arrays()`` joins them."""

    def __init__(self) -> None:
        self.chunks: list[Frames] = []

    def write(self, frames: Frames) -> None:
        self.chunks.append(frames)

    def arrays(self) -> Frames:
        if len(self.chunks) == 1:
            return self.chunks[0]
        return {key: np.concatenate([c[key] for c in self.chunks]) for key in self.chunks[0]}


def simulate(
    scenario: Scenario | str,
    *,
    threads: int | None = None,
    record_every: int | None = None,
) -> Run:
    """Runs a scenario (a :class:`Scenario`, a built-in name or a TOML path) and returns its :class:`Run`.

    ``threads`` sets the engine's thread count (default: all cores); the result is the same, bit for
    bit, for any value. ``record_every`` overrides the scenario's recording interval (steps).
    """
    if not isinstance(scenario, Scenario):
        scenario = Scenario.load(scenario)
    every = scenario.integrator.record_every if record_every is None else record_every
    if isinstance(every, int) and every >= 1:  # (drive refuses any other)
        frames = scenario.integrator.steps // every + 1
        moving = len(scenario.obstacles) if scenario.compiled.has_moving_obstacles else 0
        values = frames * (3 * scenario.n_agents + moving) * scenario.dim
        if values > MAX_RECORDED_VALUES:
            raise ScenarioError(scenario.name, "integrator.record_every" if record_every is None else "record_every", every,
                                f"{frames:,} frames of {scenario.n_agents:,} AUVs are {values:,} values to keep in memory, "
                                f"more than {MAX_RECORDED_VALUES:,}: record less often, or write a run folder "
                                "(shoal run streams its trajectory to disk)")
    sink = MemorySink()
    raw = drive(scenario, sink, threads=threads, record_every=record_every)
    frames = sink.arrays()
    return Run(
        scenario=scenario,
        t=frames["t"],
        positions=frames["q"],
        velocities=frames["p"],
        controls=frames["u"],
        series=series_of(raw),
        metrics=summarize(scenario, raw),
        step=frames["step"],
        obstacle_positions=frames.get("obstacles"),
    )


def series_of(raw: dict[str, Any]) -> dict[str, np.ndarray]:
    """The engine's per-frame series without their times, under Shoal's names (units in them, see
    :mod:`shoal.running.columns`): {name: (F,)}."""
    series = {key: value for key, value in raw["series"].items() if key != "t"}
    if "formation" in raw:
        # The formation measures every step: its values at the recorded frames.
        f = raw["formation"]
        steps = np.rint(np.asarray(raw["series"]["t"]) / f["dt"]).astype(np.int64)
        for name, key in (("slot_error_rms_m", "series_rms"), ("slot_error_max_m", "series_max")):
            values = np.asarray(f[key])
            series[name] = values[np.clip(steps, 0, len(values) - 1)] if len(values) else np.zeros(len(steps))
    return series


def checked_metrics(scenario: Scenario, threads: int | None = 1) -> dict[str, Any]:
    """The metrics of ``scenario`` (those of :func:`simulate`, bit for bit) without keeping its frames;
    raises :class:`shoal.errors.RunDiverged` if the engine's numeric guard stopped it."""
    return summarize(scenario, drive(scenario, lambda frames: None, threads=threads))
