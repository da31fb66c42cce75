"""The JSON-ready summary of a run, from the measures the engine accumulates at every step."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from shoal.spec.scenario import Scenario


def _finite(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _finite_stat(values: np.ndarray, stat) -> float | None:
    """``stat`` of the finite values, None if there are none."""
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    return float(stat(values)) if len(values) else None


def docked_starts(scenario: Scenario) -> set[int]:
    """The AUVs that start docked (``agents.docked``): within the required clearance of an obstacle, by more
    than the engine's tolerance, so that its measure counts their start as a contact."""
    if not scenario.agents.docked or not scenario.obstacles:
        return set()
    delta, _ = scenario.compiled.nearest_obstacle(scenario.initial_state()[0], 0.0)
    clearance = float(scenario.resolved_safety["clearance"])
    return {int(i) for i in np.flatnonzero(delta < clearance - CONTACT_TOLERANCE)}


#: The engine's tolerance on a contact (m): closer than the required clearance by more is one.
CONTACT_TOLERANCE = 1e-3


def safety_summary(scenario: Scenario, raw: dict[str, Any]) -> dict[str, Any]:
    """The collisions of a run (see :func:`summarize`) and, with the safety filter, what it did."""
    required = scenario.resolved_safety
    docked = docked_starts(scenario)
    # A docked AUV's contact at its start is the one the engine counts at t = 0 (one per approach).
    with_obstacles = int(np.sum(raw["agents"]["obstacle_collisions"])) - len(docked)
    total = int(raw["pair_collisions"]) + with_obstacles
    events = []
    for c in raw["collisions"]:
        if c["kind"] != "auvs" and float(c["t"]) == 0.0 and int(c["auv"]) in docked:
            continue
        event = {"kind": c["kind"], "t_s": float(c["t"]), "position_m": [float(x) for x in c["position"]]}
        if c["kind"] == "auvs":
            event |= {"auvs": [int(a) for a in c["auvs"]], "distance_m": float(c["distance"])}
        else:
            event |= {"auv": int(c["auv"]), "obstacle": int(c["obstacle"]), "clearance_m": float(c["distance"])}
        events.append(event)
    out = {
        "required_separation_m": float(required["separation"]),
        "required_clearance_m": float(required["clearance"]),
        "collisions": total,
        "collisions_between_auvs": int(raw["pair_collisions"]),
        "collisions_with_obstacles": with_obstacles,
        "collision_events": events,
    }
    if "filter" in required:
        agents = raw["agents"]
        out["filter"] = {
            "adjusted_steps": int(np.sum(agents["filter_adjusted"])),
            "neighbours_relaxed_steps": int(np.sum(agents["filter_neighbours_relaxed"])),
            "all_relaxed_steps": int(np.sum(agents["filter_all_relaxed"])),
        }
    return out


def stall_summary(raw: dict[str, Any], inside: list[bool]) -> dict[str, Any]:
    """The stalls of a run (see :func:`summarize`) from the engine's watch (docs/planning.md, "Stalls")."""
    report = raw.get("stall", {"stalled": [], "events": []})
    events = [{
        "auvs": [int(a) for a in e["auvs"]],
        "position_m": [float(x) for x in e["position"]],
        "since_s": float(e["since_s"]),
        "ended_s": None if e["ended_s"] is None else float(e["ended_s"]),
        "cause": e["cause"],
        "recovery": e["recovery"],
    } for e in report["events"]]
    stalled = [i for i, s in enumerate(report["stalled"]) if s and not inside[i]]
    return {"stalled": stalled, "stall_events": events}


#: The share of a survey's area a formation's run must cover to succeed (docs/formations.md).
COVERAGE_REQUIRED = 0.95


def formation_done(metrics: dict[str, Any]) -> bool:
    """Whether a formation did what it was given: its reference point finished its route and, with a
    survey, at least :data:`COVERAGE_REQUIRED` of the area was seen (True without a formation)."""
    if "formation_finished" not in metrics:
        return True
    covered = metrics.get("coverage_fraction")
    return metrics["formation_finished"] and (covered is None or covered >= COVERAGE_REQUIRED)


def outcome_of(metrics: dict[str, Any]) -> str:
    """What a run came to, in one word: ``success`` (every AUV in its safe area at the end, no collision and,
    with a formation, its route finished and a survey's area covered, :func:`formation_done`),
    ``collision``, ``stalled`` (AUVs out of their safe areas made no progress over the stall window at the
    end, whether or not they had arrived before), or ``unfinished`` (the run ended with AUVs still on
    their way)."""
    if metrics["collisions"]:
        return "collision"
    if metrics["success"]:
        return "success"
    return "stalled" if metrics["stalled"] else "unfinished"


