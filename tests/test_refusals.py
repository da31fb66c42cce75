"""What cannot be flown is refused before it flies (docs/planning.md, "Refused before flying"): `shoal run`
on a scenario file exits 2, writes nothing, and its message names the key, what is wrong and where, for
every kind of refusal, with and without guidance, in 2-D and 3-D."""

from __future__ import annotations

import pytest
import tomlkit

import shoal

from shoal.cli.main import main


def world(dim: int, guided: bool, **changes) -> dict:
    """Two AUVs 10 m apart and a target 100 m away in open water (in 3-D at 20 m depth)."""
    z = [-20.0] if dim == 3 else []
    data = {"name": "x", "dim": dim, "target": {"position": [100.0, 0.0, *z], "safe_radius": 20.0},
            "agents": {"positions": [[0.0, 0.0, *z], [0.0, 10.0, *z]]}, "integrator": {"duration": 60.0}}
    if guided:
        data["guidance"] = {}
    return data | changes


def at(dim: int, x: float, y: float) -> list[float]:
    return [x, y, -20.0] if dim == 3 else [x, y]


def walls_round(dim: int, x: float, y: float, half: float) -> list[dict]:
    """Boxes closing a square (a cube in 3-D) of side 2·half round (x, y)."""
    lo, hi = -half - 1.0, half + 1.0
    faces = [((lo, lo), (hi, lo + 1.0)), ((lo, hi - 1.0), (hi, hi)), ((lo, lo), (lo + 1.0, hi)), ((hi - 1.0, lo), (hi, hi))]
    if dim == 2:
        return [{"type": "box", "min": [x + a[0], y + a[1]], "max": [x + b[0], y + b[1]]} for a, b in faces]
    sides = [{"type": "box", "min": [x + a[0], y + a[1], -20.0 + lo], "max": [x + b[0], y + b[1], -20.0 + hi]} for a, b in faces]
    return sides + [{"type": "box", "min": [x + lo, y + lo, -20.0 + z], "max": [x + hi, y + hi, -20.0 + z + 1.0]}
                    for z in (lo, hi - 1.0)]


CASES = {
    # what is wrong: (changes, the key named, words of the message)
    "target inside an obstacle": (lambda d: {"obstacles": [{"type": "disc", "centre": at(d, 105.0, 0.0), "radius": 10.0}]},
                                  "target.position", ["inside obstacle 0 (disc)"]),
    "target within the clearance": (lambda d: {"obstacles": [{"type": "disc", "centre": at(d, 110.5, 0.0), "radius": 10.0}]},
                                    "target.position", ["0.5 m from the surface of obstacle 0", "required clearance 0.8 m"]),
    "safe area too small": (lambda d: {"agents": {"grid": {"origin": at(d, -20.0, 0.0), "count": 30}},
                                       "target": {"position": at(d, 100.0, 0.0), "safe_radius": 5.0}},
                            "target.safe_radius", ["too small for the swarm", "30 AUVs"]),
    "safe area overlapping an obstacle": (lambda d: {
        "agents": {"grid": {"origin": at(d, -20.0, 0.0), "count": 30}},
        "target": {"position": at(d, 100.0, 0.0), "safe_radius": 17.0 if d == 2 else 8.0},  # the whole would hold them
        "obstacles": [{"type": "box", "min": [101.0, -200.0, -60.0][:d], "max": [300.0, 200.0, 0.0][:d]}]},
        "target.safe_radius", ["too small for the swarm beside the obstacles in it", "30 AUVs", "room for at most"]),
    "start within the clearance": (lambda d: {"obstacles": [{"type": "disc", "centre": at(d, 0.0, -5.5), "radius": 5.0}]},
                                   "agents.positions[0]", ["AUV 0", "within the required clearance 0.8 m", "agents.docked"]),
    "starts overlapping": (lambda d: {"agents": {"positions": [at(d, 0.0, 0.0), at(d, 1.2, 0.0)]}},
                           "agents.positions[1]", ["AUVs 0 and 1 start 1.2 m apart", "required separation 1.6 m"]),
    "a start walled in": (lambda d: {"obstacles": walls_round(d, 0.0, 10.0, 4.0)}, None, ["unreachable: 1 of 2 AUVs have no way keeping",
                                                                                "m from every obstacle", "AUV 1 at [0.0, 10.0"]),
}


@pytest.mark.parametrize("guided", [False, True], ids=["law", "guidance"])
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("what", sorted(CASES))
def test_shoal_run_refuses_what_cannot_be_flown_with_exit_2_naming_it(tmp_path, capsys, what, dim, guided):
    changes, key, words = CASES[what]
    data = world(dim, guided, **changes(dim))
    path = tmp_path / "x.toml"
    path.write_text(tomlkit.dumps(data), encoding="utf-8")  # written as a user writes it: never read by Shoal first
    assert main(["run", str(path), "--out", str(tmp_path / "runs"), "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: "), err  # the file is named, however the check found it
    if key is not None:
        assert key in err, err
    for w in words:
        assert w in err, err
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("dim", [2, 3])
def test_a_safe_area_beside_an_obstacle_with_room_for_the_swarm_is_taken(dim):
    """The same quay with a larger safe area is taken: what the box leaves of it has room for the 30 discs
    (balls) of diameter d, the bound's measure (a necessary condition, not a sufficient one)."""
    changes, _, _ = CASES["safe area overlapping an obstacle"]
    data = world(dim, False, **changes(dim))
    data["target"]["safe_radius"] = 34.0 if dim == 2 else 12.0
    shoal.Scenario.from_dict(data)
