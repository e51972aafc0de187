"""campaigns.tables: the cells and rows the scripts' and experiments' tables share."""

import math

from campaigns.tables import markdown_header, markdown_row, markdown_table, number, percent


def test_number_formats_and_marks_the_missing():
    assert number(1.23456, ".2f") == "1.23"
    assert number(None, ".2f") == "n/a" and number(None, ".2f", missing="-") == "-"
    assert number(3, "d") == "3"  # scale 1: an integer keeps an integer spec
    assert number(0.5, ".1f", scale=10.0, unit=" x") == "5.0 x"
    assert number(math.nan, ".1f") == "nan"
    assert number(math.nan, ".1f", nan_missing=True) == "n/a"


def test_percent_is_a_hundred_times_the_share():
    assert percent(0.0123, ".2f") == "1.23"
    assert percent(0.97, unit=" %") == "97.0 %"
    assert percent(None) == "n/a"
    share = 0.1 + 0.2
    assert percent(share, ".17g") == format(100 * share, ".17g")  # the same product


def test_markdown_rows_and_table():
    assert markdown_row(["a", "b"]) == "| a | b |"
    assert markdown_header(("a", "b", "c")) == ["| a | b | c |", "|---|---|---|"]
    assert markdown_table(["x", "y"], [["1", "2"], ["3", ""]]) == (
        "| x | y |\n|---|---|\n| 1 | 2 |\n| 3 |  |")
