"""Safety as scenario data (``[safety]``): what a safe run keeps, and the filter that keeps it.

Each AUV has a size, its hull radius (``[vehicle] hull_radius``, m). A run is safe when no two AUVs'
centres come closer than ``separation`` (default: twice the hull radius, so the hulls never touch) and
no AUV's centre comes closer to an obstacle's surface than ``clearance`` (default: the hull radius).
Both are measured at every step, with or without ``[safety]``: ``metrics.json`` counts the collisions
(who, where, when) and a run succeeds only if every AUV is in its safe area at the end and there was none.

``[safety.filter]`` turns on the safety filter: each AUV's commanded acceleration is replaced by the
closest one that satisfies a control barrier function for every neighbour and obstacle and the
vehicle's limits (docs/safety.md). Without it the control law's accelerations are applied as they are,
bit for bit.
"""

from __future__ import annotations

import math

from pydantic import Field

from shoal.spec.model import SpecModel

#: The braking (m/s²) the filter counts on for a vehicle without an acceleration limit, which can brake
#: at any rate: a gentle one, so that the barriers act early.
DEFAULT_BRAKING = 2.0
#: How far (m) beyond the required distances an AUV looks, by default, when every AUV starts slow enough.
DEFAULT_LOOKAHEAD = 10.0
#: The angle (rad) a blocked AUV turns to its right by default: a right angle.
DEFAULT_TURN = math.pi / 2


class SafetyFilter(SpecModel):
    """The control-barrier-function filter on each AUV's commanded acceleration."""

    braking: float | None = Field(
        None, description="deceleration the barriers count on (m/s²), > 0 and ≤ the vehicle's a_max; "
        "default: the vehicle's a_max (a REMUS 100's a_ref); for a vehicle without one, 2 m/s², or what stops the "
        "fastest start within 10 m (v²/20 m) if that is more")
    gain: float = Field(1.0, description="barrier gain γ (1/s), > 0: how fast an AUV may use up its margin (ḣ ≥ −γh)")
    margin: float = Field(0.2, description="extra distance kept beyond the required separation and clearance (m), ≥ 0")
    lookahead: float | None = Field(
        None, description="how far beyond the required distances an AUV looks for neighbours and obstacles (m), > 0; "
        "default: 10 m, or v²/braking for the fastest start speed v if that is farther (so every AUV can stop "
        "within what it sees from the start); at least v_max²/braking, and no AUV goes faster than it can stop "
        "within it, √(braking·lookahead)")
    activation: float = Field(3.0, description="how far beyond the required separation the closest approach of two "
                              "AUVs' stopping paths comes before their barrier acts (m), > 0: smaller acts later and "
                              "costs less, and stays safe")
    cruise: float | None = Field(None, description="for a vehicle that swims along its heading: the largest speed "
                                 "(m/s), > 0, its command is shaped to (a governor: the law may ask less); default: the "
                                 "speed whose stopping distance, with its lag, fits the formation's lattice spacing less "
                                 "the separation kept (v²/2·braking + v·lag = d − separation − margin), none without a "
                                 "formation")
    hold: bool | None = Field(None, description="for a vehicle that swims along its heading: it comes to rest about its "
                              "goal, never faster over the ground than it can stop before the goal (it cannot hover in "
                              "a crowd), or, if it cannot rest (a REMUS 100: its fins turn it only as it moves), loiters "
                              "on its slot of one ring about the goal once within its safe area (docs/safety.md); "
                              "default: true for such a vehicle")
    turn: float | None = Field(None, description="angle (rad) in [0, π/2] by which an AUV the filter blocks (more "
                               "than half of its wanted acceleration taken away) steers to its right instead, so "
                               "that a crowd that would lock becomes a roundabout; 0: never; default: π/2 for a "
                               "point mass, 0 for a vehicle that swims along its heading (its turns are its own, and "
                               "a fleet always turning right loops)")


class Safety(SpecModel):
    """The separation and clearance a safe run keeps; absent values follow from the hull radius."""

    separation: float | None = Field(None, description="required distance between two AUVs' centres (m), > 0; "
                                     "default: twice the hull radius")
    clearance: float | None = Field(None, description="required distance from an AUV's centre to an obstacle's "
                                    "surface (m), ≥ 0; default: the hull radius")
    filter: SafetyFilter | None = Field(None, description="the safety filter; absent: off")

    def resolved(self, hull_radius: float, vehicle: dict, start_speed: float = 0.0,
                 lattice: float | None = None) -> dict:
        """The engine's form: every value given, the defaults worked out from the hull radius (m), what the
        vehicle can do (``Scenario.vehicle_capability``: its braking in m/s², None for a point mass without
        an acceleration limit, its lag, and whether it swims along its heading), the fastest AUV's speed at
        the start (m/s) and the formation's lattice spacing (m, None without a formation)."""
        out = {
            "separation": 2.0 * hull_radius if self.separation is None else self.separation,
            "clearance": hull_radius if self.clearance is None else self.clearance,
        }
        if self.filter is not None:
            braking = self.filter.braking
            if braking is None:
                # Without a vehicle limit: enough to stop the fastest start within the default lookahead.
                braking = vehicle["braking"] if vehicle["braking"] is not None else max(
                    DEFAULT_BRAKING, start_speed * start_speed / (2.0 * DEFAULT_LOOKAHEAD))
            lookahead = self.filter.lookahead
            if lookahead is None:  # a braking ≤ 0 is refused by the engine, naming it: no division by it here
                lookahead = max(DEFAULT_LOOKAHEAD, start_speed * start_speed / braking) if braking > 0 else DEFAULT_LOOKAHEAD
            torpedo = vehicle["heading"] is not None
            turn = self.filter.turn
            if turn is None:
                turn = 0.0 if torpedo else DEFAULT_TURN
            hold = torpedo if self.filter.hold is None else self.filter.hold
            cruise = self.filter.cruise
            if cruise is None and torpedo and lattice is not None and braking > 0:
                room = lattice - out["separation"] - self.filter.margin
                cruise = cruise_speed(room, braking, vehicle["lag"])
                cruise = None if cruise is None or (vehicle["v_max"] is not None and cruise >= vehicle["v_max"]) else cruise
            out["filter"] = {**self.filter.model_dump(exclude_none=True), "braking": braking, "lookahead": lookahead,
                             "turn": turn, "hold": hold}
            if cruise is not None:
                out["filter"]["cruise"] = cruise
        return out


def cruise_speed(room: float, braking: float, lag: float) -> float | None:
    """The speed v (m/s) whose stopping distance with a lag, v·lag + v²/(2·braking), is `room` (m); None
    when there is no room."""
    if room <= 0.0:
        return None
    return braking * (math.sqrt(lag * lag + 2.0 * room / braking) - lag)
