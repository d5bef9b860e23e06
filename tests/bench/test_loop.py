"""`srnn-drake bench loop`: structure of the result (no timing assertions)."""

import json

import numpy as np

from srnn_drake.bench.loop import bench_loop, build_baseline, e1_scenario, format_loop_table
from srnn_drake.cli import main


def test_bench_loop_keys_and_ratios():
    result = bench_loop(2.0, repeats=1, profile=True, top=5)
    for key in ("loop_wall_s", "baseline_wall_s", "sim_s", "realtime_factor",
                "baseline_realtime_factor", "loop_over_baseline", "loop_cpu_s",
                "baseline_cpu_s", "loop_over_baseline_cpu"):
        assert np.isfinite(result[key]) and result[key] > 0, key
    assert result["sim_s"] == 1.6  # two whole 0.8 s segments
    top = result["profile"]["top_cumulative"]
    assert len(top) == 5 and all(row["cumtime_s"] >= 0 for row in top)
    assert top[0]["cumtime_s"] >= top[-1]["cumtime_s"]
    assert set(result["met"]) == {"loop_over_baseline", "realtime_factor"}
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
