"""The errors Shoal raises: bad input names the file, the key, the value and, when a close name exists,
the name that was probably meant; a run whose state stops being finite names the AUV, the step and the
likely cause."""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from typing import Any

#: How close a name must be to a known one to be suggested (difflib's ratio).
CLOSE = 0.75


def did_you_mean(word: Any, candidates: Iterable[Any], cutoff: float = CLOSE) -> str | None:
    """The candidate closest to ``word`` (compared as text), if one is close enough; else None."""
    names = {str(c) for c in candidates if str(c) != str(word)}
    close = difflib.get_close_matches(str(word), sorted(names), n=1, cutoff=cutoff)
    return close[0] if close else None


class ScenarioError(ValueError):
    """A scenario (or sweep, or command line) that cannot be used: ``source`` (a file, a built-in name or
    "command line"), dotted ``key``, offending ``value``, ``reason`` and, when a close name exists,
    ``suggestion`` (the name probably meant)."""

    def __init__(self, source: str, key: str | None, value: Any, reason: str, suggestion: str | None = None):
        self.source, self.key, self.value, self.reason = source, key, value, reason
        self.suggestion = suggestion
        where = _cut(str(source)) if key is None else f"{_cut(str(source))}: {_cut(key) or repr(key)}"
        shown = "" if value is None else f" = {_shown(value)}"
        hint = "" if suggestion is None or f"did you mean {suggestion!r}" in reason else f"; did you mean {suggestion!r}?"
        self.message = f"{where}{shown}: {reason}{hint}"
        super().__init__(self.message)

    def __str__(self) -> str:
        return self.message


class UnknownKey(ScenarioError, KeyError):
    """A dotted key that the scenario does not have (also a KeyError, as a missing key of a mapping)."""

    def __str__(self) -> str:
        return self.message


def _cut(text: str, limit: int = 200) -> str:
    """``text`` cut to ``limit`` characters (a message about a huge name or value stays readable)."""
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _shown(value: Any) -> str:
    """The value's repr, cut by :func:`_cut` (a huge or deeply nested value stays readable)."""
    try:
        return _cut(repr(value))
    except RecursionError:
        return f"<{type(value).__name__} nested too deeply to show>"


class Unreachable(ScenarioError):
    """A scenario in which some start has no way, with the required clearance, to the target's safe area:
    raised before the run flies. With ``[guidance]`` the way is the guidance's; without, the one a plan
    keeping only the required clearance finds (no way there: no law can fly one). ``plan`` is the engine's
    plan (``shoal._core.World.plan``): ``reachable`` (N,) and the ``reasons``."""

    def __init__(self, source: str, plan: dict[str, Any], guided: bool = True, starts: Any = None,
                 unflyable: bool = False):
        self.plan = plan
        stuck = [i for i, ok in enumerate(plan["reachable"]) if not ok]
        first = stuck[0]
        clearance, which = ((plan["clearance_m"], "the guidance's clearance") if guided
                            else (plan["required_clearance_m"], "the required clearance"))
        keeping = f"{clearance:.3g} m from every obstacle"
        what = (f"no way the law can fly (the ways that keep {keeping}, {which}, pass where the obstacles' push "
                "would hold the AUVs back: guidance.flyable takes them out, guidance.flyable = false flies them anyway)"
                if unflyable else f"no way keeping {keeping} ({which})")
        at = "" if starts is None else f" at {[round(float(x), 2) for x in starts[first]]} m"
        super().__init__(source, "guidance" if guided else "agents", None,
                         f"unreachable: {len(stuck)} of {len(plan['reachable'])} AUVs have {what} (AUV {first}{at} "
                         f"{plan['reasons'][first]})")


class AgainstTheCurrent(Unreachable):
    """A scenario whose current leaves some AUV no way to its goal at all (in a uniform current stronger
    than the vehicle along the straight line to it: everywhere it can reach in a time T lies within its
    top speed times T of where the water carries it): raised before the run flies. ``headway`` is the
    engine's verdict (``shoal._core.World.headway``)."""

    def __init__(self, source: str, headway: dict[str, Any]):
        self.headway, self.plan = headway, None
        stuck = [i for i, no in enumerate(headway["no_way"]) if no]
        first = stuck[0]
        ScenarioError.__init__(
            self, source, "current", None,
            f"unreachable: {len(stuck)} of {len(headway['no_way'])} AUVs cannot make good any way to their goal "
            f"against the current (AUV {first}: the current, {headway['current_m_s'][first]:.3g} m/s, leaves it "
            f"{headway['made_good_m_s'][first]:.3g} m/s along its way at top speed "
            f"{headway['top_speed_m_s']:.3g} m/s)")


class CurrentWarning(UserWarning):
    """Somewhere on an AUV's way the current leaves it no headway, or its way takes longer than the run
    at the best speed it can make good: said before the run flies (the run still flies)."""


class StepWarning(UserWarning):
    """The time step is too coarse for the formation: pairs at the lattice spacing overshoot it and oscillate
    (the step's stability test on their relative motion fails): said when the scenario is read (the run
    still flies)."""


class DockedWarning(UserWarning):
    """Some AUVs start within the required clearance of an obstacle, as ``agents.docked = true`` allows
    (docked against a quay): said when the scenario is read (the run still flies)."""


class RunDiverged(RuntimeError):
    """The engine stopped a run because its state stopped being finite (or left every physical scale), or
    because its AUVs crowded together more than the neighbour search takes.

    ``divergence`` is the engine's account (``shoal._core.Simulation.divergence``): ``auv``, ``step``,
    ``t`` (s), ``quantity`` ("position", "velocity", "control" or "crowding"), ``value`` and ``cause``; ``metrics``
    the run's measures up to the last sound step (finite), when known."""

    def __init__(self, scenario: str, divergence: dict[str, Any], metrics: dict[str, Any] | None = None):
        self.scenario, self.divergence, self.metrics = scenario, divergence, metrics
        self.raw: dict[str, Any] | None = None  # the engine's measures up to the last sound step
        self.run: Any = None  # the run as written, when a run folder was
        d = divergence
        if d["quantity"] == "crowding":  # stopped by the neighbour search, not by a number
            super().__init__(f"{scenario}: stopped at step {d['step']} (t = {d['t']:.6g} s): {d['value']} (AUV "
                             f"{d['auv']} the first); {d['cause']}")
        else:
            super().__init__(f"{scenario}: diverged at step {d['step']} (t = {d['t']:.6g} s): AUV {d['auv']}'s "
                             f"{d['quantity']} is {d['value']}; likely cause: {d['cause']}")
