"""The engine (shoal-core) seen from Python: the PyO3 binding's classes. Arrays are float64, C order; SI
units; N agents, M obstacles, D = 2 or 3 dimensions, F recorded frames, K terms."""

from typing import Any

import numpy as np

class ParameterError(ValueError):
    """A value outside its valid range; args = (message, key, value, reason)."""

class World:
    """A world description (JSON) compiled once: immutable; answers geometric queries at any time t (s)."""

    def __init__(self, world_json: str) -> None: ...
    @property
    def dim(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def interaction_range(self) -> float: ...
    @property
    def has_moving_obstacles(self) -> bool: ...
    def check_state(self, q: np.ndarray, p: np.ndarray) -> None:
        """Raises ParameterError for an initial state (N, D) that cannot start."""
    def reference_radii(self) -> np.ndarray:
        """R_ref (M,) in m."""
    def obstacle_anchors(self, t: float | None = None) -> np.ndarray:
        """Anchors (M, D) in m at time t, or as written when t is None."""
    def closest(self, q: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Signed distances (N, M) in m and outward normals (N, M, D) of every obstacle at points q (N, D)."""
    def nearest_obstacle(self, q: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """The nearest surface's signed distance (N,) in m (+inf without obstacles) and index (N,) (-1)."""
    def current(self, q: np.ndarray, t: float = 0.0) -> np.ndarray:
        """The water velocity (N, D) in m/s at points q (N, D); zeros in still water."""
    def plan(self, q: np.ndarray, algorithm: str | None = None) -> dict[str, Any]:
        """The guidance's plan for starts q (N, D) in m at t = 0: reachable (N,) bool, reasons (N,) str,
        path (K, D) m, path_length_m, planning_time_s, cells, resolution_m, clearance_m, algorithm;
        algorithm: "fast_marching", "dijkstra" or "astar" (one way, reachable None) instead of the world's."""
    def plan_cells(self, q: np.ndarray) -> int:
        """The ``cells`` of the grid ``plan`` would plan on for starts q (N, D) in m, without planning."""
    def surely_reachable(self, q: np.ndarray) -> bool:
        """Whether every start q (N, D) in m surely has a way, as ``plan`` would find, without its field;
        False where only ``plan`` can tell (or without guidance)."""
    def headway(self, q: np.ndarray) -> dict[str, Any]:
        """What the current allows AUVs starting at q (N, D) on their ways: ``made_good_m_s``, ``at_m``,
        ``current_m_s``, ``time_s``, ``no_way`` (N,) and ``top_speed_m_s``."""

class Simulation:
    """A running simulation of a world from positions q and velocities p (N, D)."""

    def __init__(self, world: World, q: np.ndarray, p: np.ndarray) -> None: ...
    def advance(self, steps: int, record_every: int = 1, threads: int | None = None) -> dict[str, np.ndarray]:
        """Frames: step (F,), t (F,) s, q (F, N, D) m, p (F, N, D) m/s, u (F, N, D) m/s², and
        obstacles (F, M, D) m when some obstacle moves."""
    def guidance(self) -> dict[str, Any] | None:
        """The plan the guidance flies by, as World.plan gives it, with replans; None without guidance."""
    def metrics(self) -> dict[str, Any]:
        """agents {name: (N,)}, min_separation (m), min_separation_time (s), min_separation_pair,
        series {name: (F,)}, and escape / acoustic {name: (N,)} when the world has them."""
    @property
    def time(self) -> float: ...
    @property
    def step(self) -> int: ...
    @property
    def neighbour_pairs(self) -> int: ...
    @property
    def neighbour_rebuilds(self) -> int: ...

class Controller:
    """A world's control law alone, for a vehicle loop."""

    def __init__(self, world: World) -> None: ...
    @property
    def dim(self) -> int: ...
    def control(self, q: np.ndarray, p: np.ndarray, t: float = 0.0) -> np.ndarray:
        """u (N, D) in m/s²."""
    def control_one(self, q_i: np.ndarray, p_i: np.ndarray, neighbour_q: np.ndarray, neighbour_p: np.ndarray,
                    t: float = 0.0) -> np.ndarray:
        """u_i (D,) in m/s² of one vehicle from the neighbours (K, D) it knows."""
    def control_by_term(self, q: np.ndarray, p: np.ndarray, t: float = 0.0) -> np.ndarray:
        """Each term's part (K, N, D) in m/s²."""

def vehicle_capability(vehicle_json: str, dim: int, v_max: float | None = None) -> dict[str, Any]:
    """What a vehicle table (JSON) with the world's speed limit v_max can do: ``braking`` and ``a_max``
    (m/s², None for none), ``v_max`` (m/s or None), ``lag`` (s) and ``heading`` (None for a point mass,
    else ``surge`` (m/s²), ``turn_rate`` (rad/s), ``radius`` (m), ``steerage`` and ``loiter`` (m/s),
    ``climb`` (m/s²), ``climb_rate`` (m/s) and ``astern`` (m/s: the speed it may back at, 0: never)).
    Raises ParameterError on a bad vehicle."""

def neighbour_lists(q: np.ndarray, r: float, brute_force: bool = False) -> list[list[int]]:
    """Each agent's neighbours within r (m), by the cell list or by brute force."""

class VecEnvironment:
    """B worlds of one scenario for reinforcement learning, stepped together under given accelerations
    (shoal-core's ``environment`` module): O values observed per AUV, auto-reset, the same bits for any
    thread count."""

    def __init__(self, world: World, q: np.ndarray, p: np.ndarray, spec_json: str, batch: int,
                 threads: int | None = None) -> None: ...
    @property
    def shape(self) -> tuple[int, int, int, int]:
        """(B, N, D, O)."""
    def reset(self, seeds: list[int]) -> None:
        """Episode 0 of seeds[b] in world b."""
    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                                  np.ndarray, np.ndarray, np.ndarray | None]:
        """One action (B, N, D) in m/s² for every AUV of every world; returns the observations (B, N, O),
        rewards (B, N), terminated, truncated (B,), collisions, clearances (m), arrivals (B, N) and the
        final observations (B, N, O) if an episode ended (else None)."""
    def observations(self) -> np.ndarray:
        """(B, N, O)."""
    def final_observations(self) -> np.ndarray:
        """(B, N, O): the last observation of the episodes that ended in the last step."""
    def outcome(self) -> dict[str, np.ndarray]:
        """The last step's rewards, collisions, clearances (m), arrivals (B, N) and terminated, truncated (B,)."""
    def episode_steps(self) -> np.ndarray:
        """(B,) actions taken in each current episode."""
    def episodes(self) -> list[tuple[int, int]]:
        """(seed, episode number) of each world."""
    def positions(self) -> np.ndarray:
        """(B, N, D) m."""
    def velocities(self) -> np.ndarray:
        """(B, N, D) m/s."""
    def times(self) -> np.ndarray:
        """(B,) s."""

def check_environment(spec_json: str) -> None:
    """Raises ParameterError (key ``environment.…``) for a bad environment description."""

def solve_program(normals: np.ndarray, offsets: list[float], target: list[float], radius: float = ...,
                  hard: int = 0) -> tuple[list[float], str]:
    """The safety filter's program: the u (D) closest to ``target`` with ‖u‖ ≤ ``radius`` and
    ``normals[k]·u ≤ offsets[k]`` (normals (K, D), unit), the first ``hard`` of which must hold; and its
    outcome, "feasible", "soft_relaxed" or "hard_relaxed"."""

def plans_made() -> int:
    """How many plans (guidance's grids and fields: first plans, replans, closures, checks) the engine has
    made in this process."""
