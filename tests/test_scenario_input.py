"""Bad scenario files: each gives one clear error naming the file, the key and the value, and writes nothing.

Every bad file is a built-in (``paper.toml``) with one edit, so that each test shows exactly one problem.
The same files are checked through ``Scenario.load`` and through the command line (``run``, ``validate``).
"""

from __future__ import annotations

import copy
import math
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
import tomli_w
import tomlkit

from shoal import Scenario, ScenarioError, builtin_names
from shoal.cli import BAD_INPUT, main
from shoal.spec.keys import get_key, set_key
from shoal.spec.scenario import BUILTIN_DIR

PAPER_TEXT = (BUILTIN_DIR / "paper.toml").read_text(encoding="utf-8")
PAPER = tomllib.loads(PAPER_TEXT)


def explicit_positions(data: dict[str, Any]) -> None:
    """Replaces the paper's grid by the same ten positions, listed (so that one of them can be edited)."""
    grid = data["agents"].pop("grid")
    data["provenance"].pop("agents.grid")  # a provenance names a key the file has
    ox, oy = grid["origin"]
    data["agents"]["positions"] = [
        [ox + grid["spacing"] * (i % grid["columns"]), oy + grid["spacing"] * (i // grid["columns"])]
        for i in range(grid["count"])
    ]


def set_position(i: int, value: list[float]) -> Callable[[dict[str, Any]], None]:
    def edit(data: dict[str, Any]) -> None:
        explicit_positions(data)
        data["agents"]["positions"][i] = value

    return edit


def prune_provenance(data: dict[str, Any]) -> None:
    """Drops the provenance of keys an edit removed (a provenance must name a key the file has)."""
    for key in list(data.get("provenance", {})):
        try:
            get_key(data, key)
        except KeyError:
            del data["provenance"][key]


def no_agents(data: dict[str, Any]) -> None:
    del data["agents"]["grid"]
    data["agents"]["positions"] = []


@dataclass
class Bad:
    """One bad file: an edit of paper.toml (of its data, or of its text), the key blamed and the value shown."""

    id: str
    key: str
    value: Any
    edit: Callable[[dict[str, Any]], None] | None = None
    text: Callable[[str], str] | None = None

    def write(self, directory: Path) -> Path:
        if self.text is not None:
            content = self.text(PAPER_TEXT)
            assert content != PAPER_TEXT, "the text edit did not apply"
        else:
            data = copy.deepcopy(PAPER)
            self.edit(data)
            prune_provenance(data)
            content = tomli_w.dumps(data)
        path = directory / f"bad-{self.id}.toml"
        path.write_text(content, encoding="utf-8")
        return path


def _replace(old: str, new: str) -> Callable[[str], str]:
    return lambda text: text.replace(old, new, 1)


GRID = PAPER["agents"]["grid"]

BAD = [
    # unknown keys, at every level
    Bad("unknown-top-level", "colour", "red", edit=lambda d: d.update(colour="red")),
    Bad("unknown-in-integrator", "integrator.dtt", 0.1, edit=lambda d: d["integrator"].update(dtt=0.1)),
    Bad("unknown-in-term", "controller.terms[2].k_vv", 3.0,
        edit=lambda d: d["controller"]["terms"][2].update(k_vv=3.0)),
    # a top-level key that happens to be a term type's name is still named
    Bad("unknown-top-level-term-name", "damping", 1.0, edit=lambda d: d.update(damping=1.0)),
    # wrong types
    Bad("string-for-number", "integrator.dt", "fast", edit=lambda d: d["integrator"].update(dt="fast")),
    Bad("string-for-term-number", "controller.terms[0].d", "seven",
        edit=lambda d: d["controller"]["terms"][0].update(d="seven")),
    # ranges (checked by the engine, reported with the file's own value)
    Bad("negative-obstacle-radius", "obstacles[2].radius", -3.0, edit=lambda d: d["obstacles"][2].update(radius=-3.0)),
    Bad("zero-time-step", "integrator.dt", 0.0, edit=lambda d: d["integrator"].update(dt=0.0)),
    Bad("negative-time-step", "integrator.dt", -0.02, edit=lambda d: d["integrator"].update(dt=-0.02)),
    Bad("d-above-r", "controller.terms[0].d", 9.0, edit=lambda d: d["controller"]["terms"][0].update(d=9.0)),
    Bad("d-equal-r", "controller.terms[0].d", 8.4, edit=lambda d: d["controller"]["terms"][0].update(d=8.4)),
    # NaN, as TOML's `nan`
    Bad("nan-term-parameter", "controller.terms[0].c1_alpha", math.nan,
        text=_replace("c1_alpha = 0.5", "c1_alpha = nan")),
    Bad("nan-position", "agents.positions[3][1]", math.nan, edit=set_position(3, [31.0, math.nan])),
    Bad("nan-obstacle-centre", "obstacles[1].centre[0]", math.nan,
        text=_replace("centre = [100.0, 100.0]", "centre = [nan, 100.0]")),
    # the initial state
    Bad("start-inside-obstacle", "agents.positions[3]", [100.0, 101.0], edit=set_position(3, [100.0, 101.0])),
    # a start the file does not list is blamed on the grid that places it, naming the AUV
    Bad("grid-agent-inside-obstacle", "agents.grid", GRID,
        edit=lambda d: d["obstacles"][0].update(centre=[24.0, 10.0])),
    Bad("no-agents", "agents.positions", [], edit=no_agents),
    Bad("position-three-coordinates", "agents.positions[3]", [31.0, 10.0, 0.0],
        edit=set_position(3, [31.0, 10.0, 0.0])),
    Bad("position-one-coordinate", "agents.positions[3]", [31.0], edit=set_position(3, [31.0])),
    # the control law
    Bad("unknown-term-type", "controller.terms[1].type", "magnetic",
        edit=lambda d: d["controller"]["terms"][1].update(type="magnetic")),
    # obstacle shapes and motion
    Bad("box-min-not-below-max", "obstacles[0].max", [85.0, 95.0],
        edit=lambda d: d["obstacles"].__setitem__(0, {"type": "box", "min": [75.0, 95.0], "max": [85.0, 95.0]})),
    Bad("polygon-two-vertices", "obstacles[0].vertices", [[75.0, 95.0], [85.0, 95.0]],
        edit=lambda d: d["obstacles"].__setitem__(0, {"type": "polygon", "vertices": [[75.0, 95.0], [85.0, 95.0]]})),
    Bad("polygon-self-intersecting", "obstacles[0].vertices", [[70.0, 90.0], [90.0, 110.0], [90.0, 90.0], [70.0, 110.0]],
        edit=lambda d: d["obstacles"].__setitem__(0, {"type": "polygon", "vertices": [
            [70.0, 90.0], [90.0, 110.0], [90.0, 90.0], [70.0, 110.0]]})),
    Bad("polygon-zero-scale", "obstacles[0].scale", 0.0,
        edit=lambda d: d["obstacles"].__setitem__(0, {"type": "polygon", "scale": 0.0, "vertices": [
            [70.0, 90.0], [90.0, 90.0], [80.0, 110.0]]})),
    Bad("wall-negative-thickness", "obstacles[0].thickness", -1.0,
        edit=lambda d: d["obstacles"].__setitem__(0, {"type": "wall", "points": [[70.0, 90.0], [90.0, 90.0]],
                                                      "thickness": -1.0})),
    Bad("seabed-in-2d", "obstacles[0].type", "seabed",
        edit=lambda d: d["obstacles"].__setitem__(0, {"type": "seabed", "depth": 40.0})),
    Bad("unknown-obstacle-type", "obstacles[0].type", "blob", edit=lambda d: d["obstacles"][0].update(type="blob")),
    Bad("unknown-obstacle-key", "obstacles[0].colour", "red", edit=lambda d: d["obstacles"][0].update(colour="red")),
    Bad("waypoints-not-increasing", "obstacles[0].waypoints[1]", [0.0, 85.0, 100.0],
        edit=lambda d: d["obstacles"][0].update(waypoints=[[0.0, 80.0, 100.0], [0.0, 85.0, 100.0]])),
    Bad("waypoint-missing-time", "obstacles[0].waypoints[0]", [80.0, 100.0],
        edit=lambda d: d["obstacles"][0].update(waypoints=[[80.0, 100.0]])),
    Bad("velocity-three-coordinates", "obstacles[0].velocity", [1.0, 0.0, 0.0],
        edit=lambda d: d["obstacles"][0].update(velocity=[1.0, 0.0, 0.0])),
    Bad("velocity-and-waypoints", "obstacles[0].waypoints", [[0.0, 80.0, 100.0]],
        edit=lambda d: d["obstacles"][0].update(velocity=[1.0, 0.0], waypoints=[[0.0, 80.0, 100.0]])),
    Bad("grid-agent-inside-box", "agents.grid", GRID,
        edit=lambda d: d["obstacles"].__setitem__(0, {"type": "box", "min": [20.0, 5.0], "max": [30.0, 12.0]})),
    Bad("moving-obstacle-over-a-start", "agents.grid", GRID,
        edit=lambda d: d["obstacles"][0].update(waypoints=[[0.0, 10.0, 12.0], [5.0, 80.0, 100.0]])),
    # vehicles
    Bad("negative-turn-rate", "vehicle.turn_rate_max", -0.3,
        edit=lambda d: d.update(vehicle={"type": "surge_yaw", "v_max": 20.0, "a_max": 1.0, "turn_rate_max": -0.3})),
    Bad("depth-rate-in-2d", "vehicle.depth_rate_max", 1.0,
        edit=lambda d: d.update(vehicle={"type": "surge_yaw", "v_max": 20.0, "a_max": 1.0, "turn_rate_max": 0.3,
                                         "depth_rate_max": 1.0})),
    Bad("start-faster-than-the-vehicle", "agents.velocities[0]", [16.509, 9.138],
        edit=lambda d: d.update(vehicle={"type": "surge_yaw", "v_max": 3.0, "a_max": 1.0, "turn_rate_max": 0.3})),
    Bad("unknown-vehicle-type", "vehicle.type", "hovercraft", edit=lambda d: d.update(vehicle={"type": "hovercraft"})),
    Bad("negative-acceleration-limit", "vehicle.a_max", -1.0,
        edit=lambda d: d.update(vehicle={"type": "double_integrator", "a_max": -1.0})),
    Bad("speed-limit-given-twice", "vehicle.v_max", 5.0,
        edit=lambda d: (d["integrator"].update(v_max=5.0), d.update(vehicle={"type": "double_integrator", "v_max": 5.0}))),
    # a name that cannot be a run folder (it would replace --out itself, or write outside it)
    Bad("empty-name", "name", "", edit=lambda d: d.update(name="")),
    Bad("name-with-slash", "name", "../escaped", edit=lambda d: d.update(name="../escaped")),
]


def same(a: Any, b: Any) -> bool:
    """Equality that counts NaN as equal to NaN."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


@pytest.fixture(params=BAD, ids=[b.id for b in BAD])
def bad(request, tmp_path) -> tuple[Bad, Path]:
    return request.param, request.param.write(tmp_path)


# ---- Scenario.load ------------------------------------------------------------------------------------------


def test_the_unedited_file_is_good(tmp_path):
    path = tmp_path / "paper.toml"
    path.write_text(tomli_w.dumps(PAPER), encoding="utf-8")
    assert Scenario.load(path) == Scenario.load("paper")


def test_load_names_file_key_and_value(bad):
    case, path = bad
    with pytest.raises(ScenarioError) as info:
        Scenario.load(path)
    error = info.value
    assert error.source == str(path)
    assert error.key == case.key
    assert same(error.value, case.value), f"value {error.value!r}, expected {case.value!r}"
    message = str(error)
    assert str(path) in message
    assert case.key in message
    assert repr(case.value) in message
    assert error.reason and error.reason in message


def test_error_key_points_into_the_file(bad):
    """The blamed key exists in the file as written (a grid agent's start is blamed on the grid)."""
    case, path = bad
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    assert same(get_key(data, case.key), case.value)


@pytest.mark.parametrize("edit, auv", [(lambda d: d["obstacles"][0].update(centre=[24.0, 10.0]), 2),
                                       (lambda d: d["agents"].update(position_jitter=40.0), None)])
def test_a_start_the_file_does_not_list_names_the_auv_and_what_placed_it(edit, auv):
    data = copy.deepcopy(PAPER)
    edit(data)
    try:
        Scenario.from_dict(data, source="f.toml")
    except ScenarioError as e:
        assert e.key in ("agents.grid", "agents.position_jitter")
        assert get_key(data, e.key) == e.value  # a key the file has, with its value
        assert "AUV " in e.reason and "starts at" in e.reason
        if auv is not None:
            assert e.key == "agents.grid" and f"AUV {auv} " in e.reason
    else:
        assert auv is None  # the jitter happened to place every AUV clear of the obstacles


@pytest.mark.parametrize("command", ["run", "validate"])
def test_cli_reports_bad_input_and_writes_nothing(bad, command, tmp_path, capsys):
    case, path = bad
    out = tmp_path / "out"
    argv = ["run", str(path), "--out", str(out)] if command == "run" else ["validate", str(path)]
    assert main(argv) == BAD_INPUT
    captured = capsys.readouterr()
    assert str(path) in captured.err
    assert case.key in captured.err
    assert repr(case.value) in captured.err
    assert "Traceback" not in captured.err
    assert not out.exists()


def test_cli_checks_every_input_before_running_any(tmp_path, capsys):
    path = BAD[0].write(tmp_path)
    out = tmp_path / "out"
    assert main(["run", "paper", str(path), "--out", str(out), "--no-figures"]) == BAD_INPUT
    assert str(path) in capsys.readouterr().err
    assert not out.exists()


def test_cli_validate_stops_at_the_bad_file(tmp_path, capsys):
    good = tmp_path / "good.toml"
    good.write_text(PAPER_TEXT, encoding="utf-8")
    path = BAD[0].write(tmp_path)
    assert main(["validate", str(good), str(path)]) == BAD_INPUT
    captured = capsys.readouterr()
    assert "ok" in captured.out and str(good) in captured.out
    assert str(path) in captured.err and BAD[0].key in captured.err


def test_two_scenarios_with_one_name_are_refused(tmp_path, capsys):
    path = tmp_path / "copy.toml"
    path.write_text(PAPER_TEXT, encoding="utf-8")
    out = tmp_path / "out"
    assert main(["run", "paper", str(path), "--out", str(out), "--no-figures"]) == BAD_INPUT
    assert "name" in capsys.readouterr().err
    assert not out.exists()


def test_long_paths_are_not_wrapped_on_stderr(tmp_path, capsys):
    """Errors are one line whatever the console width, so that the path and the key can be found in a log."""
    deep = tmp_path / ("a-rather-long-folder-name-" * 3) / "and-another-long-one"
    deep.mkdir(parents=True)
    path = Bad("x", "", None, edit=lambda d: d["controller"]["terms"][1].update(type="magnetic")).write(deep)
    assert main(["validate", str(path)]) == BAD_INPUT
    err = capsys.readouterr().err
    assert str(path) in err
    assert "controller.terms[1].type" in err


# ---- files that are not scenarios at all ---------------------------------------------------------------------


def test_unknown_builtin_name(tmp_path, capsys):
    with pytest.raises(ScenarioError) as info:
        Scenario.load("no-such-scenario")
    error = info.value
    assert error.source == "no-such-scenario"
    assert error.key is None
    assert "no-such-scenario" in str(error)
    for name in builtin_names():  # the message lists what would have worked
        assert name in str(error)

    out = tmp_path / "out"
    assert main(["run", "no-such-scenario", "--out", str(out)]) == BAD_INPUT
    assert "no-such-scenario" in capsys.readouterr().err
    assert not out.exists()
    assert main(["validate", "no-such-scenario"]) == BAD_INPUT
    assert "no-such-scenario" in capsys.readouterr().err


def test_missing_file(tmp_path, capsys):
    path = tmp_path / "missing.toml"
    with pytest.raises(ScenarioError) as info:
        Scenario.load(path)
    assert info.value.source == str(path)
    assert main(["validate", str(path)]) == BAD_INPUT
    assert str(path) in capsys.readouterr().err


def test_invalid_toml_syntax(tmp_path, capsys):
    path = tmp_path / "broken.toml"
    path.write_text(PAPER_TEXT.replace("dt = 0.02", "dt = = 0.02", 1), encoding="utf-8")
    with pytest.raises(ScenarioError) as info:
        Scenario.load(path)
    error = info.value
    assert error.source == str(path)
    assert error.key is None
    assert "not valid TOML" in str(error)
    assert "line 10" in str(error)  # where the problem is

    out = tmp_path / "out"
    assert main(["run", str(path), "--out", str(out)]) == BAD_INPUT
    err = capsys.readouterr().err
    assert str(path) in err and "line 10" in err
    assert not out.exists()
    assert main(["validate", str(path)]) == BAD_INPUT
    assert str(path) in capsys.readouterr().err


# ---- with_changes -----------------------------------------------------------------------------------------


def test_with_changes_changes_exactly_that_value():
    paper = Scenario.load("paper")
    changed = paper.with_changes(**{"obstacles[0].radius": 7.0})
    assert changed.obstacles[0].radius == 7.0
    assert paper.obstacles[0].radius == 5.0  # the original is untouched
    expected = paper.to_dict()
    set_key(expected, "obstacles[0].radius", 7.0)
    assert changed.to_dict() == expected


def test_with_changes_of_several_keys():
    changed = Scenario.load("paper").with_changes(
        **{"controller.terms[0].c1_alpha": 0.25, "integrator.duration": 10.0, "target.position": [250.0, 280.0]}
    )
    assert changed.controller.terms[0].c1_alpha == 0.25
    assert changed.integrator.steps == 500
    assert changed.target.position == [250.0, 280.0]


@pytest.mark.parametrize(
    "key", ["obstacles[9].radius", "obstacles[0].radious", "integrator.nope", "controller.terms[0].zeta", "colour"]
)
def test_with_changes_of_a_missing_key_raises_key_error(key):
    with pytest.raises(KeyError) as info:
        Scenario.load("paper").with_changes(**{key: 1.0})
    assert key in str(info.value)


def test_with_changes_to_a_bad_value_raises_scenario_error():
    with pytest.raises(ScenarioError) as info:
        Scenario.load("paper").with_changes(**{"obstacles[0].radius": -1.0})
    assert info.value.key == "obstacles[0].radius"
    assert info.value.value == -1.0


# ---- TOML out -----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", builtin_names())
def test_toml_round_trip(name):
    scenario = Scenario.load(name)
    assert Scenario.from_dict(tomllib.loads(scenario.to_toml())) == scenario


def test_toml_round_trip_of_a_changed_scenario():
    scenario = Scenario.load("paper-decel").with_changes(**{"obstacles[3].radius": 6.5, "integrator.dt": 0.01})
    assert Scenario.from_dict(tomllib.loads(scenario.to_toml())) == scenario


def toml_item(doc: tomlkit.TOMLDocument, key: str) -> Any:
    """The tomlkit item (with its comment) at a dotted key; tomlkit's indexing unwraps booleans."""
    parent, _, name = key.rpartition(".")
    return (get_key(doc, parent) if parent else doc).item(name)


@pytest.mark.parametrize("name", builtin_names())
def test_toml_marks_each_provenance(name):
    scenario = Scenario.load(name)
    text = scenario.to_toml()
    doc = tomlkit.parse(text)
    assert scenario.provenance
    for key, source in scenario.provenance.items():
        assert toml_item(doc, key).trivia.comment == f"# [{source}]", key
    assumed = [k for k, v in scenario.provenance.items() if v == "assumed"]
    assert text.count("# [assumed]") == len(assumed)
    # a value without provenance carries no comment
    assert toml_item(doc, "integrator.record_every").trivia.comment == ""


def test_toml_marks_assumed_values_on_their_lines():
    text = Scenario.load("paper").to_toml()
    lines = text.splitlines()
    assert "dt = 0.02 # [assumed]" in lines
    assert "radius = 5.0 # [assumed]" in lines
    assert "[agents.grid] # [assumed]" in lines
    assert "alpha_o = 1.0 # [paper]" in lines


def test_a_builtin_is_read_once_and_again_when_its_file_changes(tmp_path, monkeypatch):
    import shoal.spec.scenario as spec

    monkeypatch.setattr(spec, "BUILTIN_DIR", tmp_path)
    path = tmp_path / "paper.toml"
    path.write_text(PAPER_TEXT, encoding="utf-8")
    first = Scenario.load("paper")
    assert Scenario.load("paper") is first
    path.write_text(PAPER_TEXT.replace("duration = 250.0", "duration = 125.0"), encoding="utf-8")
    changed = Scenario.load("paper")
    assert changed is not first and changed.integrator.duration == 125.0 and first.integrator.duration == 250.0
    assert Scenario.load(str(path)) is not changed  # a file by path is read each time


def test_a_vehicle_table_without_type_is_the_documented_default_double_integrator():
    """docs/vehicles.md: the double integrator is the default, so ``[vehicle] v_max = 2.0`` alone is a
    limited double integrator; a misspelt key in it is still named."""
    data = copy.deepcopy(PAPER)
    data["vehicle"] = {"v_max": 2.0}
    untyped = Scenario.from_dict(data, source="f.toml")
    data["vehicle"] = {"type": "double_integrator", "v_max": 2.0}
    assert untyped == Scenario.from_dict(data, source="f.toml") and untyped.vehicle.v_max == 2.0
    data["vehicle"] = {"v_maxx": 2.0}
    with pytest.raises(ScenarioError) as info:
        Scenario.from_dict(data, source="f.toml")
    assert info.value.key == "vehicle.v_maxx" and "'v_max'" in str(info.value)
