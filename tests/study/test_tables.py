"""The one statistics convention: median [IQR] of the values that exist."""

import math

from srnn_drake.study import tables


def test_quartiles_leave_out_missing_values_and_interpolate_linearly():
    values = [5, None, 2, "", 4, float("nan"), 3]
    assert tables.present(values) == [5.0, 2.0, 4.0, 3.0]
    assert tables.quartiles(values) == (3.5, 2.75, 4.25)
    assert tables.median(values) == 3.5
    assert tables.median([None, ""]) is None and tables.quartiles([]) is None


def test_cells():
    assert tables.median_iqr([1.0, 2.0, 3.0, 10.0], 1) == "2.5 [1.8, 4.8]"
    assert tables.median_iqr([None]) == tables.MISSING == "–"
    assert tables.number(None) == "–" and tables.number(math.nan) == "–"
    assert tables.number(math.inf) == "∞" and tables.number(2) == "2"
    assert tables.number(True) == "True" and tables.number(0.125, 1) == "0.1"
    assert tables.count([True, False, 1, 0, True]) == "3/5"


def test_markdown_table():
    text = tables.markdown_table(["a", "b"], [[1, "x"], ["–", 2.5]])
    assert text.splitlines() == ["| a | b |", "|---|---|", "| 1 | x |", "| – | 2.5 |"]


def test_seed_texts_parse_back():
    from srnn_drake.cli import parse_seeds

    for seeds, text in (([2, 0, 1], "0-2"), ([5], "5"), ([1, 4, 7], "1,4,7")):
        assert tables.format_seeds(seeds) == text
        assert parse_seeds(text) == sorted(seeds)


def test_csv_columns_are_the_union_in_order_of_appearance(tmp_path):
    tables.write_csv(tmp_path / "rows.csv", [{"a": 1, "b": None}, {"c": "x", "a": 2}])
    assert (tmp_path / "rows.csv").read_text().splitlines() == ["a,b,c", "1,,", "2,,x"]
