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


@pytest.mark.parametrize("text, message", [
    ("{via_points: [[0.6, 0.1]]}",
     r"via_points\[0\] = \[0.6, 0.1\] lies inside obstacles\[0\]: it must be at least "
     r"radius \+ tool_radius = 0.2333 from its center \[0.6, 0.0\]"),
    # The tool radius counts: 0.21 from the centre is outside the disc, not the grown one.
    ("{via_points: [[0.6, 0.21]]}", r"via_points\[0\] .* lies inside obstacles\[0\]"),
    ("{via_points: [[.nan, 0.0]]}", r"via_points\[0\] = \[nan, 0.0\] must be \[x, y\] within"),
    ("{via_points: [[0.0]]}", r"via_points\[0\] = \[0.0\] must be \[x, y\]"),
    ("{obstacles: [{center: [1.2, 0.0], radius: 0.3}]}",
     r"obstacles\[0\].center = \[1.2, 0.0\] must be \[x, y\] within \[-1, 1\]"),
    ("{obstacles: [{center: [0.0, 0.0], radius: .inf}]}", r"obstacles\[0\].radius must be > 0"),
    ("{station: {initial_position: [0.6, 0.05]}}",
     r"station.initial_position = .* lies inside obstacles\[0\]"),
    ("{station: {initial_position: [0.0, -1.5]}}",
     r"station.initial_position = .* within \[-1, 1\]"),
    ("{via_tolerance: 0}", "via_tolerance must be > 0"),
    ("{via_timeout: -1}", r"via_timeout must be >= 0 s \(0 or null: never skip\)"),
    ("{station: {tool_radius: -0.01}}", "station.tool_radius must be > 0 m"),
    ("{simulation_duration: .inf}", "simulation_duration must be > 0 s"),
    ("{simulation_duration: 0.5}", r"simulation_duration must be at least one segment "
                                   r"\(planner.steps \* planner.step_duration = 0.8 s\)"),
    ("{planner: {step_duration: 0}}", "planner.step_duration must be > 0"),
    ("{planner: {samples: 0}}", "planner.samples must be an integer >= 1"),
    ("{planner: {start: middle}}", r"planner.start must be one of \['nearest'"),
    ("{planner: {horizon_rule: far}}", r"planner.horizon_rule must be one of \['edge'"),
    ("{kinematic: {lag: -1}}", "kinematic.lag must be >= 0"),
    ("{kinematic: {noise: .nan}}", "kinematic.noise must be >= 0"),
    ("{station: {safety: {retract_speed: 0}}}", "safety.retract_speed must be > 0 m/s"),
    ("{station: {safety: {retract_distance: -0.1}}}", "safety.retract_distance must be >= 0"),
    ("{station: {safety: {post_stop: bounce}}}", r"safety.post_stop must be one of \['hold'"),
    # Keys of older files name the field that replaced them.
    ("{tool_radius: 0.03}", "tool_radius was replaced by station.tool_radius"),
    ("{start_position: [0, 0]}", "start_position was replaced by station.initial_position"),
    ("{safety: {post_stop: retract}}", "safety was replaced by station.safety"),
    ("{scheduler: {min_lead: 0.05}}", "scheduler.min_lead was replaced by scheduler.lead"),
    ("{scheduler: {tick: 0.01}}", "scheduler.tick was replaced by scheduler.lead"),
    ("{scheduler: {lead: 0.015}}", r"scheduler.lead must be in \(0.02, 0.8\) s"),
    ("{scheduler: {lead: 0.8}}", r"scheduler.lead must be in \(0.02, 0.8\) s"),
    ("{learner: {threshold: 0}}", r"learner.threshold must be in \(0, alpha_max=0.2\]"),
    ("{learner: {preset: fancy}}", "learner.preset must be one of"),
    ("{learner: {tracking_model_reach: -1}}", "learner.tracking_model_reach must be >= 0"),
    ("{network: {spiking: relu}}", "network.spiking must be one of"),
])
def test_more_bad_values_name_the_field_on_one_line(text, message):
    with pytest.raises(ConfigError, match=message) as info:
        load_scenario(scenario_name="e1", scenario_text=text)
    assert "\n" not in str(info.value)


def test_via_timeout_default_and_packaged_experiments():
    assert Scenario().via_timeout == 30.0
    assert load_scenario(scenario_name="e1").via_timeout is None
    assert load_scenario(scenario_name="e1", scenario_text="{via_timeout: 0}").via_timeout == 0
    # A via point right next to an obstacle is fine.
    load_scenario(scenario_name="e1", scenario_text="{via_points: [[0.6, 0.234]]}")


def test_the_fault_scenarios_plan_with_their_own_settings_and_no_other_does():
    """Every packaged E4 scenario plans with the fifth round's four settings (docs/faults.md);
    every scenario without a joint fault keeps the defaults."""
    for name in scenario_names(default_scenario_file()):
        scenario = load_scenario(scenario_name=name)
        settings = (scenario.planner.horizon_rule, scenario.planner.veto_scope,
                    scenario.planner.close_after_stop, scenario.learner.learn_stopped)
        if scenario.timeline().has_faults:
            assert settings == ("board", "region", 1.5, "before_plan"), name
        else:
            assert settings[:2] == ("edge", "global"), name


