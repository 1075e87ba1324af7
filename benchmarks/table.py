"""How every benchmark prints its rows: one JSON list (`--json`), or a Markdown table of chosen columns."""

from __future__ import annotations

import json


def print_rows(rows: list[dict], columns: list[tuple[str, str]], as_json: bool, align: str = "---:") -> None:
    """Print `rows` as JSON, or as a table whose columns are (header, format) pairs.

    A format is a `str.format` template over the row, e.g. `"{p50_ms:.1f}"`; the first column is left-aligned,
    the others use `align`.
    """
    if as_json:
        print(json.dumps(rows, indent=1))
        return
    print("| " + " | ".join(header for header, _ in columns) + " |")
    print("|---|" + f"{align}|" * (len(columns) - 1))
    for row in rows:
        print("| " + " | ".join(template.format(**row) for _, template in columns) + " |")