def quality_summary(raw: dict[str, Any]) -> dict[str, Any]:
    """SwarmLab's swarm-quality measures over the recorded frames (see :func:`summarize`)."""
    series = raw["series"]
    return {
        "mean_order": _finite_stat(series["order"], np.mean),
        "final_order": _finite_stat(series["order"][-1:], np.mean),
        "max_close_pair_fraction": _finite_stat(series["close_pairs"], np.max),
        "min_connectivity": _finite_stat(series["connectivity"], np.min),
        "final_connectivity": _finite_stat(series["connectivity"][-1:], np.mean),
    }


def summarize(scenario: Scenario, raw: dict[str, Any]) -> dict[str, Any]:
    """Metrics of a run. Distances in m, times in s; ``None`` where a value does not exist
    (an AUV that never arrived, a run without obstacles or without any pair of AUVs within range).

    - ``all_arrived``, ``arrived``: whether / how many AUVs entered the safe area (at some time).
    - ``all_in_at_end``, ``in_at_end``: whether / how many AUVs are in the safe area at the end of the run;
      ``pushed_out``: the AUVs (from 0) that had arrived and are out of it at the end (pushed out by AUVs
      passing or making room, or by the formation). A run succeeds only with every AUV in at the end.
    - ``arrival_time_s`` (N,): first time each AUV was within the safe radius of the target.
    - ``min_clearance_m``: smallest distance from any AUV to any obstacle surface (negative: inside),
      with ``min_clearance_auv``, ``min_clearance_obstacle`` and ``min_clearance_time_s``;
      ``clearance_per_auv``: the same per AUV.
    - ``min_separation_m``: smallest distance between two AUVs within the proximity range, with the pair
      and the time.
    - ``path_length_m`` (N,), ``control_effort_m2_s3`` (N,): Σ‖u‖²·dt.
    - ``max_components``, ``final_components``: connected components of the proximity graph.
    - ``final_deviation_energy_m2``: Olfati-Saber's lattice deviation energy at the last frame.
    - with ``[controller.escape]`` only: ``stalls_detected`` and ``escapes_used`` (N,) per AUV, and their
      totals ``stalls_total``, ``escapes_total``.
    - with ``[guidance]`` only: ``reachable`` (every start has a way), and ``guidance``: the plan's
      ``path_m`` (K, D) from the start nearest the swarm's centre, ``path_length_m``, ``cells``,
      ``resolution_m``, ``clearance_m``, ``algorithm``, ``replans`` (the planning time, which varies from
      machine to machine, is the run's ``plan``, not a metric).
    - with ``[acoustic]`` only: ``messages_sent`` (N,) by sender, ``messages_received`` and ``messages_lost``
      (N,) by receiver, and their totals ``messages_sent_total``, ``messages_received_total``,
      ``messages_lost_total`` (sent − received − lost are still in flight at the end).
    - with ``[navigation]`` only (docs/navigation.md), the error ‖q̂ − q‖ of the AUVs' position estimates,
      measured at every step: ``navigation_error_mean_m`` (over AUVs and steps), ``navigation_error_max_m``
      (over AUVs and steps), ``navigation_error_final_m`` (the mean over AUVs at the end) and per AUV
      ``navigation_error_per_auv_m`` (``mean``, ``max``, ``final``); ``navigation_bound_exceeded``, the
      fraction of AUV-steps at which the error exceeded the bound the AUV kept on it (the room the safety
      filter keeps); ``heading_bias_rad`` (N,), each AUV's bias; ``fixes_received`` and ``fixes_lost``
      (N,) and their totals ``fixes_received_total``, ``fixes_lost_total``.
    - safety (docs/safety.md): ``required_separation_m`` and ``required_clearance_m``; ``collisions``, the
      number of times two AUVs came closer than the required separation (``collisions_between_auvs``) or
      an AUV closer to an obstacle surface than the required clearance (``collisions_with_obstacles``),
      each counted when it starts; ``collision_events``, the first 100 with who (``auvs`` or ``auv`` and
      ``obstacle``), when (``t_s``), where (``position_m``) and how close; ``safe``: no collision;
      ``success``: every AUV in its safe area at the end (so none stalled), the run was safe and, with
      ``[formation]``, its route finished and at least 95 % of a survey's area covered (the AUVs' safe
      areas then are about their slots at the end, docs/formations.md). With the
      safety filter, ``filter``: the AUV-steps at which it changed the control (``adjusted_steps``) and at
      which its program could not hold every constraint (``neighbours_relaxed_steps``,
      ``all_relaxed_steps``).
    - ``outcome``: ``success``, ``collision``, ``stalled`` or ``unfinished`` (:func:`outcome_of`);
      ``stalled``: the AUVs (from 0) stalled at the end, out of their safe areas; ``stall_events``: every
      stall the run had (docs/planning.md, "Stalls"): its ``auvs``, ``position_m`` (their centroid when
      last examined), ``since_s``, ``ended_s`` (None: it lasted to the end), likely ``cause`` (as last
      examined) and the ``recovery`` tried (each new one after "; then ").
    - swarm quality (SwarmLab, Soria et al. 2020), over the recorded frames: ``mean_order`` and
      ``final_order`` (the mean cosine of neighbours' velocities), ``max_close_pair_fraction`` (the
      fraction of all pairs closer than the required separation), ``min_connectivity`` and
      ``final_connectivity`` (the algebraic connectivity λ₂ of the proximity graph; None above 5,000 AUVs).
    AUVs and obstacles are numbered from 0, as everywhere in Shoal's data.
    """
    agents = raw["agents"]
    arrival = [_finite(a) for a in agents["arrival_time"]]
    clearance = agents["min_clearance"]
    has_obstacles = bool(scenario.obstacles)
    worst = int(np.argmin(clearance)) if has_obstacles else None
    i, j = raw["min_separation_pair"]
    components = raw["series"]["components"]
    deviation = raw["series"]["deviation_energy_m2"]
    arrived = sum(a is not None for a in arrival)
    inside = [bool(x) for x in agents["in_at_end"]]
    safety = safety_summary(scenario, raw)
    escape = {}
    if "escape" in raw:
        stalls, escapes = raw["escape"]["stalls"], raw["escape"]["escapes"]
        escape = {
            "stalls_detected": [int(x) for x in stalls],
            "escapes_used": [int(x) for x in escapes],
            "stalls_total": int(np.sum(stalls)),
            "escapes_total": int(np.sum(escapes)),
        }
    guidance = {}
    if raw.get("guidance") is not None:
        guidance = guidance_summary(raw["guidance"])
    acoustic = {}
    for key, counts in raw.get("acoustic", {}).items():
        acoustic[key] = [int(x) for x in counts]
        acoustic[key + "_total"] = int(np.sum(counts))
    navigation = navigation_summary(raw["navigation"]) if "navigation" in raw else {}
    formation = formation_summary(raw["formation"]) if "formation" in raw else {}
    stalls = stall_summary(raw, inside)
    out = {
        "scenario": scenario.name,
        "n_agents": len(arrival),
        "duration_s": scenario.integrator.steps * scenario.integrator.dt,
        "steps": scenario.integrator.steps,
        "all_arrived": arrived == len(arrival),
        "arrived": arrived,
        "arrival_time_s": arrival,
        "all_in_at_end": all(inside),
        "in_at_end": sum(inside),
        "pushed_out": [i for i, (a, x) in enumerate(zip(arrival, inside)) if a is not None and not x],
        "last_arrival_s": max(arrival) if arrived == len(arrival) else None,
        "min_clearance_m": _finite(clearance[worst]) if has_obstacles else None,
        "min_clearance_auv": worst,
        "min_clearance_obstacle": int(agents["min_clearance_obstacle"][worst]) if has_obstacles else None,
        "min_clearance_time_s": _finite(agents["min_clearance_time"][worst]) if has_obstacles else None,
        "clearance_per_auv": [
            {"min_m": _finite(c), "time_s": _finite(t), "obstacle": int(k) if k >= 0 else None}
            for c, t, k in zip(clearance, agents["min_clearance_time"], agents["min_clearance_obstacle"])
        ]
        if has_obstacles
        else None,
        "min_separation_m": _finite(raw["min_separation"]),
        "min_separation_pair": [int(i), int(j)] if i >= 0 else None,
        "min_separation_time_s": _finite(raw["min_separation_time"]),
        "path_length_m": [float(x) for x in agents["path_length"]],
        "control_effort_m2_s3": [float(x) for x in agents["control_effort"]],
        "max_components": int(components.max()) if len(components) else None,
        "final_components": int(components[-1]) if len(components) else None,
        "final_deviation_energy_m2": _finite(deviation[-1]) if len(deviation) else None,
        **escape,
        **guidance,
        **acoustic,
        **navigation,
        **formation,
        **safety,
        "safe": safety["collisions"] == 0,
        "success": all(inside) and safety["collisions"] == 0 and formation_done(formation),
        **stalls,
        **quality_summary(raw),
    }
    out["outcome"] = outcome_of(out)
    return out


