import numpy as np

from srnn_drake.study.evaluation import CONDITIONS
from srnn_drake.study.resolution import inhibited_area, scaled_network, scenario_text
from srnn_drake.scenario import load_scenario


def test_scaled_network_is_the_default_at_15_and_the_grid30_condition_at_30():
    default = load_scenario(scenario_name="e1")
    same = load_scenario(scenario_name="e1", scenario_text=scaled_network(15))
    assert same.network == default.network
    assert same.learner.resolved() == default.learner.resolved()
    fine = load_scenario(scenario_name="e1", scenario_text=scaled_network(30))
    grid30 = load_scenario(scenario_name="e1", scenario_text=CONDITIONS["grid30"])
    assert fine.network == grid30.network
    assert fine.learner.resolved() == grid30.learner.resolved()
    # Widths keep their size in the workspace: spacings x spacing is constant.
    for scenario, n in ((default, 15), (fine, 30)):
        spacing = 2.0 / (n - 1)
        assert np.isclose(scenario.network.recurrent_width * spacing, 2.0 * 2 / 14, rtol=1e-5)
        assert np.isclose(scenario.learner.resolved().responsibility_width * spacing,
                          1.5 * 2 / 14, rtol=1e-5)
    assert np.isclose(fine.learner.eta, 70.0 * (29 / 14) ** 4, rtol=1e-5)


def test_kernel_scalings_and_inhibited_area():
    assert "recurrent_width: 2}" in scenario_text(30, "spacings")
    assert "recurrent_width: 4.14286" in scenario_text(30, "workspace")
    change = np.zeros(15 * 15)
    change[:3] = [-1.0, -0.6, -0.4]  # two neurons at or below half the minimum
    assert np.isclose(inhibited_area(change, 15), 2 * (2 / 14) ** 2)
    assert inhibited_area(np.abs(change), 15) == 0.0
