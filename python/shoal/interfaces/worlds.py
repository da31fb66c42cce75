"""B worlds of one scenario in the engine (``shoal._core.VecEnvironment``): the one place the
environments of this package step, observe and reward (see :mod:`shoal.spec.environment` for what the
observations and rewards are).

Shapes: B worlds, N AUVs per world, D = 2 or 3 dimensions, O values observed per AUV. Units are SI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shoal._core import VecEnvironment
from shoal.errors import ScenarioError
from shoal.spec.environment import Environment
from shoal.spec.limits import MAX_AGENTS, MAX_BATCH_VALUES, check_threads
from shoal.spec.scenario import Scenario


@dataclass
class Step:
    """What one action of every AUV of every world did.

    ``observations`` (B, N, O): after the action, the next episode's first where one ended (auto-reset);
    ``final_observations`` (B, N, O): the last of each episode that ended (``done``), else as
    ``observations``; ``rewards`` (B, N); ``terminated``, ``truncated`` (B,) bool; ``collisions`` (B, N)
    bool; ``clearances`` (B, N) m, the smallest during the action (+inf without obstacles);
    ``arrivals`` (B, N) bool, whether each AUV has arrived in the episode the action ended or continued.
    """

    observations: np.ndarray
    rewards: np.ndarray
    terminated: np.ndarray
    truncated: np.ndarray
    collisions: np.ndarray
    clearances: np.ndarray
    arrivals: np.ndarray
    #: The engine's last observations where an episode ended; None: none ended (see final_observations).
    ended_observations: np.ndarray | None = None

    @property
    def final_observations(self) -> np.ndarray:
        """(B, N, O): the last observation of each episode that ended, else as ``observations`` (a copy,
        made when first asked for)."""
        if self.ended_observations is None:
            self.ended_observations = self.observations.copy()
        return self.ended_observations

    @property
    def done(self) -> np.ndarray:
        """(B,) bool: the episode ended, by termination or truncation."""
        return self.terminated | self.truncated


def unsupported(scenario: Scenario) -> str | None:
    """Why an environment cannot hold ``scenario`` (naming the table), or None if it can."""
    if scenario.navigation is not None:
        return ("[navigation] is not modelled in environments, which observe and act on the true state "
                "(remove [navigation] to make this scenario an environment)")
    return None


def check_batch(scenario: Scenario, batch: object, who: str) -> int:
    """``batch`` (num_envs) as an int if it is a whole number ≥ 1 whose worlds stay within
    :data:`~shoal.spec.limits.MAX_AGENTS` AUVs and :data:`~shoal.spec.limits.MAX_BATCH_VALUES` values (their
    observations and each world's copies of grids); else ScenarioError."""
    if isinstance(batch, bool) or not isinstance(batch, int | np.integer) or batch < 1:
        raise ScenarioError(who, "num_envs", batch, "must be a whole number of worlds ≥ 1")
    batch, n = int(batch), scenario.n_agents
    if batch * n > MAX_AGENTS:
        raise ScenarioError(who, "num_envs", batch, f"worlds of {n:,} AUVs are more than the {MAX_AGENTS:,} AUVs one "
                            "batch may hold")
    per_world = n * scenario.environment_spec.observation_size(scenario.dim, scenario.guidance is not None)
    grid = scenario.current_grid
    per_world += 0 if grid is None else len(grid["values"])
    if batch > 1 and scenario.guidance is not None:
        per_world += int(scenario.compiled.plan(scenario.initial_state()[0])["cells"])
    if batch * per_world > MAX_BATCH_VALUES:
        raise ScenarioError(who, "num_envs", batch, f"worlds of {per_world:,} values each (observations, a gridded "
                            f"current's samples, a planning grid's cells) are more than {MAX_BATCH_VALUES:,} in all: at "
                            f"most {max(1, MAX_BATCH_VALUES // per_world):,} worlds")
    return batch


class Worlds:
    """``batch`` copies of ``scenario`` (a :class:`Scenario`, a built-in name or a TOML path) stepped
    together in the engine, in parallel across worlds on ``threads`` threads (default: all cores); the
    results are the same bit for bit for any thread count. World b starts episode 0 of seed b.

    Pickled or copied, a batch is rebuilt from its scenario: a new batch, each world at episode 0 of its
    seed. Raises ScenarioError for a scenario an environment cannot hold (see :func:`unsupported`), a
    ``batch`` or ``threads`` out of range."""

    def __init__(self, scenario: Scenario | str, batch: int = 1, *, threads: int | None = None,
                 who: str = "environment"):
        self.scenario = scenario if isinstance(scenario, Scenario) else Scenario.load(scenario)
        why = unsupported(self.scenario)
        if why is not None:
            raise ScenarioError(self.scenario.name, "navigation", None, why)
        batch = check_batch(self.scenario, batch, who)
        self.threads = check_threads(threads, who, "threads")
        self.environment: Environment = self.scenario.environment_spec
        self.spec = self.environment.engine_spec(self.scenario)
        q, p = (np.ascontiguousarray(a, dtype=np.float64) for a in Environment.start_state(self.scenario))
        self.core = VecEnvironment(self.scenario.compiled, q, p, self.environment.engine_json(self.scenario),
                                   batch, self.threads)
        self.batch, self.n_agents, self.dim, self.observation_size = self.core.shape
        self.max_acceleration: float = self.spec["max_acceleration"]
        #: Seconds per action: action_repeat × dt.
        self.action_duration: float = self.spec["action_repeat"] * self.scenario.integrator.dt
        #: (N, D) each AUV's goal in m, to which its observation's first D values are the offset: the
        #: target, or its own with ``agents.goals``.
        goals = self.scenario.goals()
        target = np.asarray(self.scenario.target.position, dtype=float)
        self.goals: np.ndarray = np.tile(target, (self.n_agents, 1)) if goals is None else goals

    def __reduce__(self) -> tuple:
        return (_rebuilt, (self.scenario, self.batch, self.threads))

    def reset(self, seeds: list[int] | np.ndarray) -> np.ndarray:
        """Starts episode 0 of seeds[b] (B,) in every world b; returns the observations (B, N, O)."""
        self.core.reset([int(s) for s in seeds])
        return self.core.observations()

    def observations(self) -> np.ndarray:
        """(B, N, O) at the current states."""
        return self.core.observations()

    def step(self, actions: np.ndarray) -> Step:
        """One action per AUV of every world: accelerations (B, N, D) in m/s², finite."""
        (observations, rewards, terminated, truncated, collisions, clearances, arrivals,
         final) = self.core.step(np.ascontiguousarray(actions, dtype=np.float64))
        return Step(observations=observations, rewards=rewards, terminated=terminated, truncated=truncated,
                    collisions=collisions, clearances=clearances, arrivals=arrivals, ended_observations=final)

    def law_actions(self) -> np.ndarray:
        """What the scenario's control law commands (B, N, D) in m/s² at every world's current state, as
        ``shoal run`` decides it (guidance, safety filter, escape); the worlds are unchanged. Given back as
        the next actions with ``action_repeat`` = 1, each world steps exactly as the run does."""
        return self.core.law_actions()

    def positions(self) -> np.ndarray:
        """True positions (B, N, D) in m."""
        return self.core.positions()

    def velocities(self) -> np.ndarray:
        """True velocities through the water (B, N, D) in m/s."""
        return self.core.velocities()

    def times(self) -> np.ndarray:
        """(B,) s since each world's episode began."""
        return self.core.times()

    def observation_layout(self) -> dict[str, slice]:
        """Where each part of an AUV's observation (O,) is: name -> slice (see :mod:`shoal.spec.environment`)."""
        d, k, m = self.dim, self.spec["neighbours"], self.spec["obstacles"]
        layout = {"target_offset": slice(0, d), "velocity": slice(d, 2 * d)}
        start = 2 * d
        if self.scenario.guidance is not None:
            layout["way_direction"], layout["way_length"] = slice(start, start + d), slice(start + d, start + d + 1)
            start += d + 1
        for j in range(k):
            layout[f"neighbour_{j}"] = slice(start, start + 2 * d + 1)
            start += 2 * d + 1
        for j in range(m):
            layout[f"obstacle_{j}"] = slice(start, start + d + 2)
            start += d + 2
        return layout


def _rebuilt(scenario: Scenario, batch: int, threads: int | None) -> Worlds:
    return Worlds(scenario, batch, threads=threads)
