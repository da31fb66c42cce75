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
        if first["type"] == "extra_forbidden":
            reason = "unknown key"
        return cls(source, key or None, first.get("input") if first["type"] != "missing" else None, reason)


def _dotted(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        elif part in _term_types():
            continue  # pydantic names the union member it tried; the file has no such key
        else:
            out += f".{part}" if out else str(part)
    return out


def _term_types() -> set[str]:
    from shoal.terms import TERM_TYPES

    return TERM_TYPES
