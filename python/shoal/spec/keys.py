"""Dotted keys into scenario data: ``controller.terms[0].c1_alpha``, and ``[*]`` for every element of a list."""

from __future__ import annotations

import functools
import re
from typing import Any

from shoal.errors import UnknownKey, did_you_mean

_PART = re.compile(r"([^.\[\]]+)|\[(\d+|\*)\]|(\.)")


def split(key: str) -> list[str | int]:
    """The parts of a dotted key: ``"obstacles[2].radius"`` -> ``["obstacles", 2, "radius"]`` (``"*"`` for
    a ``[*]``). Raises ValueError for a key that is empty or malformed (``a..b``, ``a[x]``, ``a[``)."""
    return list(_split(key))


@functools.lru_cache(maxsize=4096)  # a scenario's checks read the same keys at every load
def _split(key: str) -> tuple[str | int, ...]:
    parts: list[str | int] = []
    pos, dot_allowed, name_allowed = 0, False, True
    while pos < len(key):
        m = _PART.match(key, pos)
        if m is None:
            raise ValueError(f"malformed key {key!r} at character {pos + 1}")
        name, index, dot = m.groups()
        if name is not None:
            if not name_allowed:
                raise ValueError(f"malformed key {key!r}: a name must follow a '.'")
            parts.append(name)
            dot_allowed, name_allowed = True, False
        elif index is not None:
            if not parts:
                raise ValueError(f"malformed key {key!r}: an index must follow a name")
            parts.append("*" if index == "*" else int(index))
            dot_allowed, name_allowed = True, False
        else:
            if not dot_allowed:
                raise ValueError(f"malformed key {key!r}: a '.' must follow a name or an index")
            dot_allowed, name_allowed = False, True
        pos = m.end()
    if not parts or name_allowed and key.endswith("."):
        raise ValueError(f"malformed key {key!r}" if key else "empty key")
    return tuple(parts)


def _walk(data: Any, parts: list[str | int], key: str) -> Any:
    for part in parts:
        if isinstance(part, int) and not isinstance(data, list) or isinstance(part, str) and not isinstance(data, dict):
            raise KeyError(key)
        try:
            data = data[part]
        except (KeyError, IndexError, TypeError):
            raise KeyError(key) from None
    return data


def get_key(data: Any, key: str) -> Any:
    """The value at a dotted key; KeyError if absent (or malformed)."""
    try:
        parts = split(key)
    except ValueError:
        raise KeyError(key) from None
    return _walk(data, parts, key)


def set_key(data: Any, key: str, value: Any) -> None:
    """Replaces the value at an existing dotted key; KeyError if it does not exist (or is malformed)."""
    try:
        parts = split(key)
    except ValueError:
        raise KeyError(key) from None
    parent = _walk(data, parts[:-1], key)
    _walk(parent, parts[-1:], key)
    parent[parts[-1]] = value


def expand_key(data: Any, key: str) -> list[str]:
    """The concrete keys a key with ``[*]`` wildcards stands for (KeyError if a part does not exist;
    ValueError if the key is malformed)."""
    split(key)
    if "[*]" not in key:
        get_key(data, key)
        return [key]
    head, tail = key.split("[*]", 1)
    items = get_key(data, head) if head else data
    if not isinstance(items, list):
        raise KeyError(key)
    return [k for i in range(len(items)) for k in expand_key(data, f"{head}[{i}]{tail}")]


def _index_beyond(data: Any, key: str) -> str | None:
    """Where ``key`` indexes past the end of one of ``data``'s lists, how many entries that list has
    (``obstacles[7]`` of a scenario with six obstacles); else None."""
    head = ""
    for part in split(key):
        if isinstance(part, int):
            if not isinstance(data, list):
                return None
            if part >= len(data):
                last = f", {head}[0] to {head}[{len(data) - 1}]" if data else ""
                return f"{head} has {len(data)} entr{'y' if len(data) == 1 else 'ies'}{last}"
            head += f"[{part}]"
        elif part == "*" or not isinstance(data, dict) or part not in data:
            return None
        else:
            head += f".{part}" if head else part
        data = data[part]
    return None


def dotted_keys(data: Any, prefix: str = "") -> list[str]:
    """Every dotted key of ``data`` (tables and lists, and each value in them)."""
    out: list[str] = []
    pending = [(data, prefix)]
    while pending:
        value, key = pending.pop()
        if key:
            out.append(key)
        if isinstance(value, dict):
            pending.extend((v, f"{key}.{k}" if key else k) for k, v in value.items())
        elif isinstance(value, list):
            pending.extend((v, f"{key}[{i}]") for i, v in enumerate(value))
    return out


def keys_for(data: Any, key: str, source: str, value: Any, what: str = "the scenario") -> list[str]:
    """The concrete keys ``key`` stands for in ``data`` (``[*]`` expanded). Raises UnknownKey (a
    ScenarioError and a KeyError) naming ``source``, the key, ``value`` and the closest existing key
    for a key that is malformed, absent or matches nothing."""
    try:
        keys = expand_key(data, key)
    except ValueError as e:
        raise UnknownKey(source, key, value, f"no such key: {e}; a key is like integrator.dt, obstacles[0].radius or obstacles[*].radius") from None
    except KeyError:
        wildcard = re.sub(r"\[\d+\]", "[*]", key)
        known = dotted_keys(data)
        known += [re.sub(r"\[\d+\]", "[*]", k) for k in known] if wildcard != key or "[*]" in key else []
        beyond = _index_beyond(data, key)
        if beyond is not None:
            raise UnknownKey(source, key, value, f"no such key in {what}: {beyond}") from None
        raise UnknownKey(source, key, value, f"no such key in {what}", did_you_mean(key, known)) from None
    if not keys:
        raise UnknownKey(source, key, value, f"matches nothing in {what} (an empty list)")
    return keys
