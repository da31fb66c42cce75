"""The one base of every table of a scenario (and of a sweep file), and pydantic's validation errors
read as Shoal's: a dotted key, the value, the reason and the name probably meant."""

from __future__ import annotations

from typing import Annotated, Any, ClassVar, Union

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from shoal.errors import ScenarioError, did_you_mean


class SpecModel(BaseModel):
    """Unknown keys are refused, NaN and infinity too; types are strict (``true`` or ``"0.02"`` is not a
    number: only a whole number becomes a real one); and a model never changes once validated (a changed
    scenario is a new one: ``Scenario.with_changes``)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, populate_by_name=True, strict=True)

    #: What keys a table of this kind takes, for error messages; None: its required and optional fields.
    KEYS: ClassVar[str | None] = None

    @classmethod
    def keys_text(cls) -> str:
        """The keys this table takes, in words: "centre, radius; optional: velocity, waypoints"."""
        if cls.KEYS is not None:
            return cls.KEYS
        fields = [(f.alias or name, f.is_required()) for name, f in cls.model_fields.items() if name != "type"]
        required = [name for name, needed in fields if needed]
        optional = [name for name, needed in fields if not needed]
        text = ", ".join(required) or "no required key"
        if optional:
            text += (f"; optional: {', '.join(optional)}" if len(optional) <= 10
                     else f"; {len(optional)} optional keys (shoal show prints them)")
        return text


#: The tagged unions of a scenario, by the top-level key they appear under: (what an entry is, its classes by
#: type).
UNIONS: dict[str, tuple[str, dict[str, type[SpecModel]]]] = {}


def tagged_union(key: str, what: str, *classes: type[SpecModel], default: str | None = None) -> Any:
    """The union of ``classes`` told apart by their ``type``, registered as the ``what`` of top-level key
    ``key`` (for error messages); with ``default``, a table without ``type`` is of that type."""
    UNIONS[key] = (what, {cls.model_fields["type"].default: cls for cls in classes})
    union = Annotated[Union[classes], Field(discriminator="type")]
    if default is None:
        return union
    return Annotated[union, BeforeValidator(lambda v: {"type": default, **v} if isinstance(v, dict) and "type" not in v
                                            else v)]


def validation_error(source: str, error: ValidationError) -> ScenarioError:
    """The problem of a pydantic ValidationError most worth reading, with its location as a dotted key and,
    for a misspelt key, the name probably meant (a required key reported missing beside an unknown key
    close to it is reported as that unknown key: the typo is what the file has)."""
    errors = error.errors()
    first = _typo(errors) or _of_another_member(errors) or errors[0]
    loc = first["loc"]
    key = _dotted(loc)
    reason = first["msg"]
    value = first.get("input") if first["type"] != "missing" else None
    suggestion = None
    if first["type"] == "extra_forbidden":
        reason = "unknown key"
        member = _member(loc)
        takers = [] if member is None else _takers(loc, member)
        if takers:
            reason = (f"unknown key for a {member[1]} {member[0]} (a {' or a '.join(takers)} takes it: "
                      f"type = \"{takers[0]}\")")
        missing = [e["loc"][-1] for e in errors if e["type"] == "missing" and e["loc"][:-1] == loc[:-1]]
        suggestion = did_you_mean(loc[-1], missing, cutoff=0.6) or did_you_mean(loc[-1], _known_keys())
    elif first["type"] == "missing":
        reason = "missing (a required key)"
    elif first["type"] == "value_error":
        reason = str(first["ctx"]["error"])  # without pydantic's "Value error, " prefix
    elif first["type"] in ("union_tag_invalid", "union_tag_not_found"):
        # a term or obstacle whose ``type`` is unknown or missing: name the ``type`` key, not the whole entry
        key = f"{key}.{first['ctx']['discriminator'].strip(chr(39))}"
        value = first["ctx"].get("tag")
        what, types = UNIONS.get(str(loc[0]), UNIONS["controller"])
        known = ", ".join(sorted(types))
        reason = f"unknown {what} type; known: {known}" if value is not None else f"missing; one of: {known}"
        suggestion = did_you_mean(value, types) if value is not None else None
    elif first["type"] == "literal_error" and "expected" in first.get("ctx", {}):
        suggestion = did_you_mean(value, [v.strip(" '") for v in first["ctx"]["expected"].replace(" or ", ",").split(",")])
    member = _member(loc)
    if member is not None and first["type"] not in ("union_tag_invalid", "union_tag_not_found"):
        what, tag, cls = member
        reason += f"; a {tag} {what} takes {cls.keys_text()}"
    return ScenarioError(source, key or None, value, reason, suggestion)


def _takers(loc: tuple[Any, ...], member: tuple[str, str, type[SpecModel]]) -> list[str]:
    """The other types of the member's union that have the key at ``loc``."""
    key = loc[-1]
    return [tag for tag, cls in UNIONS[str(loc[0])][1].items() if tag != member[1]
            and any(key in (name, f.alias) for name, f in cls.model_fields.items())]


def _of_another_member(errors: list[dict[str, Any]]) -> dict[str, Any] | None:
    """An unknown key of a union's member that another member of the union takes (a disc with a box's
    ``size``: most likely the type is what is wrong), if any."""
    for e in errors:
        member = _member(e["loc"]) if e["type"] == "extra_forbidden" else None
        if member is not None and _takers(e["loc"], member):
            return e
    return None


def _member(loc: tuple[Any, ...]) -> tuple[str, str, type[SpecModel]] | None:
    """(what, type, class) of the member of a tagged union an error location is in (``obstacles, 0, box,
    min``: a box obstacle), if any."""
    union = UNIONS.get(str(loc[0])) if loc else None
    for k, part in enumerate(loc[1:], start=1):
        if union is not None and part in union[1] and (isinstance(loc[k - 1], int) or loc[k - 1] in UNIONS):
            return union[0], str(part), union[1][part]
    return None


def _typo(errors: list[dict[str, Any]]) -> dict[str, Any] | None:
    """An unknown key beside a missing required key of the same table that it is close to, if any."""
    for extra in (e for e in errors if e["type"] == "extra_forbidden"):
        missing = [e["loc"][-1] for e in errors if e["type"] == "missing" and e["loc"][:-1] == extra["loc"][:-1]]
        if did_you_mean(extra["loc"][-1], missing, cutoff=0.6):
            return extra
    return None


def _known_keys() -> set[str]:
    """Every key any table of a scenario or sweep file has (names and aliases): what a misspelt key is
    compared with."""
    keys: set[str] = set()
    pending = list(SpecModel.__subclasses__())
    while pending:
        model = pending.pop()
        pending.extend(model.__subclasses__())
        for name, field in model.model_fields.items():
            keys.add(field.alias or name)
    return keys


def _dotted(loc: tuple[Any, ...]) -> str:
    tags = set().union(*(types for _, types in UNIONS.values()))
    out = ""
    for k, part in enumerate(loc):
        if isinstance(part, int):
            out += f"[{part}]"
        elif k > 0 and part in tags and (isinstance(loc[k - 1], int) or loc[k - 1] in UNIONS):
            continue  # pydantic names the union member it tried; the file has no such key
        else:
            out += f".{part}" if out else str(part)
    return out
