"""Formations written at the documented defaults (docs/formations.md) succeed: the derived duration is long
enough for a survey's route, a finished REMUS formation is judged by the formation's rule, a column with
``[guidance]`` is planned through a strait it fits, and a run that ends with its route unfinished says why."""

from __future__ import annotations

import shoal


def survey(**changes) -> dict:
    """Six double integrators line abreast surveying a pentagon 150-290 m off their start, no obstacles."""
    return {
        "name": "survey-at-defaults",
        "target": {"position": [200.0, 200.0]},
        "agents": {"grid": {"origin": [0.0, 0.0], "count": 6}},
        "formation": {"shape": "line_abreast", "spacing": 12.0,
                      "survey": {"area": [[150.0, 120.0], [260.0, 130.0], [290.0, 220.0], [200.0, 290.0],
                                          [130.0, 230.0]], "swath": 14.0}},
        **changes,
    }


def test_the_derived_duration_covers_the_survey_route():
    scenario = shoal.Scenario.from_dict(survey())
    # The lawnmower alone is about 700 m at 1.5 m/s; the swarm's own distance to the target gave 370 s.
    assert scenario.integrator.duration > 700.0 / 1.5
    m = shoal.simulate(scenario).metrics
    assert m["formation_finished"] and m["coverage_fraction"] >= 0.95
    assert m["success"] and m["outcome"] == "success"


def test_a_run_ended_before_its_route_says_so_with_the_time_it_needs():
    from shoal.cli.run import formation_lines

    scenario = shoal.Scenario.from_dict(survey(integrator={"duration": 200.0}))
    run = shoal.simulate(scenario)
    assert not run.metrics["formation_finished"] and not run.metrics["success"]
    assert run.metrics["outcome"] == "unfinished"
    [line] = formation_lines([run])
    assert "not finished when the run ended at 200 s (integrator.duration)" in line
    assert f"derives {scenario.formation_time():.0f} s" in line


def test_a_finished_remus_survey_succeeds_in_open_water():
    """REMUS 100s fly on past the end (they cannot rest): in at the end means in at their slots there."""
    data = survey(vehicle={"type": "remus100"})
    data["formation"] = {"shape": "line_abreast", "spacing": 10.0,
                         "survey": {"area": [[250.0, 20.0], [330.0, 20.0], [330.0, 100.0], [250.0, 100.0]],
                                    "swath": 12.0}}
    data["agents"]["grid"]["count"] = 4
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["collisions"] == 0 and m["formation_finished"] and m["coverage_fraction"] >= 0.95
    assert m["in_at_end"] == 4 and m["outcome"] == "success"


def test_a_column_with_guidance_passes_a_strait_its_head_fits():
    """A 20 m strait in a 1 km breakwater: the column's planned width is its width across its way (its
    head's), not its length, so it goes through rather than 500 m round."""
    data = {
        "name": "column-strait",
        "target": {"position": [300.0, 0.0]},
        "agents": {"grid": {"origin": [0.0, 0.0], "count": 6}},
        "safety": {"filter": {}},
        "guidance": {},
        "formation": {"shape": "column", "spacing": 8.0},
        "obstacles": [{"type": "box", "min": [150.0, 10.0], "max": [165.0, 500.0]},
                      {"type": "box", "min": [150.0, -500.0], "max": [165.0, -10.0]}],
    }
    m = shoal.simulate(shoal.Scenario.from_dict(data)).metrics
    assert m["reference_path_length_m"] < 400.0  # about 300 m straight; round an end of the wall, over 1,000 m
    assert m["collisions"] == 0 and m["formation_finished"] and m["outcome"] == "success"
