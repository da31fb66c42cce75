"""Where scenarios and sweeps come from: a built-in by name, or a TOML file by path.

The rule (:func:`builtin_path`): a name given as text with no suffix and no folder separator that a
built-in has is that built-in, even when a file of that name is in the working folder; anything else is a
file path. A file named like a built-in is read when written as a path: ``./paper``.
"""

from __future__ import annotations

import os
import re
import sys
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from shoal.errors import ScenarioError, did_you_mean
from shoal.spec.limits import MAX_FILE_BYTES, MAX_INTEGER, check_text

#: The built-in scenarios' folder: one TOML file each (and the data files they read).
SCENARIOS_DIR = Path(__file__).parent / "scenarios"


def builtin_names(builtin_dir: Path) -> list[str]:
    return sorted(p.stem for p in builtin_dir.glob("*.toml"))


def _is_file(path: Path) -> bool:
    try:
        return path.is_file()
    except (OSError, ValueError):  # a NUL in the name, a name too long for the file system
        return False


def _not_a_file(path: Path, kind: str) -> str:
    """Why ``path``, which is not a regular file, cannot be read as a ``kind``."""
    try:
        if path.is_dir():
            return "is a folder, not a file"
        if os.path.lexists(path):
            if path.is_symlink() and not path.exists():
                os.stat(path)  # raises: a loop of links, or a link to nothing
            return "is not a regular file (a device, a pipe or a socket)"
    except FileNotFoundError:
        return f"is a symbolic link to {os.readlink(path)!r}, which does not exist"
    except OSError as e:
        return f"cannot be read: {e.strerror or e}"
    except ValueError:  # as in _is_file
        pass
    return f"no such file or built-in {kind}"


def builtin_path(source: str | Path, builtin_dir: Path) -> Path | None:
    """The built-in file ``source`` names by the module's rule, or None if it names a file path."""
    if isinstance(source, Path) or "/" in source or os.sep in source or Path(source).suffix:
        return None
    path = builtin_dir / f"{source}.toml"
    return path if _is_file(path) else None


def shadowed_file(source: str | Path, builtin_dir: Path) -> Path | None:
    """A file in the working folder named exactly like the built-in ``source`` names (which is read
    instead: see the module's rule); None if there is none."""
    if builtin_path(source, builtin_dir) is None:
        return None
    return Path(source) if os.path.lexists(source) else None


def read_toml(source: str | Path, builtin_dir: Path, kind: str) -> tuple[Path, str, dict[str, Any]]:
    """(path, text, data) of a built-in ``kind`` by name (a file in ``builtin_dir``) or of a TOML file by
    path. Raises ScenarioError naming the source when there is no such file (with the built-in name
    probably meant), it cannot be read, is larger than shoal.spec.limits.MAX_FILE_BYTES, is not UTF-8
    or is not valid TOML, or when ``source`` is not text or a path at all (a mapping is read by the
    ``from_dict`` of the scenario or sweep)."""
    if not isinstance(source, str | os.PathLike):
        hint = f"; a mapping is read by {kind.capitalize()}.from_dict" if isinstance(source, Mapping) else ""
        raise ScenarioError("command line", None, source,
                            f"a {kind} is loaded from a built-in name or a file path, not a value of type {type(source).__name__}{hint}")
    check_text("command line", kind, str(source), what="the name")
    path = builtin_path(source, builtin_dir) or Path(source)
    if not _is_file(path):
        names = builtin_names(builtin_dir)
        why = _not_a_file(path, kind)
        listed = f" (built-ins: {', '.join(names)})" if why.startswith("no such") else ""
        raise ScenarioError(str(source), None, None, f"{why}{listed}",
                            did_you_mean(source, names) if not path.suffix else None)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ScenarioError(str(path), None, f"{size:,} bytes", f"is larger than a {kind} file may be ({MAX_FILE_BYTES:,} bytes)")
        text = path.read_bytes().decode("utf-8")
    except OSError as e:
        raise ScenarioError(str(path), None, None, f"cannot be read: {e.strerror or e}") from None
    except UnicodeDecodeError as e:
        line = e.object[: e.start].count(b"\n") + 1
        raise ScenarioError(str(path), None, None, f"is not UTF-8 text (byte {e.object[e.start]:#04x} on line {line})") from None
    try:
        return path, text, tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(str(path), None, None, f"not valid TOML: {e}") from None
    except RecursionError:
        raise ScenarioError(str(path), None, None, "not valid TOML for Shoal: nested too deeply") from None
    except ValueError as e:  # tomllib's own conversions: an integer literal too long to convert
        raise too_long_integer(str(path), text, e) from None


def too_long_integer(source: str, text: str, error: ValueError) -> ScenarioError:
    """The error of TOML ``text`` that tomllib could not convert (``error``: an integer literal of more
    digits than Python converts, ``sys.get_int_max_str_digits``), naming its line and the key written
    on it."""
    limit = sys.get_int_max_str_digits()
    for m in re.finditer(r"[0-9][0-9_]*", text):
        if limit and m.end() - m.start() > limit and sum(c.isdigit() for c in m.group()) > limit:
            line = text.count("\n", 0, m.start()) + 1
            head, equals, _ = text[text.rfind("\n", 0, m.start()) + 1 : m.start()].partition("=")
            return ScenarioError(source, (head.strip().strip('"') or None) if equals else None,
                                 f"an integer of more than {limit:,} digits (line {line})",
                                 f"is beyond the largest whole number Shoal takes (±{MAX_INTEGER})")
    return ScenarioError(source, None, None, f"not valid TOML for Shoal: {error}")