@pytest.mark.parametrize("content, message", [
    (b"e1: [unclosed\n", "cannot read scenario file .*: expected ',' or ']', but got "
                         "'<stream end>' at line 2, column 1"),
    (b"\xff\xfe\x00binary", "cannot read scenario file .*codec can't decode"),
    (b"- 1\n- 2\n", "must be a mapping of named scenarios"),
    (b"", "must be a mapping of named scenarios"),
    (b"e1: {random_seed: [1, 2]}\n",
     r"scenario .* \[e1\]: random_seed: expected an integer, got a list"),
])
def test_unreadable_scenario_files_give_one_line(tmp_path, content, message):
    path = tmp_path / "bad.yaml"
    path.write_bytes(content)
    with pytest.raises(ConfigError, match=message) as info:
        load_scenario(filename=str(path), scenario_name="e1")
    assert "\n" not in str(info.value)


def test_unreadable_overrides_and_folders_give_one_line(tmp_path):
    with pytest.raises(ConfigError, match="is not a file"):
        load_scenario(filename=str(tmp_path))
    for text, message in (("{a: [", r"cannot apply the scenario overrides '\{a: \['"),
                          ("[1, 2]", "expected a mapping of the fields of Scenario, got a list")):
        with pytest.raises(ConfigError, match=message) as info:
            load_scenario(scenario_name="e1", scenario_text=text)
        assert "\n" not in str(info.value)


def test_stop_distance_is_tool_radius_plus_safety_margin_and_kinematic_stops_at_either():
    s = load_scenario(scenario_name="e1")
    assert s.stop_distance == pytest.approx((0.01 + 0.01) / 0.30)
    assert s.kinematic.stop_at == "contact"
    assert s.kinematic_stop_clearance() == pytest.approx(s.tool_radius)
    margin = load_scenario(scenario_name="e1", scenario_text=(
        "{kinematic: {stop_at: margin}, station: {safety: {margin: 0.015}}}"))
    assert margin.kinematic_stop_clearance() == pytest.approx(0.025 / 0.30)
    with pytest.raises(ConfigError, match=r"kinematic.stop_at must be one of "
                                          r"\['contact', 'margin'\], got 'surface'"):
        load_scenario(scenario_name="e1", scenario_text="{kinematic: {stop_at: surface}}")


def test_one_tool_radius_one_start_one_safety_section():
    s = load_scenario(scenario_name="e1")
    # The metres field is the only one; normalized units are derived from it.
    assert s.tool_radius == pytest.approx(0.01 / 0.30)
    s.station.tool_radius = 0.015
    assert s.tool_radius == pytest.approx(0.05)
    assert not hasattr(s, "start_position") and not hasattr(s, "safety")
    # The start defaults to the last via point; the station gets it filled in.
    assert s.station.initial_position is None
    assert list(s.start()) == [-0.6, 0.6] == s.station_config().initial_position
    moved = load_scenario(scenario_name="e1",
                          scenario_text="{station: {initial_position: [0.1, 0.2]}}")
    assert list(moved.start()) == [0.1, 0.2] == moved.station_config().initial_position
    # One safety section: the stop and what follows it.
    assert {"margin", "period", "post_stop", "retract_distance"} <= set(
        vars(s.station.safety))


@pytest.mark.parametrize("text, backend, message", [
    ("{station: {safety: {post_stop: retract}}}", "drake",
     "station.safety.post_stop = 'retract' needs the kinematic backend"),
    ("{station: {safety: {enabled: false}}}", "kinematic",
     "station.safety.enabled = false needs the drake backend"),
    ("{visualization: {meshcat: true}}", "kinematic",
     "visualization.meshcat = true needs the drake backend"),
])
def test_options_a_backend_cannot_honour_are_errors(text, backend, message):
    scenario = load_scenario(scenario_name="e1", scenario_text=text)
    with pytest.raises(ConfigError, match=message):
        scenario.check_backend(backend)
    other = "kinematic" if backend == "drake" else "drake"
    scenario.check_backend(other)
    # The defaults (post_stop: hold, whatever the learner preset) suit both backends.
    for name in ("drake", "kinematic"):
        load_scenario(scenario_name="e1").check_backend(name)
        load_scenario(scenario_name="e1",
                      scenario_text="{learner: {preset: paper}}").check_backend(name)


def test_retract_is_given_in_metres_and_used_in_normalized_units():
    hold = load_scenario(scenario_name="e1")
    assert hold.retract()[0] == 0.0
    retract = load_scenario(scenario_name="e1", scenario_text=(
        "{station: {safety: {post_stop: retract, retract_distance: 0.06, retract_speed: 0.3}}}"))
    assert retract.retract() == pytest.approx((0.2, 1.0))
