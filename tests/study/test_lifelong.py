"""``srnn-drake experiment lifelong``: one row per run, merged into the CSV, and its tables."""

import csv

from srnn_drake.cli import main
from srnn_drake.study.lifelong import CROWDED, FROM_E1, HELD_OUT, held_out_layouts
from srnn_drake.study.tables import median_iqr

LAYOUTS = ["e1", *FROM_E1, "e1_183s", "e3_removed_fresh", *CROWDED,
           *(f"heldout_{i}" for i in range(HELD_OUT))]


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_lifelong_writes_a_row_per_run_keeps_other_rows_and_tables_them(tmp_path, capsys):
    out = tmp_path / "study"
    # An earlier invocation's rows: seed 7 is kept, seed 0's e1 row is replaced.
    with open(tmp_path / "study.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["layout", "condition", "seed", "collisions"])
        writer.writeheader()
        writer.writerow({"layout": "e1", "condition": "default", "seed": 7, "collisions": 99})
        writer.writerow({"layout": "e1", "condition": "default", "seed": 0, "collisions": 98})
    assert main(["experiment", "lifelong", "--seeds", "0", "--workers", "1",
                 "--conditions", "default", "--duration", "61", "--out", f"{out}.md"]) == 0
    rows = _rows(tmp_path / "study.csv")
    assert [(r["layout"], r["seed"], r["collisions"]) for r in rows[:1]] == [("e1", "7", "99")]
    new = rows[1:]
    assert [r["layout"] for r in new] == LAYOUTS
    assert {(r["condition"], r["seed"]) for r in new} == {("default", "0")}
    assert all(r["collisions"] not in ("98", "") for r in new)
    assert all(r["first_old_via_s"] == "" for r in new if r["layout"] != "e3_via_at_old")
    # The persistent E1 ran three times as long: it reached more via points.
    reached = {r["layout"]: int(r["via_points_reached"]) for r in new}
    assert reached["e1_183s"] > reached["e1"] > 0
    text = (tmp_path / "study.md").read_text()
    assert "srnn-drake experiment lifelong --seeds 0 --conditions default" in text
    for layout in LAYOUTS:
        assert f"| {layout} | default |" in text
    # Seed 7's kept row and seed 0's new one, not the replaced 98.
    both = median_iqr([99, int(new[0]["collisions"])])
    assert f"| e1 | default | {both} |" in text
    assert "| e1 183 s: median collisions after 60 s ≤ 1 |" in text
    assert text.count("| heldout_") == 2 * HELD_OUT  # table lines and "vs astar" bars
    assert str(tmp_path / "study.md") in capsys.readouterr().out


def test_held_out_layouts_are_fixed_by_their_seed():
    assert held_out_layouts() == held_out_layouts()
    assert held_out_layouts(seed=1) != held_out_layouts()
    assert all(len(layout["obstacles"]) == 2 and 3 <= len(layout["via_points"]) <= 5
               for layout in held_out_layouts())


def test_bad_lifelong_input_is_one_line_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "study"
    for extra, field in ((["--duration", "30"], "--duration"),
                         (["--backend", "drake"], "--backend"),
                         (["--conditions", "nope"], "--conditions")):
        assert main(["experiment", "lifelong", "--seeds", "0", "--out", str(out),
                     *extra]) == 2
        error = capsys.readouterr().err
        assert error.startswith(f"srnn-drake: error: {field}") and error.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