def formation_summary(f: dict[str, Any]) -> dict[str, Any]:
    """With ``[formation]``: the slot errors ‖q_i − s_i‖ of the AUVs that keep a slot, measured at every step
    from the time every AUV was first within the tolerance of its slot (every step if never):
    ``slot_error_rms_m`` and ``slot_error_max_m``; ``formed_time_s`` (None: never); ``time_in_formation_s``
    and ``time_in_formation_fraction`` (of the run) with every AUV within ``formation_tolerance_m``;
    ``formation_finished`` (the reference point reached its last waypoint); ``reference_path_length_m``;
    ``slot_of`` (N,), each AUV's slot at the end (None: lost); ``reshapes`` (time s, shape);
    ``slot_assignments_s``, when slots were assigned."""
    steps = max(len(f["series_rms"]) - 1, 1)
    out = {
        "slot_error_rms_m": _finite(f["slot_error_rms"]),
        "slot_error_max_m": _finite(f["slot_error_max"]),
        "formed_time_s": _finite(f["formed_time"]),
        "time_in_formation_s": float(f["time_in_formation"]),
        "time_in_formation_fraction": float(f["time_in_formation"]) / (steps * float(f["dt"])),
        "formation_tolerance_m": float(f["tolerance"]),
        "formation_finished": bool(f["finished"]),
        "reference_path_length_m": float(f["reference_path_length"]),
        "slot_of": [int(k) if k >= 0 else None for k in f["slot_of"]],
        "reshapes": [[float(t), str(s)] for t, s in f["reshapes"]],
        "slot_assignments_s": [float(t) for t in f["assignments"]],
    }
    if f.get("coverage") is not None:
        out |= coverage_summary(f["coverage"])
    return out


