"""`srnn-drake bench loop`: structure of the result (no timing assertions)."""

import copy
import json

import numpy as np

from srnn_drake.bench.loop import (REFERENCE_PLANT, bench_loop, build_baseline, e1_scenario,
                                   format_loop_table)
from srnn_drake.cli import main
from srnn_drake.station.config import PlantConfig


def test_bench_loop_keys_and_ratios():
    result = bench_loop(2.0, repeats=1, profile=True, top=5)
    for key in ("loop_wall_s", "baseline_wall_s", "sim_s", "realtime_factor",
                "baseline_realtime_factor", "loop_over_baseline", "loop_cpu_s",
                "baseline_cpu_s", "loop_over_baseline_cpu", "reference_cpu_s",
                "loop_cpu_per_sim_s", "reference_cpu_per_sim_s",
                "loop_cpu_per_sim_s_over_reference"):
        assert np.isfinite(result[key]) and result[key] > 0, key
    # The default plant is not the reference's: the reference is timed on its
    # own, alternating with the baseline, and is today's 1 ms plant.
    assert not result["reference_is_baseline"]
    assert len(result["reference_cpu_runs_s"]) == len(result["baseline_cpu_runs_s"]) == 1
    sim = result["sim_s"]
    assert np.isclose(result["loop_cpu_per_sim_s_over_reference"],
                      (result["loop_cpu_s"] / sim) / (result["reference_cpu_s"] / sim))
    assert np.isclose(result["loop_over_baseline_cpu"],
                      result["loop_cpu_s"] / result["baseline_cpu_s"])
    assert np.isclose(result["reference_cpu_per_sim_s"], result["reference_cpu_s"] / sim)
    assert result["plant"] == dict(PlantConfig().__dict__)
    assert REFERENCE_PLANT.time_step == 0.001 and REFERENCE_PLANT.actuation == "inverse_dynamics"
    top = result["profile"]["top_cumulative"]
    assert len(top) == 5 and all(row["cumtime_s"] >= 0 for row in top)
    assert top[0]["cumtime_s"] >= top[-1]["cumtime_s"]
    assert set(result["met"]) == {"loop_over_baseline", "realtime_factor",
                                  "loop_over_baseline_cpu",
                                  "loop_cpu_per_sim_s_over_reference"}
    json.dumps(result)
    assert "loop_over_baseline" in format_loop_table(result)


def test_baseline_follows_the_recorded_tool_path():
    """The C++ reference runs the loop's recorded tool path through IK: its
    joint knots put the tool back on the recorded path."""
    from srnn_drake.bench.loop import run_loop

    scenario = e1_scenario(1.6)
    result, wall, cpu = run_loop(scenario)
    assert wall > 0 and cpu > 0
    diagram, info = build_baseline(e1_scenario(1.6), result)
    assert info["path_samples"] == len(np.unique(np.round(result.extra_logs["time"], 9)))
    assert diagram.num_input_ports() == 0


def test_cli_bench_loop_json(capsys):
    assert main(["bench", "loop", "--json", "--duration", "0.8", "--no-profile"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["loop_over_baseline"] > 0 and "profile" not in out


def test_bench_loop_at_the_reference_plant_reuses_the_baseline():
    """With the reference's own plant configuration the baseline Diagram is
    the reference: both CPU ratios are then one number, from the same runs."""
    plant = copy.deepcopy(REFERENCE_PLANT)
    result = bench_loop(1.6, repeats=2, profile=False, plant=plant)
    assert result["reference_is_baseline"]
    assert result["plant"]["time_step"] == 0.001
    assert result["reference_cpu_runs_s"] == result["baseline_cpu_runs_s"]
    assert len(result["baseline_cpu_runs_s"]) == 2
    assert result["reference_cpu_s"] == result["baseline_cpu_s"] == min(
        result["baseline_cpu_runs_s"])
    assert np.isclose(result["loop_cpu_per_sim_s_over_reference"],
                      result["loop_over_baseline_cpu"])
    assert plant == REFERENCE_PLANT  # not modified


def test_cli_bench_loop_plant_option(capsys):
    assert main(["bench", "loop", "--json", "--duration", "0.8", "--no-profile",
                 "--plant", "{time_step: 0.002, actuation: pd_in_plant}"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["plant"]["time_step"] == 0.002 and out["plant"]["actuation"] == "pd_in_plant"
    # The loop's CPU time is the simulation's own (summary cpu_time_s), even for one segment.
    assert out["loop_cpu_s"] > 0 and out["reference_cpu_s"] > 0
    assert np.isclose(out["loop_cpu_per_sim_s_over_reference"],
                      out["loop_cpu_s"] / out["reference_cpu_s"])
    assert "loop_cpu_per_sim_s_over_reference" in out["met"]


def test_cli_bench_plant_option_names_the_field(capsys):
    assert main(["bench", "loop", "--plant", "{time_step: 0.05}"]) == 2
    err = capsys.readouterr().err
    assert "station.plant.time_step" in err and "0.01" in err
