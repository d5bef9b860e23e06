import pytest

from srnn_drake.core.errors import ConfigError
from srnn_drake.scenario import Scenario, default_scenario_file, load_scenario, scenario_names


def test_packaged_scenarios_load():
    names = scenario_names(default_scenario_file())
    assert {"e1", "e1_no_learning", "smoke"} <= set(names)
    for name in names:
        assert isinstance(load_scenario(scenario_name=name), Scenario)
    assert not load_scenario(scenario_name="e1_no_learning").learner.enabled
    assert load_scenario(scenario_name="smoke").simulation_duration < 30


def test_overrides_keep_other_fields():
    s = load_scenario(scenario_name="e1", scenario_text="{learner: {replays: 5}}")
    assert s.learner.replays == 5 and s.learner.threshold == 0.03
    assert len(s.obstacles) == 1


@pytest.mark.parametrize("text, message", [
    ("{learner: {replays: 0}}", "learner.replays"),
    ("{learner: {threshold: 0.5}}", "learner.threshold"),
    ("{network: {grid_size: 2}}", "network.grid_size"),
    ("{planner: {steps: 1}}", "planner.steps"),
    ("{via_points: []}", "via_points"),
    ("{via_points: [[1.5, 0]]}", "via_points\\[0\\]"),
    ("{obstacles: [{center: [0, 0], radius: 0}]}", "obstacles\\[0\\].radius"),
    ("{simulation_duration: -1}", "simulation_duration"),
    ("{learner: {metric: l3}}", "learner.metric"),
    ("{no_such_key: 1}", "no_such_key"),
])
def test_bad_values_name_the_field(text, message):
    with pytest.raises(ConfigError, match=message):
        load_scenario(scenario_name="e1", scenario_text=text)


def test_unknown_scenario_and_file(tmp_path):
    with pytest.raises(ConfigError, match="available: e1"):
        load_scenario(scenario_name="e9")
    with pytest.raises(ConfigError, match="does not exist"):
        load_scenario(filename=str(tmp_path / "none.yaml"))
    broken = tmp_path / "broken.yaml"
    broken.write_text("e1: [unclosed\n")
    with pytest.raises(ConfigError, match="cannot read"):
        load_scenario(filename=str(broken), scenario_name="e1")