def coverage_summary(c: dict[str, Any]) -> dict[str, Any]:
    """With a survey: ``coverage_area_m2`` (the polygon's), ``covered_m2`` and ``coverage_fraction`` (seen by some
    AUV's swath), ``gap_m2`` (not seen), ``gaps`` (connected regions not seen, cells of ``coverage_resolution_m``),
    ``largest_gap_m2``, ``overlap_m2`` and ``overlap_fraction`` (seen by more than one AUV)."""
    return {
        "coverage_area_m2": float(c["area"]),
        "covered_m2": float(c["covered"]),
        "coverage_fraction": float(c["covered"]) / float(c["area"]) if c["area"] > 0 else None,
        "gap_m2": float(c["area"] - c["covered"]),
        "gaps": int(c["gaps"]),
        "largest_gap_m2": float(c["largest_gap"]),
        "overlap_m2": float(c["overlap"]),
        "overlap_fraction": float(c["overlap"]) / float(c["area"]) if c["area"] > 0 else None,
        "coverage_resolution_m": float(c["resolution"]),
    }


def navigation_summary(nav: dict[str, Any]) -> dict[str, Any]:
    """The navigation keys of metrics.json (see :func:`summarize`) from the engine's measures."""
    mean, top, final = (np.asarray(nav[k], dtype=float) for k in ("error_mean", "error_max", "error_final"))
    agent_steps = max(1, int(nav["steps"]) * len(mean))
    return {
        "navigation_error_mean_m": float(np.mean(mean)),
        "navigation_error_max_m": float(np.max(top)),
        "navigation_error_final_m": float(np.mean(final)),
        "navigation_error_per_auv_m": {"mean": mean.tolist(), "max": top.tolist(), "final": final.tolist()},
        "navigation_bound_exceeded": float(np.sum(nav["steps_above_bound"])) / agent_steps,
        "heading_bias_rad": [float(b) for b in nav["heading_bias"]],
        "fixes_received": [int(x) for x in nav["fixes_received"]],
        "fixes_lost": [int(x) for x in nav["fixes_lost"]],
        "fixes_received_total": int(np.sum(nav["fixes_received"])),
        "fixes_lost_total": int(np.sum(nav["fixes_lost"])),
    }


def guidance_summary(plan: dict[str, Any]) -> dict[str, Any]:
    """``reachable`` and the ``guidance`` table of metrics.json from the engine's plan."""
    return {
        "reachable": bool(np.all(plan["reachable"])),
        "guidance": {
            "path_m": np.asarray(plan["path"]).tolist(),
            "path_length_m": float(plan["path_length_m"]),
            "cells": int(plan["cells"]),
            "resolution_m": float(plan["resolution_m"]),
            "clearance_m": float(plan["clearance_m"]),
            "algorithm": plan["algorithm"],
            "replans": int(plan.get("replans", 0)),
        },
    }


def unflown(scenario: Scenario, plan: dict[str, Any] | None) -> dict[str, Any]:
    """The metrics of a run that was not flown because its guidance found no way, or its current leaves
    none (``plan`` None; see :class:`shoal.errors.Unreachable`): nobody arrives, no distance was measured."""
    n = scenario.n_agents
    return {
        "scenario": scenario.name, "n_agents": n, "duration_s": 0.0, "steps": 0, "all_arrived": False, "arrived": 0,
        "all_in_at_end": False, "in_at_end": 0, "pushed_out": [],
        "arrival_time_s": [None] * n, "last_arrival_s": None, "path_length_m": [0.0] * n,
        "control_effort_m2_s3": [0.0] * n, **(guidance_summary(plan) if plan is not None else {"reachable": False}),
        "outcome": "unreachable",
    }
