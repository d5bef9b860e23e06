"""``srnn-drake experiment e4``: arguments and the bars (no simulation here)."""

import pytest

from srnn_drake.cli import main
from srnn_drake.study.e4 import CONDITIONS, _verdicts


def test_bad_conditions_and_backend_are_one_line_errors(capsys, tmp_path):
    assert main(["experiment", "e4", "--conditions", "e4_limit,bogus",
                 "--out", str(tmp_path)]) == 2
    assert "--conditions: unknown bogus; allowed: e4_limit" in capsys.readouterr().err
    assert main(["experiment", "e4", "--backend", "kinematic", "--out", str(tmp_path)]) == 2
    assert "experiment e4 needs the drake backend" in capsys.readouterr().err
    assert main(["experiment", "e1", "--conditions", "e4_limit", "--out", str(tmp_path)]) == 2


def _row(**values):
    return {"summary": {k: v for k, v in values.items() if k != "inhibited_inside_share"},
            "inhibited_inside_share": values.get("inhibited_inside_share")}


def test_verdicts_apply_the_issue_bars():
    good = _row(fault_recovery_s=6.4, dissonant_segments_after_fault=4,
                throughput_before_repair_per_min=12.0, inhibited_inside_share=0.8,
                max_penetration_mm=0.0)
    bad = _row(fault_recovery_s=40.0, dissonant_segments_after_fault=30,
               throughput_before_repair_per_min=5.0, inhibited_inside_share=0.5,
               max_penetration_mm=1.0)
    base = _row(throughput_before_repair_per_min=14.0)
    rows = {("e4_limit", 0): good, ("e4_limit", 1): good, ("e4_limit", 2): bad,
            ("e4_limit_from_start", 0): base, ("e4_limit_from_start", 1): base,
            ("e4_limit_from_start", 2): base,
            ("e4_repair", 0): {"summary": {}, "repair_reach_s": 12.0},
            ("e4_repair", 1): {"summary": {}, "repair_reach_s": None},
            ("e4_repair", 2): {"summary": {}, "repair_reach_s": 29.0}}
    v = _verdicts(rows, ["e4_limit", "e4_limit_from_start", "e4_repair"], [0, 1, 2])
    limit = v["e4_limit"]
    assert limit["fault_recovery_s"] == 6.4 and limit["recovery_pass"]
    assert limit["dissonant_pass"] and limit["inhibited_inside_pass"]
    assert limit["throughput_ratio"] == pytest.approx(12.0 / 14.0) and limit["throughput_pass"]
    assert limit["max_penetration_mm"] == 1.0
    assert v["e4_repair"]["reached_within_30s"] == "2/3" and not v["e4_repair"]["pass"]
    assert set(CONDITIONS) >= {"e4_limit", "e4_lock", "e4_repair", "astar"}
