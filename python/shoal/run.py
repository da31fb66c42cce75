"""Running a scenario and the result of a run."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from shoal import _core
from shoal.metrics import summarize
from shoal.scenario import Scenario


@dataclass
class Run:
    """The recorded result of one scenario.

    Arrays (F recorded frames, N agents, D dimensions; SI units):
    ``t`` (F,) s; ``positions`` (F, N, D) m; ``velocities`` (F, N, D) m/s; ``controls`` (F, N, D) m/s²,
    the control evaluated at each frame's state. ``series`` holds swarm-wide measures per frame (F,):
    ``min_clearance`` m, ``min_separation`` m, ``components``, ``deviation_energy`` m², ``arrived``.
    ``metrics`` is the JSON-ready summary (see :func:`shoal.metrics.summarize`), measured at every step.
    ``obstacle_positions`` (F, M, D) m: every obstacle's anchor at each frame when some obstacle moves
    (see :mod:`shoal.obstacles`), else None.
    """

    scenario: Scenario
    t: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray | None
    controls: np.ndarray | None
    series: dict[str, np.ndarray]
    metrics: dict[str, Any]
    step: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0, dtype=np.uint64))
    #: Ids (N,) of the AUVs the arrays hold, when they hold only some (a large streamed run); None: all.
    agents: np.ndarray | None = None
    #: Every obstacle's anchor (F, M, D) in m at each recorded frame, when some obstacle moves; else None.
    obstacle_positions: np.ndarray | None = None

    @property
    def name(self) -> str:
        return self.scenario.name

    @property
    def obstacles(self) -> list[dict[str, Any]]:
        return [o.model_dump(exclude_none=True) for o in self.scenario.obstacles]

    @property
    def target(self) -> dict[str, Any]:
        return self.scenario.target.model_dump()

    @property
    def assumed(self) -> bool:
        return bool(self.scenario.assumed_keys())

    @property
    def note(self) -> str | None:
        if self.assumed:
            return "values the paper does not give are Shoal's assumptions (docs/paper.md)"
        return None

    def save(self, directory: str | Path, figures: bool = True) -> Path:
        """Writes the run folder (see :func:`shoal.io.save_run`) and returns its path."""
        from shoal.io import save_run

        return save_run(self, Path(directory), figures=figures)

    def tracks_figure(self):
        from shoal.plot import tracks_figure

        return tracks_figure(self)

    def xy_figure(self):
        from shoal.plot import xy_figure

        return xy_figure(self)

    def view(self, **options: Any):
        """The interactive replay of this run (:class:`shoal.view.Replay`): shown inline in Jupyter,
        ``.save("replay.html")`` writes it as one self-contained HTML file. Options: ``max_frames``,
        ``max_agents``, ``sample_budget`` (see :func:`shoal.view.replay_data`) and ``height`` (px, inline)."""
        from shoal.view import Replay

        return Replay(self, **options)

    def _repr_png_(self) -> bytes:
        import io

        buffer = io.BytesIO()
        self.tracks_figure().savefig(buffer, format="png", dpi=100, bbox_inches="tight")
        return buffer.getvalue()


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
    q, p = scenario.initial_state()
    sim = _core.Simulation(scenario.world_json(), q, p)
    every = record_every or scenario.integrator.record_every
    frames = sim.advance(scenario.integrator.steps, every, threads)
    raw = sim.metrics()
    _, series = split_metrics(raw)
    return Run(
        scenario=scenario,
        t=frames["t"],
        positions=frames["q"],
        velocities=frames["p"],
        controls=frames["u"],
        series=series,
        metrics=summarize(scenario, raw),
        step=frames["step"],
        obstacle_positions=frames.get("obstacles"),
    )


def split_metrics(raw: dict[str, Any]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The engine's per-frame series, apart: (t (F,), {name: (F,)})."""
    series = {key.removeprefix("series_"): value for key, value in raw.items() if key.startswith("series_")}
    return series.pop("t"), series
