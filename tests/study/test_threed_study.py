"""The 3-D study's table (srnn_drake/study/threed.py)."""

from srnn_drake.study.threed import parse_seeds, table


def row(name, seed, collisions, throughput, late=True):
    return {"scenario": name, "seed": seed, "collisions": collisions,
            "first_to_last_s": 1.0 * collisions, "free_late": late, "stuck": False,
            "throughput_per_min": throughput, "plan_ms_median": 5.0,
            "learn_ms_median_learning_segments": 3.0}


def test_the_table_gives_median_iqr_and_the_ratio_to_the_same_scenarios_astar():
    rows = [row("e1_3d", s, c, t) for s, c, t in ((0, 2, 17.0), (1, 4, 18.0), (2, 3, 16.0))]
    rows[2]["free_late"] = False
    astar = dict(row("e1_3d", 0, 7, 20.0), plan_ms_median=100.0)
    text = table(rows, {"e1_3d": astar})
    assert "| e1_3d | 0-2 | 3.0 [2.5, 3.5] |" in text
    assert "| 2/3 | 0/3 | 17.00 [16.50, 17.50] | 0.85 [0.82, 0.88] |" in text
    assert "| A* e1_3d | any | 7 |" in text
    assert parse_seeds("0-3") == [0, 1, 2, 3] and parse_seeds("1,4") == [1, 4]


def test_drake_rows_add_the_max_penetration_and_the_real_time_factor():
    rows = [dict(row("e1_3d", s, 2, 17.0), backend="drake", max_penetration_mm=p,
                 realtime_factor=f) for s, p, f in ((0, 0.0, 4.0), (1, 0.3, 6.0))]
    text = table(rows, {"e1_3d": row("e1_3d", 0, 7, 20.0)})
    assert "max penetration (mm) | real-time factor |" in text
    assert "| 0.30 (max) | 5.00 [4.50, 5.50] |" in text
    assert "| A* e1_3d (kinematic) | any | 7 |" in text
