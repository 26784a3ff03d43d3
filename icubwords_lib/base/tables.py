"""Plain-text tables: the one helper behind every table the course and the commands print."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = ["text_table"]


def text_table(columns: Sequence[tuple[str, str]], rows: Iterable[Sequence[object]]) -> str:
    """A plain-text table: one line of headers, then one line per row.

    ``columns``: (header, format) per column, the format as in an f-string, e.g. ``">8d"``
    or ``"<10"``; the header is aligned and padded as the format's alignment and width say.
    A cell that is a string is only aligned and padded (its format's type is dropped).
    Lines carry no trailing spaces.
    """

    def spec(fmt: str) -> str:  # "<10" or ">8.3f" -> the alignment and width only
        head = fmt.rstrip("0123456789.,_bcdeEfFgGnosxX%")
        rest = fmt[len(head) :]
        width = rest.split(".")[0].rstrip("bcdeEfFgGnosxX%")
        return head + width

    lines = ["".join(f"{h:{spec(f)}}" for h, f in columns).rstrip()]
    for row in rows:
        cells = (
            f"{v:{spec(f)}}" if isinstance(v, str) else f"{v:{f}}"
            for (_, f), v in zip(columns, row, strict=True)
        )
        lines.append("".join(cells).rstrip())
    return "\n".join(lines)
