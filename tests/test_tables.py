"""The one text-table helper: alignment, formats, string cells, no trailing spaces."""

from icubwords_lib.base.tables import text_table


def test_text_table_aligns_formats_and_strips():
    text = text_table(
        [("name", "<6"), ("x", ">7.2f"), ("n", ">4d"), ("note", ">6")],
        [["a", 1.234, 3, "ok"], ["bb", 10.0, 12, ""]],
    )
    assert text.splitlines() == [
        "name        x   n  note",
        "a        1.23   3    ok",
        "bb      10.00  12",  # an empty last cell leaves no trailing spaces
    ]


def test_string_cells_keep_the_column_width():
    text = text_table([("rate", ">6.0%")], [[0.5], ["n/a"]])
    assert text.splitlines() == ["  rate", "   50%", "   n/a"]
