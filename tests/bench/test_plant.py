"""`srnn-drake bench plant`: structure of the study's result (no timing assertions)."""

import json

import numpy as np
import pytest

from srnn_drake.bench.loop import REFERENCE_PLANT
from srnn_drake.bench.plant import BARS, CONFIGS, bench_plant, format_plant_table
from srnn_drake.cli import main


def test_bench_plant_rows_and_ratios():
    result = bench_plant(["reference", "id_5ms"], duration=1.6, placements=2,
                         tracking_duration=1.0)
    rows = {row["name"]: row for row in result["rows"]}
    assert list(rows) == ["reference", "id_5ms"]
    assert rows["reference"]["plant"] == dict(REFERENCE_PLANT.__dict__)
    assert rows["id_5ms"]["plant"]["time_step"] == 0.005
    for row in rows.values():
        assert len(row["reference_cpu_runs_s"]) == len(row["physics_cpu_runs_s"]) == 2
        assert len(row["loop_cpu_runs_s"]) == 2
        assert np.isclose(row["physics_over_reference_cpu"],
                          sum(row["physics_cpu_runs_s"]) / sum(row["reference_cpu_runs_s"]))
        assert np.isclose(row["loop_cpu_per_sim_s_over_reference"],
                          row["loop_cpu_per_sim_s"] / row["reference_cpu_per_sim_s"])
        assert row["stress_placements"] == 2 and 0 <= row["stress_stopped"] <= 2
        assert row["meets_bars"] == (all(row[k] <= v for k, v in BARS.items())
                                     and row["stress_stopped"] == 2)
        assert row["e1"]["segments"] == 2
    json.dumps(result)
    table = format_plant_table(result)
    assert "id_5ms" in table and "physics/ref" in table


def test_bench_plant_names_unknown_configs():
    with pytest.raises(ValueError, match="unknown plant configurations"):
        bench_plant(["id_3ms"])
    assert main(["bench", "plant", "--configs", "reference,id_3ms"]) == 2
    assert set(CONFIGS) >= {"reference", "id_2ms", "id_4ms", "pd_1ms", "pd_4ms"}
