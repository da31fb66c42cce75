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
            what, types = {"obstacles": ("obstacle", _obstacle_types()), "vehicle": ("vehicle", _vehicle_types())}.get(
                first["loc"][0], ("term", _term_types()))
            known = ", ".join(sorted(types))
            reason = f"unknown {what} type; known: {known}" if value is not None else f"missing; one of: {known}"
        return cls(source, key or None, value, reason)


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for k, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _term_types() | _obstacle_types() and k > 0 and isinstance(loc[k - 1], int):
            continue  # pydantic names the union member it tried; the file has no such key
        elif part in _vehicle_types() and loc[:k] == ("vehicle",):
            continue  # pydantic names the union member it tried; the file has no such key
        else:
            out += f".{part}" if out else str(part)
    return out


def _term_types() -> set[str]:
    from shoal.terms import TERM_TYPES

    return TERM_TYPES


def _obstacle_types() -> set[str]:
    from shoal.obstacles import OBSTACLE_TYPES

    return OBSTACLE_TYPES


def _vehicle_types() -> set[str]:
    from shoal.vehicles import VEHICLE_TYPES

    return VEHICLE_TYPES
