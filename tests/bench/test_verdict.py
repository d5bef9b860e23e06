"""The benches' shared verdict: targets, met flags, environment, wall time."""

import time

from srnn_drake.bench.core import add_verdict


def test_verdict_compares_each_metric_with_its_bound():
    result = add_verdict({"rms_mm": 1.5, "factor": 3.0},
                         {"rms_mm": ("<=", 2.0), "factor": (">=", 4.0)}, time.perf_counter())
    assert result["targets"] == {"rms_mm": "<= 2", "factor": ">= 4"}
    assert result["met"] == {"rms_mm": True, "factor": False}
    assert result["environment"]["drake"].startswith("1.")
    assert result["environment"]["cpus"] >= 1 and 0 <= result["bench_wall_s"] < 1
