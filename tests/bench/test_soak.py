"""The soak, shortened: finite values, bounded weights and memory, NaN detection."""

import json

import numpy as np

from srnn_drake.bench import soak as bench_soak
from srnn_drake.cli import main
from srnn_drake.core.srnn import Srnn


def test_shortened_soak_stays_finite_and_bounded():
    result = bench_soak.soak(segments=1000, every=250)
    assert result["nonfinite_segment"] is None
    assert [w["segments"] for w in result["windows"]] == [250, 500, 750, 1000]
    assert result["learning_segments"] > 20 and result["collisions"] >= 1  # it did learn
    # Learning moves weights (the initial maximum is 14) but not without bound: the inhibition
    # deepens only with repeated stops, by at most one initial range per colliding segment
    # (60 soak seeds, both samplers: at most 5.6 per collision, docs/speed.md "The soak").
    initial = result["initial_max_abs_weight"]
    assert initial < result["max_abs_weight"] <= initial + initial * result["collisions"]
    assert result["memory_bounded"], result["windows"]
    assert result["via_points_reached"] > 0


def test_soak_stops_at_the_first_non_finite_value(monkeypatch):
    learn = Srnn.learn
    calls = []

    def poisoned(self, *args, **kwargs):
        result = learn(self, *args, **kwargs)
        calls.append(None)
        if len(calls) == 7:
            result.alpha = result.alpha.copy()
            result.alpha[0] = np.nan
        return result

    monkeypatch.setattr(Srnn, "learn", poisoned)
    result = bench_soak.soak(segments=100, every=50)
    assert result["nonfinite_segment"] == 6 and result["segments"] == 7


def test_bench_soak_command(capsys):
    assert main(["bench", "soak", "--segments", "20", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["segments"] == 20 and result["nonfinite_segment"] is None
    assert len(result["windows"]) == 10 and result["windows"][0]["rss_mb"] > 0


def test_soak_runs_the_real_loop_from_the_scenarios_model(tmp_path):
    from srnn_drake.backends.network_setup import make_network
    from srnn_drake.core.model_io import save_model

    scenario = bench_soak.soak_scenario()
    _, weights, _ = make_network(scenario)
    model = save_model(tmp_path / "model.npz", 1.5 * weights, scenario.network)
    scenario.initial_model = str(model)
    result = bench_soak.soak(segments=10, every=5, scenario=scenario)
    assert result["initial_max_abs_weight"] == 1.5 * bench_soak.soak(
        segments=1, every=1)["initial_max_abs_weight"]
    assert result["segments"] == 10 and result["nonfinite_segment"] is None
