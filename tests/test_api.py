"""The public API: build from a scenario, one AdvanceTo, read records and summary."""

import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from srnn_drake import BuildOnlineLoop, OnlineLoop, load_scenario
from srnn_drake.cli import main
from srnn_drake.core.model_io import save_model


def simulate(scenario, duration):
    loop = BuildOnlineLoop(scenario)
    simulator = Simulator(loop.diagram)
    simulator.AdvanceTo(duration)
    simulator.AdvancePendingEvents()
    return loop, simulator.get_context()


def test_e1_through_the_public_api_equals_the_cli_run(tmp_path, contents):
    scenario = load_scenario(scenario_name="e1")
    scenario.simulation_duration = 60.0
    loop, context = simulate(scenario, 60.0)
    assert isinstance(loop, OnlineLoop)
    ours = loop.summary(context)
    assert main(["run", "--duration", "60", "--out", str(tmp_path / "run"), "--quiet"]) == 0
    cli = json.loads((tmp_path / "run" / "summary.json").read_text())
    untimed, _ = contents(tmp_path / "run")  # every non-timing key
    assert untimed["segments"] == 75 and untimed["collisions"] > 0
    assert json.loads(json.dumps({k: ours[k] for k in untimed})) == untimed
    assert set(ours) == set(cli)


def test_records_come_from_the_diagram_and_agree_with_the_live_task():
    scenario = load_scenario(scenario_name="smoke")
    loop, context = simulate(scenario, 4.0)
    records = loop.records(context)
    assert [r.index for r in records] == [0, 1, 2, 3, 4]
    task = loop.task.GetOutputPort("task").Eval(loop.task.GetMyContextFromRoot(context))
    assert sum(len(r.reached_rows) for r in records) == int(task[1]) >= 1
    for record, after in zip(records, records[1:]):
        assert record.plan.shape == record.executed.shape == (17, 2)
        # Row T and the next segment's row 0 are one sample of the tool.
        np.testing.assert_array_equal(after.executed[0], record.executed[-1])
    leads = loop.planning_leads(context)
    assert leads.shape == (5,) and np.all(leads > 0)
    weights = loop.final_weights(context)
    assert weights.shape == loop.initial_weights.shape and loop.occupancy(context) is None


def test_without_the_pending_events_the_last_segment_is_not_finished():
    scenario = load_scenario(scenario_name="smoke")
    loop = BuildOnlineLoop(scenario)
    simulator = Simulator(loop.diagram)
    simulator.AdvanceTo(1.6)
    assert len(loop.records(simulator.get_context())) == 1
    simulator.AdvancePendingEvents()
    assert len(loop.records(simulator.get_context())) == 2


def test_the_loop_starts_from_the_scenarios_initial_model(tmp_path):
    scenario = load_scenario(scenario_name="smoke")
    fresh = BuildOnlineLoop(scenario).initial_weights
    trained = np.asarray(fresh) - 0.5 * np.eye(fresh.shape[0])
    scenario.initial_model = str(save_model(tmp_path / "model.npz", trained, scenario.network))
    loop = BuildOnlineLoop(scenario)
    np.testing.assert_array_equal(np.asarray(loop.initial_weights), trained)


def test_bad_scenario_is_a_config_error():
    from srnn_drake.core.errors import ConfigError

    scenario = load_scenario(scenario_name="smoke")
    scenario.simulation_duration = -1.0
    with pytest.raises(ConfigError, match="simulation_duration"):
        BuildOnlineLoop(scenario)
