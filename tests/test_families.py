"""Scenario families (minibots.families): the ring rule against hand-placed goals, its
limits, and an eight-robot family scenario trained, evaluated and plotted end to end."""

from __future__ import annotations

import csv

import pytest

from conftest import TINY, sets, write_yaml
from conftest import invoke_cli as invoke
from minibots.config import builtin_scenarios, from_dict, load_config
from minibots.errors import ConfigError
from minibots.families import expand, ring
from minibots.world import build_world_for

pytestmark = pytest.mark.cli


def test_ring_points_go_counter_clockwise_from_below_the_zone_s_centre():
    points = ring(12, 18, 12, 18, 1)
    assert len(points) == len(set(points)) == 32
    assert points[:2] == [(15, 11), (16, 11)] and points[4] == (19, 11)
    assert points[8] == (19, 15) and points[16] == (15, 19) and points[24] == (11, 15)


@pytest.mark.parametrize("robots, goals", [
    (1, [[15, 11]]),
    (4, [[15, 11], [19, 15], [15, 19], [11, 15]]),
    # six: the first ring's corners put neighbours 3.6 cm apart, the second ring fits
    (6, [[15, 10], [20, 12], [20, 18], [15, 20], [10, 18], [10, 12]]),
    # eight: midpoints and corners, 6 cm apart on the third ring
    (8, [[15, 9], [21, 9], [21, 15], [21, 21], [15, 21], [9, 21], [9, 15], [9, 9]]),
])
def test_the_ring_rule_places_the_goals_by_hand(robots, goals):
    scenario = expand({"family": "ring", "robots": robots})
    assert scenario["goals"] == goals
    assert scenario["zone"] == {"x": [12, 18], "y": [12, 18]}
    assert scenario["starts"] == "perimeter" and scenario["min_spacing_cm"] == 10.0
    assert scenario["start_draw"] == "spaced"


def test_four_ring_robots_are_the_paper_s_scenario_f_and_one_the_lone_robot():
    f, single = builtin_scenarios()["f"], builtin_scenarios()["single"]
    four = from_dict({"scenario": {"family": "ring", "robots": 4}}).scenario
    assert sorted(four.goals) == sorted(f["goals"])
    assert (four.zone, four.starts, four.min_spacing_cm) == (f["zone"], f["starts"],
                                                              f["min_spacing_cm"])
    assert from_dict({"scenario": {"family": "ring", "robots": 1}}).scenario.goals == \
        single["goals"]


def test_a_larger_board_keeps_the_zone_s_size_and_centres_it():
    scenario = from_dict({"scenario": {"family": "ring", "robots": 4, "board_cm": 40}}).scenario
    assert scenario.name == "ring4_board40"
    assert scenario.zone == {"x": [17, 23], "y": [17, 23]}
    assert sorted(scenario.goals) == [[16, 20], [20, 16], [20, 24], [24, 20]]
    assert build_world_for(from_dict({"scenario": {"family": "ring", "robots": 8,
                                                   "board_cm": 40}})).cell.shape == (8, 41, 41)


@pytest.mark.parametrize("spec, message", [
    # twelve starts 10 cm apart fill the 120 cm edge: only placements with one at a corner
    ({"family": "ring", "robots": 13}, "scenario.robots = 13: the ring family fits at most "
                                       "12 robots on a 30 cm board"),
    ({"family": "ring", "robots": 17, "board_cm": 40}, "fits at most 16 robots on a 40 cm"),
    ({"family": "ring", "robots": 0}, "scenario.robots = 0: expected an integer >= 1"),
    ({"family": "ring"}, "scenario.robots = None: expected an integer >= 1"),
    ({"family": "star", "robots": 3}, "scenario.family = 'star': expected one of ring"),
    ({"family": "ring", "robots": 3, "board_cm": 8}, "scenario.board_cm = 8: expected an "
                                                     "integer of at least 10"),
    ({"family": "ring", "robots": 3, "goals": []}, "unknown goals"),
])
def test_a_family_that_cannot_hold_its_robots_is_refused_naming_the_limit(spec, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        from_dict({"scenario": spec})


def test_a_bad_count_writes_nothing(tmp_path):
    config = write_yaml(tmp_path / "ring.yaml", {"scenario": {"family": "ring", "robots": 13}})
    result = invoke("train", "--config", config, "--out", tmp_path / "run", *sets(TINY))
    assert result.exit_code == 2 and "fits at most 12 robots" in result.stderr
    assert "Traceback" not in result.output and not (tmp_path / "run").exists()


def test_an_eight_robot_family_trains_evaluates_and_plots(tmp_path):
    config = write_yaml(tmp_path / "ring.yaml", {"scenario": {"family": "ring", "robots": 4}})
    run = tmp_path / "run"
    result = invoke("train", "--config", config, "--out", run, "--quiet",
                    *sets(TINY + ["scenario.robots=8"]))
    assert result.exit_code == 0, result.output
    recorded = load_config(run / "config.yaml").scenario   # the family, expanded
    assert (recorded.name, recorded.goals) == ("ring8", expand({"family": "ring",
                                                                "robots": 8})["goals"])
    table = tmp_path / "table.csv"
    assert invoke("evaluate", "--run", run, "--out", table).exit_code == 0
    row = next(csv.DictReader(table.open()))
    assert row["scenario"] == "ring8" and row["runs"] == "2"
    figure = tmp_path / "trajectories.png"
    assert invoke("plot", "trajectories", run, "--out", figure).exit_code == 0
    assert figure.stat().st_size > 10_000
