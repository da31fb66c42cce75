"""The errors Shoal raises for bad input: each names the file, the key and the value."""

from __future__ import annotations

from typing import Any


class ScenarioError(ValueError):
    """A scenario (or sweep) that cannot be used: ``source``, dotted ``key``, offending ``value``, ``reason``."""

    def __init__(self, source: str, key: str | None, value: Any, reason: str):
        self.source, self.key, self.value, self.reason = source, key, value, reason
        where = source if key is None else f"{source}: {key}"
        shown = "" if value is None else f" = {value!r}"
        super().__init__(f"{where}{shown}: {reason}")

    @classmethod
    def from_validation(cls, source: str, error: Any, data: Any) -> ScenarioError:
        """The first problem of a pydantic ValidationError, with its location as a dotted key."""
        first = error.errors()[0]
        key = _dotted(first["loc"])
        reason = first["msg"]
        value = first.get("input") if first["type"] != "missing" else None
        if first["type"] == "extra_forbidden":
            reason = "unknown key"
        elif first["type"] == "value_error":
            reason = str(first["ctx"]["error"])  # without pydantic's "Value error, " prefix
        elif first["type"] in ("union_tag_invalid", "union_tag_not_found"):
            # a term or obstacle whose ``type`` is unknown or missing: name the ``type`` key, not the whole entry
            key = f"{key}.{first['ctx']['discriminator'].strip(chr(39))}"
            value = first["ctx"].get("tag")
            what, types = _unions().get(first["loc"][0], ("term", _term_types()))
            known = ", ".join(sorted(types))
            reason = f"unknown {what} type; known: {known}" if value is not None else f"missing; one of: {known}"
        return cls(source, key or None, value, reason)


def _dotted(loc: tuple[Any, ...]) -> str:
    unions = _unions()
    out = ""
    for k, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif k > 0 and isinstance(loc[k - 1], int) and part in _term_types() | unions["obstacles"][1]:
            continue  # pydantic names the union member it tried; the file has no such key
        elif k == 1 and loc[0] in ("vehicle", "current") and part in unions[loc[0]][1]:
            continue  # likewise for the single vehicle and current tables
        else:
            out += f".{part}" if out else str(part)
    return out


def _term_types() -> set[str]:
    from shoal.terms import TERM_TYPES

    return TERM_TYPES


def _unions() -> dict[str, tuple[str, set[str]]]:
    """The tagged unions outside the control law: top-level key -> (what the entry is, its types)."""
    from shoal.currents import CURRENT_TYPES
    from shoal.obstacles import OBSTACLE_TYPES
    from shoal.vehicles import VEHICLE_TYPES

    return {"obstacles": ("obstacle", OBSTACLE_TYPES), "vehicle": ("vehicle", VEHICLE_TYPES),
            "current": ("current", CURRENT_TYPES)}
