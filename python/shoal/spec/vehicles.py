"""Vehicle models as scenario data (``[vehicle] type = "..."``): how the commanded acceleration moves an AUV.

- ``double_integrator`` (the default, the paper's point mass q̇ = p, ṗ = u), with an optional speed limit
  ``v_max`` and acceleration limit ``a_max``: a longer command or velocity is shortened, its direction kept.
- ``surge_yaw``: a torpedo-shaped AUV (surge-yaw-heave in 3-D). It swims along its heading at a surge speed
  in [0, v_max] (never backwards), turns at most ``turn_rate_max``, changes its surge speed (and, in 3-D,
  its vertical speed) at most ``a_max`` and, in 3-D, climbs or dives at most ``depth_rate_max``. Each step
  it aims at the velocity the double integrator would reach, p + u·dt: it turns toward that velocity's
  horizontal direction, then sets its surge speed toward its component along the new heading and its
  vertical speed toward its vertical component, each within its limits. It starts heading along its
  initial horizontal velocity (toward the target if that is zero), which must be within its limits.
- ``remus100``: the REMUS 100 AUV in six degrees of freedom (Prestero's coefficients in Fossen's form)
  with guidance and autopilots that turn the command into revolutions and fin angles. Its parameters and
  their sources are in ``remus100.toml`` beside this file; a scenario's ``[vehicle]`` table may set any of
  them by name (``n_max = 1400.0``), the others keep the file's values.

docs/vehicles.md explains the models; the engine checks the ranges and names the key.
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, create_model

from shoal.spec.model import SpecModel, tagged_union


#: The hull radius (m) of a vehicle that does not state one: the bounding sphere of a REMUS 100-class AUV
#: (1.6 m long). An assumption: the paper gives no size.
DEFAULT_HULL_RADIUS = 0.8

_HULL = "radius of the sphere that bounds the hull (m), > 0: the vehicle's size for collisions"


class DoubleIntegrator(SpecModel):
    """The paper's point mass, optionally limited."""

    type: Literal["double_integrator"] = "double_integrator"
    v_max: float | None = Field(
        None, description="speed limit ‖p‖ ≤ v_max (m/s), > 0, or none; the same as integrator.v_max (give one)"
    )
    a_max: float | None = Field(None, description="acceleration limit ‖u‖ ≤ a_max (m/s²), > 0, or none")
    hull_radius: float = Field(DEFAULT_HULL_RADIUS, gt=0, description=_HULL)


class SurgeYaw(SpecModel):
    """A surge-yaw AUV (surge-yaw-heave in 3-D)."""

    type: Literal["surge_yaw"] = "surge_yaw"
    v_max: float = Field(description="maximum surge speed (m/s), > 0; the surge speed stays in [0, v_max]")
    a_max: float = Field(description="maximum surge acceleration, and vertical acceleration in 3-D (m/s²), > 0")
    turn_rate_max: float = Field(description="maximum turn rate |ψ̇| (rad/s), > 0")
    depth_rate_max: float | None = Field(None, description="maximum depth rate |ż| (m/s), > 0; 3-D only, needed there")
    hull_radius: float = Field(DEFAULT_HULL_RADIUS, gt=0, description=_HULL)


REMUS100_FILE = Path(__file__).with_name("remus100.toml")

#: How a range in remus100.toml reads as a pydantic constraint.
_RANGES: dict[str, dict[str, float]] = {"any": {}, "> 0": {"gt": 0.0}, ">= 0": {"ge": 0.0}, "< 0": {"lt": 0.0},
                                        "<= 0": {"le": 0.0}}


def remus100_parameters() -> dict[str, dict[str, Any]]:
    """Every parameter of remus100.toml by name: value, unit, range, source, meaning and its section."""
    data = tomllib.loads(REMUS100_FILE.read_text(encoding="utf-8"))
    return {name: {**entry, "section": section} for section, entries in data.items() for name, entry in entries.items()}


def _remus100_model() -> type[SpecModel]:
    fields: dict[str, Any] = {"type": (Literal["remus100"], "remus100")}
    for name, e in remus100_parameters().items():
        rule = "" if e["range"] == "any" else f", {e['range']}"
        description = f"{e['meaning']} ({e['unit']}{rule}); {e['section']}; source: {e['source']}"
        fields[name] = (float, Field(float(e["value"]), description=description, **_RANGES[e["range"]]))
    fields["hull_radius"] = (float, Field(DEFAULT_HULL_RADIUS, gt=0, description=_HULL))
    model = create_model("Remus100", __base__=SpecModel, **fields)
    model.__doc__ = (
        "The REMUS 100 in six degrees of freedom (Prestero 2001 in Fossen's form), with its autopilots; every "
        "parameter defaults to remus100.toml."
    )
    model.__module__ = __name__
    return model


Remus100 = _remus100_model()

Vehicle = tagged_union("vehicle", "vehicle", DoubleIntegrator, SurgeYaw, Remus100, default="double_integrator")
